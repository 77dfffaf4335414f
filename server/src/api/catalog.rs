//! The catalogue: built-in shapes (with PNG thumbnails) and installed fonts. Public.

use axum::Json;
use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::Response;
use mst_proto::{ErrorCode, FontList, ShapeInfo, ShapeList};

use super::error::ApiError;
use crate::SharedApp;

/// Built-in shapes.
#[utoipa::path(get, path = "/v1/shapes", tag = "catalog", responses((status = 200, body = ShapeList)))]
pub async fn shapes(State(app): State<SharedApp>) -> Json<ShapeList> {
    let shapes = app
        .engine
        .shapes()
        .into_iter()
        .map(|(name, synonyms, emoji)| ShapeInfo {
            thumbnail: format!("/v1/shapes/{}.png", name.replace(' ', "%20")),
            name,
            synonyms,
            emoji,
        })
        .collect();
    Json(ShapeList { shapes })
}

/// A shape's thumbnail: `/v1/shapes/{name}.png`.
#[utoipa::path(get, path = "/v1/shapes/{file}", tag = "catalog", params(("file" = String, Path, description = "NAME.png")),
    responses((status = 200, description = "image/png"), (status = 404, body = mst_proto::ErrorBody)))]
pub async fn thumbnail(State(app): State<SharedApp>, Path(file): Path<String>) -> Result<Response, ApiError> {
    let name = file
        .strip_suffix(".png")
        .filter(|n| {
            !n.is_empty()
                && n.len() <= 64
                && n.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-' || b == b' ')
        })
        // Names may hold spaces ("maple leaf"): the path arrives percent-decoded.
        .ok_or_else(|| ApiError::new(ErrorCode::NotFound, "Thumbnails are named NAME.png."))?
        .to_string();
    let engine = app.engine.clone();
    let png = tokio::task::spawn_blocking(move || engine.thumbnail(&name))
        .await
        .map_err(|_| ApiError::new(ErrorCode::Internal, "Rendering failed unexpectedly."))??;
    Ok(Response::builder()
        .header(header::CONTENT_TYPE, "image/png")
        .header(header::CACHE_CONTROL, "public, max-age=86400")
        .body(Body::from(png))
        .unwrap_or_default())
}

/// Installed fonts (by name: clients never send font paths).
#[utoipa::path(get, path = "/v1/fonts", tag = "catalog", responses((status = 200, body = FontList)))]
pub async fn fonts(State(app): State<SharedApp>) -> Json<FontList> {
    Json(FontList { fonts: app.engine.fonts() })
}
