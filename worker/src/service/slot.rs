//! One worker slot: lease, run, heartbeat, report — one task at a time.
//!
//! The engine runs on a blocking thread; this task heartbeats beside it. A heartbeat
//! answered `stop` (job cancelled, lease lost) or a shutdown sets a flag the engine's
//! progress callback checks every iteration, so it stops promptly. On shutdown the lease
//! is handed back (`release`) so another worker can start at once.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use mst_proto::{
    Ack, Directive, ErrorCode, Heartbeat, HeartbeatReply, Lease, LeaseRequest, LeaseResponse, MaskRef,
    PROTOCOL_VERSION, Release, TaskFailure, TaskProgress, TaskResult,
};
use tokio::sync::watch;

use super::WorkerConfig;
use super::client::{Api, CallError};
use super::engine::{self, Failure};
use crate::render::Backend;

/// How long to keep trying to deliver a result (the server may be restarting).
const REPORT_BUDGET: Duration = Duration::from_secs(180);

/// Why a slot stopped leasing before it was told to: the server refused the lease
/// request itself (a wrong key or role, another protocol version), which no retry
/// can mend, so the worker exits and says why instead of asking again forever.
#[derive(Debug)]
pub struct LeaseRefused {
    /// The HTTP status of the refusal.
    pub status: u16,
    /// The server's sentence.
    pub reason: String,
}

impl std::fmt::Display for LeaseRefused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the server refused to lease tasks to this worker (HTTP {}): {}", self.status, self.reason)
    }
}

impl std::error::Error for LeaseRefused {}

/// Leases and runs tasks until `stop` turns true (`Ok`) or the server refuses the
/// lease request (`Err`).
pub async fn run(
    api: Arc<Api>,
    cfg: WorkerConfig,
    name: String,
    mut stop: watch::Receiver<bool>,
) -> Result<(), LeaseRefused> {
    let req = LeaseRequest {
        worker: name.clone(),
        protocol: PROTOCOL_VERSION,
        capabilities: cfg.capabilities(),
        wait_ms: cfg.wait_ms,
    };
    let mut backoff = Duration::from_millis(200);
    loop {
        if *stop.borrow() {
            return Ok(());
        }
        // Not raced against `stop`: a lease granted while we were leaving must be
        // handed back, not dropped (the long poll is short enough to wait out).
        let wait = Duration::from_millis(cfg.wait_ms) + Duration::from_secs(10);
        match api.post_once::<_, LeaseResponse>("/v1/worker/lease", &req, wait).await {
            Ok(LeaseResponse { task: Some(lease) }) => {
                backoff = Duration::from_millis(200);
                if *stop.borrow() {
                    release(&api, &lease).await;
                    return Ok(());
                }
                run_one(&api, lease, cfg.nice, cfg.backend, &mut stop).await;
            }
            Ok(LeaseResponse { task: None }) => backoff = Duration::from_millis(200),
            Err(CallError::Rejected { status, body }) => {
                let reason = body.map_or_else(|| "no reason given".to_string(), |b| b.error.message);
                tracing::error!(slot = %name, status, "lease refused: {reason}");
                return Err(LeaseRefused { status, reason });
            }
            Err(e) => {
                tracing::warn!(slot = %name, "lease failed: {e}");
                tokio::select! {
                    _ = tokio::time::sleep(backoff) => {}
                    _ = stop.changed() => {}
                }
                backoff = (backoff * 2).min(Duration::from_secs(5));
            }
        }
    }
}

enum Why {
    Running,
    Revoked(String),
    Shutdown,
}

async fn run_one(api: &Api, lease: Lease, nice: Option<i32>, backend: Backend, stop: &mut watch::Receiver<bool>) {
    let task = lease.task_id.clone();
    tracing::info!(%task, kind = lease.kind.as_str(), attempt = lease.attempt, "running");
    // An upload, as the server binarised it at submit: one small PNG per canvas size.
    let mut stored: Vec<(u32, Vec<u8>)> = Vec::new();
    if let MaskRef::Stored { url, sizes, .. } = &lease.payload.mask {
        for &size in sizes {
            match api.get_bytes(&format!("{url}?size={size}"), Duration::from_secs(60)).await {
                Ok(b) => stored.push((size, b.to_vec())),
                Err(e) => {
                    fail(api, &lease, format!("Could not fetch the job's mask: {e}."), true, None).await;
                    return;
                }
            }
        }
    }
    let halt = Arc::new(AtomicBool::new(false));
    let progress: Arc<Mutex<Option<TaskProgress>>> = Arc::default();
    let job = {
        let (halt, progress, lease) = (halt.clone(), progress.clone(), lease.clone());
        tokio::task::spawn_blocking(move || {
            if let Some(n) = nice {
                set_thread_nice(n);
            }
            let mut on_progress = |p: TaskProgress| {
                *progress.lock().unwrap() = Some(p);
                !halt.load(Ordering::Relaxed)
            };
            engine::execute(lease.kind, &lease.payload, &stored, backend, &mut on_progress)
        })
    };
    tokio::pin!(job);
    let mut why = Why::Running;
    let every = Duration::from_millis(lease.heartbeat_ms.clamp(50, 10_000));
    let outcome = loop {
        tokio::select! {
            out = &mut job => break out,
            _ = tokio::time::sleep(every), if matches!(why, Why::Running) => {
                let hb = Heartbeat { lease_id: lease.lease_id.clone(), progress: *progress.lock().unwrap() };
                let path = format!("/v1/worker/tasks/{task}/heartbeat");
                match api.post_once::<_, HeartbeatReply>(&path, &hb, every.max(Duration::from_secs(2))).await {
                    Ok(HeartbeatReply { directive: Directive::Stop, reason }) => {
                        halt.store(true, Ordering::Relaxed);
                        why = Why::Revoked(reason.unwrap_or_default());
                    }
                    Ok(_) => {}
                    Err(e) => tracing::debug!(%task, "heartbeat: {e}"),
                }
            }
            _ = stop.changed(), if matches!(why, Why::Running) => {
                halt.store(true, Ordering::Relaxed);
                why = Why::Shutdown;
            }
        }
    };
    match why {
        Why::Revoked(reason) => {
            // Where the engine stopped: the last progress it reported.
            let (iteration, total) = progress.lock().unwrap().map_or((0, 0), |p| (p.iteration, p.total));
            tracing::info!(%task, %reason, "stopped by the server at iteration {iteration} of {total}");
            return;
        }
        Why::Shutdown => {
            release(api, &lease).await;
            return;
        }
        Why::Running => {}
    }
    match outcome {
        Ok(Ok(out)) => {
            let result = TaskResult {
                lease_id: lease.lease_id.clone(),
                summary: out.summary,
                candidate: out.candidate,
                notes: out.notes,
            };
            match api.post::<_, Ack>(&format!("/v1/worker/tasks/{task}/complete"), &result, REPORT_BUDGET).await {
                Ok(_) => tracing::info!(%task, "done"),
                Err(CallError::Rejected { body: Some(b), .. }) if b.error.code == ErrorCode::StaleLease => {
                    tracing::info!(%task, "result ignored: {}", b.error.message)
                }
                // Refused (not stale): say so under the lease, with the server's reason,
                // so the task ends now with that reason instead of its lease expiring.
                Err(CallError::Rejected { status, body }) => {
                    let why = body.map_or(format!("HTTP {status}"), |b| b.error.message);
                    fail(api, &lease, format!("The server refused the task's result ({status}): {why}"), false, None)
                        .await
                }
                Err(e) => tracing::warn!(%task, "result not delivered (the lease will expire): {e}"),
            }
        }
        Ok(Err(Failure::Stopped)) => release(api, &lease).await,
        Ok(Err(Failure::Error { message, retryable, code })) => fail(api, &lease, message, retryable, code).await,
        Err(panic) => {
            let message = format!("The engine crashed on this task: {panic}.");
            fail(api, &lease, message, false, None).await
        }
    }
}

async fn release(api: &Api, lease: &Lease) {
    let path = format!("/v1/worker/tasks/{}/release", lease.task_id);
    let body = Release { lease_id: lease.lease_id.clone() };
    if let Err(e) = api.post::<_, Ack>(&path, &body, Duration::from_secs(5)).await {
        tracing::warn!(task = %lease.task_id, "hand-back failed (the lease will expire): {e}");
    }
}

async fn fail(api: &Api, lease: &Lease, message: String, retryable: bool, code: Option<ErrorCode>) {
    tracing::warn!(task = %lease.task_id, %message, "failed");
    let path = format!("/v1/worker/tasks/{}/fail", lease.task_id);
    let body = TaskFailure { lease_id: lease.lease_id.clone(), message, retryable, code };
    match api.post::<_, Ack>(&path, &body, REPORT_BUDGET).await {
        Ok(_) | Err(CallError::Rejected { .. }) => {}
        Err(e) => tracing::warn!(task = %lease.task_id, "could not report the failure: {e}"),
    }
}

/// Sets the calling thread's nice value (Linux applies it per thread; threads
/// it starts afterwards inherit it). Raising it needs no privilege; lowering
/// it again does, so a thread given CPU-heavy work keeps the value.
#[allow(unsafe_code)]
pub fn set_thread_nice(n: i32) {
    #[cfg(target_os = "linux")]
    // SAFETY: plain syscalls on the calling thread, no memory passed.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, n);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = n;
}
