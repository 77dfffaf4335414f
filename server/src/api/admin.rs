//! Admin: create users (their key is shown once) and audit a job's tasks.

use axum::Json;
use axum::extract::{Path, Request, State};
use axum::http::StatusCode;
use mst_proto::ErrorCode;
use serde::{Deserialize, Serialize};

use super::error::{ApiError, json_body};
use super::job_id;
use crate::SharedApp;
use crate::auth::Caller;
use crate::store::users::Role;

/// The longest user name (letters, digits, `-_.@`).
pub const MAX_USER_NAME: usize = 64;

#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewUser {
    pub name: String,
    /// user | admin | worker
    pub role: String,
}

#[derive(Serialize, utoipa::ToSchema)]
pub struct CreatedUser {
    pub id: String,
    pub name: String,
    pub role: String,
    /// The bearer key: shown once, stored only as a hash.
    pub key: String,
}

/// Create a user with an API key (admin only).
#[utoipa::path(post, path = "/v1/admin/users", tag = "admin", request_body = NewUser,
    responses((status = 201, body = CreatedUser), (status = 409, body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn create_user(
    State(app): State<SharedApp>,
    caller: Caller,
    req: Request,
) -> Result<(StatusCode, Json<CreatedUser>), ApiError> {
    caller.require(&[Role::Admin])?;
    let body: NewUser = json_body(req, app.cfg.max_json).await?;
    if body.name.is_empty()
        || body.name.len() > MAX_USER_NAME
        || !body.name.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.@".contains(&b))
    {
        return Err(ApiError::field("'name' must be 1 to 64 letters, digits or - _ . @."));
    }
    let role = Role::parse(&body.role).ok_or_else(|| ApiError::field("'role' must be user, admin or worker."))?;
    match app.store.create_user(&body.name, role).await? {
        Some((u, key)) => {
            Ok((StatusCode::CREATED, Json(CreatedUser { id: u.id, name: u.name, role: role.as_str().into(), key })))
        }
        None => Err(ApiError::new(ErrorCode::NameTaken, "A user with that name exists already.")),
    }
}

/// Every task of a job, with attempts and accepted completions (admin only).
#[utoipa::path(get, path = "/v1/admin/jobs/{id}/tasks", tag = "admin", params(("id" = String, Path)),
    responses((status = 200, description = "{ tasks: [{ id, kind, seed, state, attempts, completions, worker, error }] }"), (status = 404, body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn job_tasks(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<serde_json::Value>, ApiError> {
    caller.require(&[Role::Admin])?;
    let id = job_id(&id)?;
    if app.store.job_spec(id).await?.is_none() {
        return Err(ApiError::not_found("job"));
    }
    Ok(Json(serde_json::json!({ "tasks": app.store.job_tasks(id).await? })))
}

/// Row counts of the store's tables (admin only).
#[utoipa::path(get, path = "/v1/admin/stats", tag = "admin", responses((status = 200, description = "row counts per table")),
    security(("bearer" = [])))]
pub async fn stats(State(app): State<SharedApp>, caller: Caller) -> Result<Json<serde_json::Value>, ApiError> {
    caller.require(&[Role::Admin])?;
    let counts = app.store.table_counts().await?;
    Ok(Json(serde_json::Value::Object(counts.into_iter().map(|(k, v)| (k.to_string(), v.into())).collect())))
}

/// The longest retention a purge accepts, in days (ten years).
pub const MAX_PURGE_DAYS: u32 = 3650;

#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Purge {
    /// Delete jobs that finished more than this many days ago (0: every finished job).
    pub older_than_days: u32,
}

/// Delete finished jobs older than a cut-off with their candidates, events and masks
/// (admin only). Jobs in flight are never touched. `--keep-days` does the same on a timer.
#[utoipa::path(post, path = "/v1/admin/purge", tag = "admin", request_body = Purge,
    responses((status = 200, body = crate::store::retention::Purged, description = "what was deleted")),
    security(("bearer" = [])))]
pub async fn purge(
    State(app): State<SharedApp>,
    caller: Caller,
    req: Request,
) -> Result<Json<crate::store::retention::Purged>, ApiError> {
    caller.require(&[Role::Admin])?;
    let body: Purge = json_body(req, app.cfg.max_json).await?;
    if body.older_than_days > MAX_PURGE_DAYS {
        return Err(ApiError::field(format!("'older_than_days' must be 0 to {MAX_PURGE_DAYS}.")));
    }
    let purged = app.store.purge_finished(body.older_than_days as i64 * 86_400_000).await?;
    tracing::info!(jobs = purged.jobs, tasks = purged.tasks, "admin purge");
    Ok(Json(purged))
}
