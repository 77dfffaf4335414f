//! Jobs: submit (JSON or multipart with an uploaded mask), get, list, cancel.
//!
//! Everything is validated before anything is written — the word is shaped, the shape
//! looked up, the upload decoded — so bad input is a 4xx at once, never a failed job.
//! What was validated is stored as the job's input record, and an upload as its
//! binarised canvases (decoded once, here; the upload itself is not kept).

use axum::Json;
use axum::extract::{Path, Query, Request, State};
use axum::http::{StatusCode, header};
use mst_proto::{Counts, ErrorCode, JobList, JobSpec, JobState, JobView, LocalStatus, Progress};
use serde::Deserialize;
use sha2::{Digest, Sha256};

use super::error::{ApiError, parse_json, read_body};
use super::job_id;
use super::submission::{idempotency_key, read_multipart, validate};
use crate::SharedApp;
use crate::auth::Caller;
use crate::engine::PreparedUpload;
use crate::store::input::{InputRecord, MaskRecord};
use crate::store::jobs::{Cancelled, NewJob, Submitted};
use crate::store::users::Role;
use crate::store::{new_id, now_ms};

const CALLERS: &[Role] = &[Role::User, Role::Admin];
/// The page sizes `GET /v1/jobs?limit=` takes.
pub const PAGE: std::ops::RangeInclusive<u32> = 1..=100;

/// Submit a job. `201` with the new job, `200` with the earlier one when the
/// `Idempotency-Key` was seen with the same body.
#[utoipa::path(post, path = "/v1/jobs", tag = "jobs",
    request_body(content = JobSpec, description = "JSON, or multipart/form-data with parts `spec` (JSON) and `mask` (PNG/JPEG/WebP)"),
    params(("Idempotency-Key" = Option<String>, Header, description = "Resubmitting with the same key returns the same job")),
    responses((status = 201, body = JobView), (status = 200, body = JobView), (status = 400, body = mst_proto::ErrorBody),
        (status = 413, body = mst_proto::ErrorBody), (status = 422, body = mst_proto::ErrorBody), (status = 429, body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn submit(
    State(app): State<SharedApp>,
    caller: Caller,
    req: Request,
) -> Result<(StatusCode, Json<JobView>), ApiError> {
    let user = caller.require(CALLERS)?.clone();
    let idem_key = idempotency_key(req.headers())?;
    let ct = req.headers().get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("").to_ascii_lowercase();
    let (spec, upload) = if ct.starts_with("application/json") {
        let bytes = read_body(req.into_body(), app.cfg.max_json).await?;
        (parse_json::<JobSpec>(&bytes)?, None)
    } else if ct.starts_with("multipart/form-data") {
        read_multipart(&app, req).await?
    } else {
        return Err(ApiError::new(
            ErrorCode::UnsupportedMediaType,
            "Send the job as application/json, or as multipart/form-data with a 'spec' part and a 'mask' image.",
        ));
    };
    let (spec, PreparedUpload { canvases: masks, dropped_specks }) = validate(&app, spec, upload.as_deref()).await?;

    let mut hasher = Sha256::new();
    hasher.update(serde_json::to_vec(&spec).unwrap_or_default());
    if let Some(bytes) = &upload {
        hasher.update(bytes);
    }
    let spec_hash = crate::store::hex(&hasher.finalize());
    let id = new_id('j');
    // Pending until culling, when the top N go to local refinement (lifecycle::next_step).
    let local = if spec.refine { LocalStatus::Pending } else { LocalStatus::Skipped };
    let (mask, record) = match (&spec.shape, &upload) {
        (Some(name), _) => (format!("shape:{name}"), MaskRecord::Shape { name: name.clone() }),
        (None, bytes) => {
            let sha256 = crate::store::hex(&Sha256::digest(bytes.as_deref().unwrap_or_default()));
            let sizes = masks.iter().map(|(s, _)| *s).collect();
            ("upload".to_string(), MaskRecord::Upload { sizes, sha256, dropped_specks })
        }
    };
    // The upload itself is not kept: its binarised canvases are what every reader uses.
    drop(upload);
    let job = NewJob {
        id: id.clone(),
        user_id: user.id.clone(),
        input: InputRecord::new(&spec, record),
        spec: spec.clone(),
        mask: mask.clone(),
        masks,
        local,
        idem_key,
        spec_hash,
        inflight_cap: app.cfg.max_inflight as i64,
    };
    match app.store.submit(job).await? {
        Submitted::Created(id) => {
            app.metrics.jobs_submitted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            app.wake(true);
            Ok((StatusCode::CREATED, Json(fresh_view(id, &spec, mask, local))))
        }
        Submitted::Existing(id) => {
            let view = app.store.job_view(&id, Some(&user.id)).await?.ok_or_else(|| ApiError::not_found("job"))?;
            Ok((StatusCode::OK, Json(view)))
        }
        Submitted::Conflict => Err(ApiError::new(
            ErrorCode::IdempotencyConflict,
            "This Idempotency-Key was already used with a different request.",
        )),
        Submitted::TooMany => Err(ApiError {
            retry_after: Some(5),
            ..ApiError::new(
                ErrorCode::TooManyRequests,
                format!("You have {} jobs in flight, the most allowed; retry when one finishes.", app.cfg.max_inflight),
            )
        }),
    }
}

/// The view of a job just inserted (no need to read it back).
fn fresh_view(id: String, spec: &JobSpec, mask: String, local: LocalStatus) -> JobView {
    let now = now_ms();
    JobView {
        state: JobState::Queued,
        word: spec.word.clone(),
        mask,
        candidates: spec.candidates,
        top: spec.top,
        local,
        progress: Progress {
            global: Counts { total: spec.candidates, queued: spec.candidates, ..Counts::default() },
            ..Progress::default()
        },
        results: vec![],
        global_candidates: vec![],
        error: None,
        created_at: now,
        updated_at: now,
        finished_at: None,
        mask_url: format!("/v1/jobs/{id}/mask.png"),
        events_url: format!("/v1/jobs/{id}/events"),
        id,
    }
}

/// Get one of your jobs.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs", params(("id" = String, Path)),
    responses((status = 200, body = JobView), (status = 404, body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn get(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<JobView>, ApiError> {
    let user = caller.require(CALLERS)?;
    let id = job_id(&id)?;
    let owner = if user.role == Role::Admin { None } else { Some(user.id.as_str()) };
    let view = app.store.job_view(id, owner).await?.ok_or_else(|| ApiError::not_found("job"))?;
    Ok(Json(view))
}

#[derive(Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ListParams {
    /// Only jobs in this state.
    state: Option<String>,
    /// From a previous page's `next_cursor`.
    cursor: Option<String>,
    /// Page size, 1..=100 (default 20).
    limit: Option<String>,
    /// Admin only: just this user's jobs (a user id or name). Without it an admin sees every job.
    user: Option<String>,
}

/// List your jobs, newest first (an admin: every user's, or one user's with `?user=`).
#[utoipa::path(get, path = "/v1/jobs", tag = "jobs", params(ListParams),
    responses((status = 200, body = JobList), (status = 400, body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn list(
    State(app): State<SharedApp>,
    caller: Caller,
    params: Result<Query<ListParams>, axum::extract::rejection::QueryRejection>,
) -> Result<Json<JobList>, ApiError> {
    let user = caller.require(CALLERS)?;
    let Query(p) = params.map_err(|e| {
        ApiError::new(ErrorCode::InvalidQuery, format!("The query string is not valid: {}.", e.body_text()))
    })?;
    let state = match p.state.as_deref() {
        None => None,
        Some(s) => Some(JobState::parse(s).ok_or_else(|| {
            ApiError::new(
                ErrorCode::InvalidQuery,
                "'state' must be one of queued, global, culling, local, succeeded, failed, cancelled.",
            )
        })?),
    };
    if let Some(c) = &p.cursor
        && !crate::store::is_id('j', c)
    {
        return Err(ApiError::new(ErrorCode::InvalidCursor, "That cursor is not one this server issued."));
    }
    let limit = match p.limit.as_deref() {
        None => 20,
        Some(s) => match s.parse::<u32>() {
            Ok(n) if PAGE.contains(&n) => n,
            _ => return Err(ApiError::new(ErrorCode::InvalidQuery, "'limit' must be a number from 1 to 100.")),
        },
    };
    // An admin lists every user's jobs, or one user's (`?user=` an id or a name);
    // anyone else lists their own, and may name only themselves.
    let owner = match (user.role, p.user.as_deref()) {
        (Role::Admin, who) => who,
        (_, None) => Some(user.id.as_str()),
        (_, Some(who)) if who == user.id || who == user.name => Some(user.id.as_str()),
        (_, Some(_)) => {
            return Err(ApiError::new(ErrorCode::Forbidden, "Only an admin may list another user's jobs."));
        }
    };
    if owner.is_some_and(|w| w.is_empty() || w.len() > 200) {
        return Err(ApiError::new(ErrorCode::InvalidQuery, "'user' must be a user's id or name."));
    }
    let (jobs, next_cursor) = app.store.list_jobs(owner, state, p.cursor.as_deref(), limit).await?;
    Ok(Json(JobList { jobs, next_cursor }))
}

/// Cancel one of your jobs (an admin: any job): its tasks are revoked; running workers
/// stop within a heartbeat.
#[utoipa::path(post, path = "/v1/jobs/{id}/cancel", tag = "jobs", params(("id" = String, Path)),
    responses((status = 200, body = JobView), (status = 404, body = mst_proto::ErrorBody), (status = 409, body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn cancel(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<JobView>, ApiError> {
    let user = caller.require(CALLERS)?;
    let id = job_id(&id)?;
    // An admin may cancel any job; anyone else only their own.
    let owner = if user.role == Role::Admin { None } else { Some(user.id.as_str()) };
    match app.store.cancel(id, owner).await? {
        (Cancelled::Done, ms) => {
            app.metrics.job_finished(JobState::Cancelled, ms.unwrap_or(0));
            app.wake(false);
        }
        (Cancelled::NotFound, _) => return Err(ApiError::not_found("job")),
        (Cancelled::AlreadyFinished(JobState::Cancelled), _) => {}
        (Cancelled::AlreadyFinished(s), _) => {
            return Err(ApiError::new(
                ErrorCode::JobFinished,
                format!("The job already {}; there is nothing to cancel.", s.as_str()),
            ));
        }
    }
    let view = app.store.job_view(id, owner).await?.ok_or_else(|| ApiError::not_found("job"))?;
    Ok(Json(view))
}
