//! The worker protocol (role `worker` or `admin`): lease (long poll), heartbeat,
//! complete, fail, release, and the uploaded mask of a job.

use std::sync::atomic::Ordering::Relaxed;
use std::time::Duration;

use axum::Json;
use axum::body::Body;
use axum::extract::{Path, Query, Request, State};
use axum::http::header;
use axum::response::Response;
use mst_proto::{
    Ack, Directive, ErrorCode, Heartbeat, HeartbeatReply, Lease, LeaseRequest, LeaseResponse, PROTOCOL_VERSION,
    Release, TaskFailure, TaskResult,
};

use super::error::{ApiError, json_body};
use super::job_id;
use crate::SharedApp;
use crate::auth::Caller;
use crate::store::leases::Under;
use crate::store::outcomes::Failure;
use crate::store::presence::PRESENT_MS;
use crate::store::users::Role;

const WORKERS: &[Role] = &[Role::Worker, Role::Admin];
/// The longest `worker` name a lease request may give.
pub const MAX_WORKER_NAME: usize = 200;

/// Lease one task this worker can run; waits up to `wait_ms` for one.
#[utoipa::path(post, path = "/v1/worker/lease", tag = "worker", request_body = LeaseRequest,
    responses((status = 200, body = LeaseResponse),
        (status = 422, description = "invalid_field: another worker protocol version (or a bad field)", body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn lease(
    State(app): State<SharedApp>,
    caller: Caller,
    req: Request,
) -> Result<Json<LeaseResponse>, ApiError> {
    caller.require(WORKERS)?;
    let body: LeaseRequest = json_body(req, app.cfg.max_json).await?;
    // invalid_field (422), not a new code: a worker of another protocol can still parse
    // the error body and log this sentence, then backs off and asks again.
    if body.protocol != PROTOCOL_VERSION {
        return Err(ApiError::field(format!(
            "This server speaks worker protocol {PROTOCOL_VERSION}, not {}: run an mst-worker built from the same \
             release as the server.",
            body.protocol
        )));
    }
    if body.worker.len() > MAX_WORKER_NAME {
        return Err(ApiError::field(format!("'worker' must be at most {MAX_WORKER_NAME} characters.")));
    }
    // Local refinement belongs on GPU workers when there are any (seen in the last 30 s,
    // by any replica: presence is in the store); a CPU worker takes a local task once it
    // has waited `--gpu-fallback-ms` for them.
    let now = crate::store::now_ms();
    let kinds = body.capabilities.kinds.clone();
    let gpu = body.capabilities.gpu;
    app.store.worker_seen(&body.worker, gpu, now).await?;
    let gpus_present = !gpu && now - app.store.gpu_last_seen().await? < PRESENT_MS;
    let local_after = gpus_present.then(|| app.cfg.gpu_fallback_ms as i64);
    let wait = Duration::from_millis(body.wait_ms.min(app.cfg.max_lease_wait_ms));
    let deadline = tokio::time::Instant::now() + wait;
    let mut shutdown = app.shutdown.clone();
    loop {
        if app.draining.load(Relaxed) {
            return Ok(Json(LeaseResponse { task: None }));
        }
        let woken = app.work.notified();
        tokio::pin!(woken);
        woken.as_mut().enable();
        let local_before = local_after.map(|wait| crate::store::now_ms() - wait);
        if let Some(t) = app.store.lease_waiting(&kinds, &body.worker, app.policy(), local_before).await? {
            app.metrics.tasks_leased.fetch_add(1, Relaxed);
            app.metrics.leased_to(gpu, t.kind);
            app.wake(false);
            return Ok(Json(LeaseResponse {
                task: Some(Lease {
                    task_id: t.task_id,
                    lease_id: t.lease_id,
                    job_id: t.job_id,
                    kind: t.kind,
                    attempt: t.attempt,
                    ttl_ms: app.cfg.lease_ttl_ms,
                    heartbeat_ms: app.cfg.heartbeat_ms,
                    payload: t.payload,
                }),
            }));
        }
        tokio::select! {
            _ = woken => {}
            _ = tokio::time::sleep_until(deadline) => return Ok(Json(LeaseResponse { task: None })),
            // A missed wake-up (a NOTIFY from another replica lost with its connection)
            // is caught by this re-check.
            _ = tokio::time::sleep(Duration::from_secs(5)) => {}
            _ = shutdown.changed() => return Ok(Json(LeaseResponse { task: None })),
        }
    }
}

/// Extend a lease and report progress; the answer says whether to go on.
#[utoipa::path(post, path = "/v1/worker/tasks/{id}/heartbeat", tag = "worker", params(("id" = String, Path)),
    request_body = Heartbeat,
    responses((status = 200, body = HeartbeatReply, description = "continue, or stop (cancelled, lease_lost)"),
        (status = 400, description = "invalid_id", body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn heartbeat(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
    req: Request,
) -> Result<Json<HeartbeatReply>, ApiError> {
    caller.require(WORKERS)?;
    let id = task_id(&id)?;
    let hb: Heartbeat = json_body(req, app.cfg.max_json).await?;
    let (iter, total) = hb.progress.map_or((0, 0), |p| (p.iteration, p.total));
    // A heartbeat is never refused as stale: the worker is told to stop instead.
    Ok(Json(match app.store.heartbeat(id, &hb.lease_id, iter, total, app.policy()).await? {
        Under::Ok => HeartbeatReply { directive: Directive::Continue, reason: None },
        Under::Cancelled => HeartbeatReply { directive: Directive::Stop, reason: Some("cancelled".into()) },
        Under::Stale => HeartbeatReply { directive: Directive::Stop, reason: Some("lease_lost".into()) },
    }))
}

/// Deliver a task's result (exactly once per task), then the job advances.
#[utoipa::path(post, path = "/v1/worker/tasks/{id}/complete", tag = "worker", params(("id" = String, Path)),
    request_body = TaskResult, responses((status = 200, body = Ack),
        (status = 400, description = "invalid_id: not a task id", body = mst_proto::ErrorBody),
        (status = 409, description = "stale_lease: the lease is not current; the call was ignored", body = mst_proto::ErrorBody),
        (status = 422, description = "invalid_field: the body is not a result, or its candidate is not an engine candidate", body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn complete(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
    req: Request,
) -> Result<Json<Ack>, ApiError> {
    caller.require(WORKERS)?;
    let id = task_id(&id)?;
    // A result carries a whole candidate: it may be as large as an upload.
    let r: TaskResult = json_body(req, app.cfg.max_upload.max(app.cfg.max_json)).await?;
    crate::engine::Engine::check_candidate(&r.candidate)?;
    let (under, fx) = app.store.complete(id, &r.lease_id, &r.summary, &r.candidate).await?;
    app.effects(&fx);
    ack(&app, under, || app.metrics.tasks_completed.fetch_add(1, Relaxed))
}

/// Report that a task could not run: it is retried (bounded) unless `retryable` is false;
/// with a client-error `code` (the job's input cannot run) the whole job fails at once.
#[utoipa::path(post, path = "/v1/worker/tasks/{id}/fail", tag = "worker", params(("id" = String, Path)),
    request_body = TaskFailure, responses((status = 200, body = Ack),
        (status = 400, description = "invalid_id: not a task id", body = mst_proto::ErrorBody),
        (status = 409, description = "stale_lease: the lease is not current; the call was ignored", body = mst_proto::ErrorBody),
        (status = 422, description = "invalid_field: the body is not this action's", body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn fail(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
    req: Request,
) -> Result<Json<Ack>, ApiError> {
    caller.require(WORKERS)?;
    let id = task_id(&id)?;
    let f: TaskFailure = json_body(req, app.cfg.max_json).await?;
    let msg: String = f.message.chars().take(500).collect();
    let failure = Failure { message: &msg, retryable: f.retryable, code: f.code };
    let (under, fx) = app.store.fail(id, &f.lease_id, failure, app.policy()).await?;
    app.effects(&fx);
    ack(&app, under, || app.metrics.tasks_failed.fetch_add(1, Relaxed))
}

/// Hand a lease back unfinished (shutdown): the task is queued again, the try not counted.
#[utoipa::path(post, path = "/v1/worker/tasks/{id}/release", tag = "worker", params(("id" = String, Path)),
    request_body = Release, responses((status = 200, body = Ack),
        (status = 400, description = "invalid_id: not a task id", body = mst_proto::ErrorBody),
        (status = 409, description = "stale_lease: the lease is not current; the call was ignored", body = mst_proto::ErrorBody),
        (status = 422, description = "invalid_field: the body is not this action's", body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn release(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
    req: Request,
) -> Result<Json<Ack>, ApiError> {
    caller.require(WORKERS)?;
    let id = task_id(&id)?;
    let r: Release = json_body(req, app.cfg.max_json).await?;
    let under = app.store.release(id, &r.lease_id).await?;
    if under == Under::Ok {
        app.wake(true);
    }
    ack(&app, under, || app.metrics.tasks_released.fetch_add(1, Relaxed))
}

/// Any other action under a task: a sentence naming the four there are, not a bare 404.
pub async fn unknown_action(caller: Caller, Path((id, action)): Path<(String, String)>) -> ApiError {
    if let Err(e) = caller.require(WORKERS).and_then(|_| task_id(&id).map(|_| ())) {
        return e;
    }
    let action: String = action.chars().take(40).collect();
    ApiError::new(
        ErrorCode::NotFound,
        format!("'{action}' is not a task action: they are heartbeat, complete, fail and release."),
    )
}

/// Checks a task id from the path (so odd paths never reach the store).
fn task_id(id: &str) -> Result<&str, ApiError> {
    if crate::store::is_task_id(id) {
        Ok(id)
    } else {
        Err(ApiError::new(ErrorCode::InvalidId, "That is not a task id."))
    }
}

fn ack(app: &SharedApp, under: Under, count: impl FnOnce() -> u64) -> Result<Json<Ack>, ApiError> {
    match under {
        Under::Ok => {
            count();
            Ok(Json(Ack { accepted: true }))
        }
        Under::Cancelled | Under::Stale => {
            app.metrics.stale_results.fetch_add(1, Relaxed);
            let why =
                if under == Under::Cancelled { "the job was cancelled" } else { "the lease expired or was re-issued" };
            Err(ApiError::new(
                ErrorCode::StaleLease,
                format!("That lease is no longer current ({why}); the call was ignored."),
            ))
        }
    }
}

#[derive(serde::Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct MaskParams {
    /// The canvas side, one of the lease's `sizes`.
    size: u32,
}

/// A job's uploaded mask as binarised at submit, on the `size`² canvas (grey PNG, black
/// object on white), for workers to take as it is.
#[utoipa::path(get, path = "/v1/worker/jobs/{id}/mask", tag = "worker", params(("id" = String, Path), MaskParams),
    responses((status = 200, description = "image/png: the mask on the size² canvas"),
        (status = 400, description = "invalid_id or invalid_query", body = mst_proto::ErrorBody),
        (status = 404, body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn mask(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
    params: Result<Query<MaskParams>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    caller.require(WORKERS)?;
    let id = job_id(&id)?;
    let Query(p) = params.map_err(|e| {
        ApiError::new(ErrorCode::InvalidQuery, format!("Name the canvas as '?size=N': {}.", e.body_text()))
    })?;
    let png = crate::masks::canvas_png(&app, id, p.size).await?;
    Ok(Response::builder().header(header::CONTENT_TYPE, "image/png").body(Body::from(png)).unwrap_or_default())
}
