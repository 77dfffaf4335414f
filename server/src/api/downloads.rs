//! Downloads: results and candidates as SVG, PNG or JSON, and the mask as used.
//! Geometry is stored once (the engine's Candidate JSON); SVG and PNG are drawn from it
//! on request, so every format always agrees.

use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::Response;
use mst_proto::ErrorCode;

use super::error::ApiError;
use super::job_id;
use crate::SharedApp;
use crate::auth::Caller;
use crate::store::users::Role;

const CALLERS: &[Role] = &[Role::User, Role::Admin];

#[derive(Clone, Copy)]
enum Format {
    Svg,
    Png,
    Json,
}

/// `3.svg` → (3, Svg).
fn parse_file(file: &str) -> Result<(u64, Format), ApiError> {
    let nf = || ApiError::new(ErrorCode::NotFound, "Downloads are named N.svg, N.png or N.json.");
    let (n, ext) = file.rsplit_once('.').ok_or_else(nf)?;
    let fmt = match ext {
        "svg" => Format::Svg,
        "png" => Format::Png,
        "json" => Format::Json,
        _ => return Err(nf()),
    };
    // Seeds go up to `bounds::MAX_SEED` (13 digits).
    if n.is_empty() || n.len() > 13 || !n.bytes().all(|b| b.is_ascii_digit()) {
        return Err(nf());
    }
    Ok((n.parse().map_err(|_| nf())?, fmt))
}

/// The job (the caller's own), the number and the format a download names.
async fn requested<'a>(
    app: &SharedApp,
    caller: &Caller,
    id: &'a str,
    file: &str,
) -> Result<(&'a str, u64, Format), ApiError> {
    let id = job_id(id)?;
    owned(app, caller, id).await?;
    let (n, fmt) = parse_file(file)?;
    Ok((id, n, fmt))
}

async fn owned(app: &SharedApp, caller: &Caller, id: &str) -> Result<(), ApiError> {
    let user = caller.require(CALLERS)?;
    match app.store.job_spec(id).await? {
        Some((owner, _, _)) if owner == user.id || user.role == Role::Admin => Ok(()),
        _ => Err(ApiError::not_found("job")),
    }
}

async fn render(app: &SharedApp, task: &str, fmt: Format, name: String) -> Result<Response, ApiError> {
    let json = app
        .store
        .task_result(task)
        .await?
        .ok_or_else(|| ApiError::new(ErrorCode::NotReady, "That candidate has not arrived yet."))?;
    let engine = app.engine.clone();
    let size = app.cfg.canvas.max(512);
    let (ct, bytes, ext) = tokio::task::spawn_blocking(move || -> Result<_, ApiError> {
        Ok(match fmt {
            Format::Svg => ("image/svg+xml", engine.svg(&json)?.into_bytes(), "svg"),
            Format::Png => ("image/png", engine.png(&json, size)?, "png"),
            Format::Json => ("application/json", json.into_bytes(), "json"),
        })
    })
    .await
    .map_err(|_| ApiError::new(ErrorCode::Internal, "Rendering failed unexpectedly."))??;
    Ok(Response::builder()
        .header(header::CONTENT_TYPE, ct)
        .header(header::CONTENT_DISPOSITION, format!("inline; filename=\"{name}.{ext}\""))
        .body(Body::from(bytes))
        .unwrap_or_default())
}

/// A ranked result: `/v1/jobs/{id}/results/{rank}.{svg|png|json}`.
#[utoipa::path(get, path = "/v1/jobs/{id}/results/{file}", tag = "downloads",
    params(("id" = String, Path), ("file" = String, Path, description = "RANK.svg, RANK.png or RANK.json (1 = best)")),
    responses((status = 200, description = "image/svg+xml, image/png or application/json"), (status = 404, body = mst_proto::ErrorBody), (status = 409, body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn result(
    State(app): State<SharedApp>,
    caller: Caller,
    Path((id, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let (id, rank, fmt) = requested(&app, &caller, &id, &file).await?;
    let rank = u32::try_from(rank).map_err(|_| ApiError::new(ErrorCode::NotReady, "No result of that rank."))?;
    let task = app.store.result_task(id, rank).await?.ok_or_else(|| {
        ApiError::new(ErrorCode::NotReady, "No result of that rank (yet): results appear when the job succeeds.")
    })?;
    render(&app, &task, fmt, format!("{id}-result-{rank}")).await
}

/// A global candidate by seed: `/v1/jobs/{id}/candidates/{seed}.{svg|png|json}`.
#[utoipa::path(get, path = "/v1/jobs/{id}/candidates/{file}", tag = "downloads",
    params(("id" = String, Path), ("file" = String, Path, description = "SEED.svg, SEED.png or SEED.json")),
    responses((status = 200, description = "image/svg+xml, image/png or application/json"), (status = 404, body = mst_proto::ErrorBody), (status = 409, body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn candidate(
    State(app): State<SharedApp>,
    caller: Caller,
    Path((id, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let (id, seed, fmt) = requested(&app, &caller, &id, &file).await?;
    render(&app, &format!("{id}.g{seed}"), fmt, format!("{id}-candidate-{seed}")).await
}

/// The mask as used, as PNG (overlay results on it or re-score them).
#[utoipa::path(get, path = "/v1/jobs/{id}/mask.png", tag = "downloads", params(("id" = String, Path)),
    responses((status = 200, description = "image/png: the mask as used"), (status = 404, body = mst_proto::ErrorBody)), security(("bearer" = [])))]
pub async fn mask(State(app): State<SharedApp>, caller: Caller, Path(id): Path<String>) -> Result<Response, ApiError> {
    let id = job_id(&id)?;
    owned(&app, &caller, id).await?;
    let png = mask_png(&app, id).await?;
    Ok(Response::builder().header(header::CONTENT_TYPE, "image/png").body(Body::from(png)).unwrap_or_default())
}

pub async fn mask_png(app: &SharedApp, id: &str) -> Result<Vec<u8>, ApiError> {
    crate::masks::canvas_png(app, id, app.cfg.canvas).await
}
