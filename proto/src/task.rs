//! The worker protocol: lease, heartbeat, complete, fail, release.
//!
//! A lease is a task plus a `lease_id` token. Every later call names both; the server
//! honours a call only while that lease is the task's current one, so a worker whose
//! lease expired (and whose task went to someone else) can never complete it twice.

use serde::{Deserialize, Serialize};

/// What a task computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// One global candidate (one seed).
    Global,
    /// Local refinement of one culled candidate.
    Local,
}

impl TaskKind {
    pub fn as_str(self) -> &'static str {
        match self {
            TaskKind::Global => "global",
            TaskKind::Local => "local",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "global" => Some(TaskKind::Global),
            "local" => Some(TaskKind::Local),
            _ => None,
        }
    }
}

/// What a worker can do, declared on every lease request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Capabilities {
    pub kinds: Vec<TaskKind>,
    #[serde(default)]
    pub gpu: bool,
    /// Guidance models loaded (e.g. `ocr`, `sds`).
    #[serde(default)]
    pub models: Vec<String>,
}

/// `POST /v1/worker/lease`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LeaseRequest {
    /// A name for logs and metrics (host:pid:slot).
    pub worker: String,
    pub protocol: u32,
    pub capabilities: Capabilities,
    /// Long poll: wait up to this long for a task (capped by the server).
    #[serde(default)]
    pub wait_ms: u64,
}

/// Where the worker gets the mask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum MaskRef {
    /// A built-in shape.
    Builtin { name: String },
    /// An uploaded image as the server binarised it once, at submit, on each canvas
    /// size in `sizes` (the global canvas and the local level's): GET `url?size=N`
    /// (relative to the server) with the worker key for the `N`² canvas as a grey PNG,
    /// black object on white, to take as it is (no decoding of the upload, no refit).
    Stored {
        url: String,
        sizes: Vec<u32>,
        /// Specks of the upload (pieces under 2% of the object's ink) dropped when it was
        /// binarised: the canvases hold only what was kept, so the count travels here
        /// (absent: none, or a server from before it).
        #[serde(default, skip_serializing_if = "is_zero")]
        dropped_specks: u32,
    },
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// Everything a worker needs to run a task (small: the mask travels by reference).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct TaskPayload {
    pub word: String,
    #[serde(default)]
    pub script: Option<String>,
    #[serde(default)]
    pub font: Option<String>,
    pub mask: MaskRef,
    /// Mask side in pixels (the canvas).
    pub canvas: u32,
    pub seed: u64,
    #[serde(default)]
    pub iterations: Option<u32>,
    /// For local tasks: the global candidate to refine (engine `Candidate` JSON).
    #[serde(default)]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<Object>))]
    pub candidate: Option<serde_json::Value>,
}

/// A leased task (`POST /v1/worker/lease` answers `{ "task": Lease | null }`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Lease {
    pub task_id: String,
    pub lease_id: String,
    pub job_id: String,
    pub kind: TaskKind,
    /// 1 for the first try.
    pub attempt: u32,
    /// The lease lapses this many ms after the last heartbeat.
    pub ttl_ms: u64,
    /// Heartbeat at least this often (also how fast a cancel reaches the worker).
    pub heartbeat_ms: u64,
    pub payload: TaskPayload,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LeaseResponse {
    /// None when no work came within the wait.
    pub task: Option<Lease>,
}

/// Iteration progress of a running task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct TaskProgress {
    pub iteration: u32,
    pub total: u32,
    pub loss: f32,
}

/// `POST /v1/worker/tasks/{id}/heartbeat`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Heartbeat {
    pub lease_id: String,
    #[serde(default)]
    pub progress: Option<TaskProgress>,
}

/// What a worker should do after a heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Directive {
    /// Keep going; the lease is extended.
    Continue,
    /// Stop now and report nothing: the job was cancelled or the lease is gone.
    Stop,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct HeartbeatReply {
    pub directive: Directive,
    /// Why, when stopping (`cancelled`, `lease_lost`).
    #[serde(default)]
    pub reason: Option<String>,
}

/// `POST /v1/worker/tasks/{id}/complete`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct TaskResult {
    pub lease_id: String,
    pub summary: crate::CandidateSummary,
    /// The engine's `Candidate` JSON (geometry and report).
    #[cfg_attr(feature = "openapi", schema(value_type = Object))]
    pub candidate: serde_json::Value,
    /// Notes the job view should carry (e.g. "local level: fill guidance, no OCR model").
    #[serde(default)]
    pub notes: Vec<String>,
}

/// `POST /v1/worker/tasks/{id}/fail`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct TaskFailure {
    pub lease_id: String,
    /// One sentence.
    pub message: String,
    /// False when retrying cannot help (bad input that slipped past validation).
    #[serde(default = "yes")]
    pub retryable: bool,
    /// The client-error code when the job's input cannot run (e.g. `unknown_font` on a
    /// worker that lacks a font the server has): with `retryable` false the whole job
    /// fails at once with this code, since no other task of it can run either.
    #[serde(default)]
    pub code: Option<crate::ErrorCode>,
}

fn yes() -> bool {
    true
}

/// `POST /v1/worker/tasks/{id}/release`: hand a lease back unfinished (shutdown);
/// the task returns to the queue without using up a retry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Release {
    pub lease_id: String,
}

/// Answer to complete / fail / release.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Ack {
    pub accepted: bool,
}
