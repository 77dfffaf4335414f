//! The HTTP surface. One file per resource:
//! [`jobs`] (submit, get, list, cancel), [`submission`] (what a submitted job must be),
//! [`downloads`] (SVG/PNG/JSON, masks),
//! [`events`] (SSE), [`catalog`] (shapes, fonts), [`worker`] (lease protocol),
//! [`admin`] (users, task audit, purge), [`health`] (healthz, readyz, metrics, studio page),
//! [`body`] (early 413 on a declared length, the deadline on slow bodies),
//! [`openapi`] (the document), [`studio`] (the page) and [`signin`] (its local sign-in).

pub mod admin;
pub mod body;
pub mod catalog;
pub mod downloads;
pub mod error;
pub mod events;
pub mod health;
pub mod jobs;
pub mod json_integers;
pub mod openapi;
pub mod signin;
pub mod studio;
pub mod submission;
pub mod worker;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use mst_proto::ErrorCode;

use crate::SharedApp;
use error::ApiError;

pub fn router(app: SharedApp) -> Router {
    // Upload-sized bodies only where uploads go; every reader enforces its own limit too.
    let upload_limit = body::limit_for(&app.cfg, &axum::http::Method::POST, "/v1/jobs");
    Router::new()
        .merge(studio::router())
        .route("/healthz", get(health::healthz))
        .route("/readyz", get(health::readyz))
        .route("/metrics", get(health::metrics))
        .route("/v1/openapi.json", get(openapi::document))
        .route("/v1/jobs", post(jobs::submit).get(jobs::list).layer(DefaultBodyLimit::max(upload_limit)))
        .route("/v1/jobs/{id}", get(jobs::get))
        .route("/v1/jobs/{id}/cancel", post(jobs::cancel))
        .route("/v1/jobs/{id}/events", get(events::stream))
        .route("/v1/jobs/{id}/mask.png", get(downloads::mask))
        .route("/v1/jobs/{id}/results/{file}", get(downloads::result))
        .route("/v1/jobs/{id}/candidates/{file}", get(downloads::candidate))
        .route("/v1/shapes", get(catalog::shapes))
        .route("/v1/shapes/{file}", get(catalog::thumbnail))
        .route("/v1/fonts", get(catalog::fonts))
        .route("/v1/worker/lease", post(worker::lease))
        .route("/v1/worker/tasks/{id}/heartbeat", post(worker::heartbeat))
        .route("/v1/worker/tasks/{id}/complete", post(worker::complete))
        .route("/v1/worker/tasks/{id}/fail", post(worker::fail))
        .route("/v1/worker/tasks/{id}/release", post(worker::release))
        .route("/v1/worker/tasks/{id}/{action}", post(worker::unknown_action))
        .route("/v1/worker/jobs/{id}/mask", get(worker::mask))
        .route("/v1/admin/users", post(admin::create_user))
        .route("/v1/admin/jobs/{id}/tasks", get(admin::job_tasks))
        .route("/v1/admin/stats", get(admin::stats))
        .route("/v1/admin/purge", post(admin::purge))
        .fallback(|| async { ApiError::new(ErrorCode::NotFound, "There is nothing at this path.") })
        .method_not_allowed_fallback(|| async {
            ApiError::new(ErrorCode::MethodNotAllowed, "This path does not accept that method.")
        })
        .layer(DefaultBodyLimit::max(app.cfg.max_json))
        .layer(axum::middleware::from_fn_with_state(app.clone(), body::guard))
        .with_state(app)
}

/// Checks a job id from the path (so `../etc` and friends never reach the store).
pub fn job_id(id: &str) -> Result<&str, ApiError> {
    if crate::store::is_id('j', id) {
        Ok(id)
    } else {
        Err(ApiError::new(ErrorCode::InvalidId, "That is not a job id (they look like j0193c1f2a4b71a2b3c4d)."))
    }
}
