//! The wire contract shared by every MSTypography process: the server, the workers,
//! the end-to-end tests and any client. Plain serde types, no I/O.
//!
//! - [`job`]: what a client submits ([`JobSpec`]) and sees ([`JobView`]);
//! - [`task`]: what the scheduler hands a worker ([`Lease`]) and hears back;
//! - [`catalog`]: built-in shapes and installed fonts;
//! - [`error`]: the one error body every 4xx/5xx carries, with its [`ErrorCode`].
//!
//! Versioning: the HTTP API lives under `/v1`; within a version, fields are only ever
//! added (all new ones optional with a default), never renamed or removed. Workers send
//! [`PROTOCOL_VERSION`] when they lease so a server can refuse a worker it can't speak to.

pub mod catalog;
pub mod error;
pub mod job;
pub mod task;

pub use catalog::*;
pub use error::*;
pub use job::*;
pub use task::*;

/// The HTTP API version prefix.
pub const API_VERSION: &str = "v1";
/// The worker protocol version (bumped on any incompatible change to [`task`]).
///
/// - 1: the first.
/// - 2: `CandidateSummary::score` is the ranking key: the server culls global candidates
///   by it (protocol 1 servers culled by `hull_iou`), so the scores of one job's
///   candidates must come from workers that define it alike. Paths and bodies are as in 1.
/// - 3: an uploaded mask is no longer sent as uploaded (`MaskRef::Upload`) but as the
///   server binarised it once at submit, on each level's canvas (`MaskRef::Stored`);
///   `TaskFailure::code` says when the job's input cannot run (the job fails at once).
pub const PROTOCOL_VERSION: u32 = 3;
