//! Liveness, readiness, metrics, and the studio page.

use axum::extract::State;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use mst_proto::ErrorCode;

use super::error::ApiError;
use crate::SharedApp;

/// The process is up.
#[utoipa::path(get, path = "/healthz", tag = "operations", responses((status = 200, description = "the process is up")))]
pub async fn healthz() -> &'static str {
    "ok\n"
}

/// The store answers and the server is not draining (503 otherwise).
#[utoipa::path(get, path = "/readyz", tag = "operations", responses((status = 200, description = "ready"), (status = 503, body = mst_proto::ErrorBody)))]
pub async fn readyz(State(app): State<SharedApp>) -> Result<&'static str, ApiError> {
    if app.draining.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(ApiError::new(ErrorCode::Unavailable, "The server is shutting down."));
    }
    // Not ready, rather than broken: a probe should route around it, not page someone.
    // Answered within 2 s either way: a probe's own timeout is short, and a pool
    // waiting to reconnect would otherwise hold the answer for its acquire timeout.
    let probe = sqlx::query("SELECT 1").execute(&app.store.read);
    match tokio::time::timeout(std::time::Duration::from_secs(2), probe).await {
        Ok(Ok(_)) => {}
        Ok(Err(e)) => {
            tracing::warn!("readiness: the store does not answer: {e}");
            return Err(ApiError::new(ErrorCode::Unavailable, "The store does not answer."));
        }
        Err(_) => {
            tracing::warn!("readiness: the store did not answer within 2 s");
            return Err(ApiError::new(ErrorCode::Unavailable, "The store does not answer."));
        }
    }
    Ok("ready\n")
}

#[utoipa::path(get, path = "/metrics", tag = "operations", responses((status = 200, description = "Prometheus text format: the cluster's counts, from the store"), (status = 503, body = mst_proto::ErrorBody)))]
pub async fn metrics(State(app): State<SharedApp>) -> Result<Response, ApiError> {
    let unavailable = |what: &str, e: sqlx::Error| {
        tracing::warn!("{what} for /metrics: {e}");
        ApiError::new(ErrorCode::Unavailable, "The store does not answer.")
    };
    app.metrics.flush(&app.store).await.map_err(|e| unavailable("counters", e))?;
    let stored = app.store.counters().await.map_err(|e| unavailable("counters", e))?;
    let queue = app.store.queue_depth().await.map_err(|e| unavailable("queue depth", e))?;
    let pools = app.store.pools(crate::store::now_ms()).await.map_err(|e| unavailable("worker pools", e))?;
    let text = crate::metrics::Metrics::render(&stored, &crate::metrics::Gauges { queue, pools });
    Ok((StatusCode::OK, [(header::CONTENT_TYPE, "text/plain; version=0.0.4")], text).into_response())
}
