//! The catalogue: built-in shapes (with PNG thumbnails) and installed fonts. Public.

use axum::Json;
use axum::body::Body;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::Response;
use mst_proto::{ErrorCode, FontList, ShapeList};

use super::error::ApiError;
use crate::SharedApp;

/// The query of `GET /v1/shapes`.
#[derive(serde::Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ShapeParams {
    /// Search: a word in English, Chinese, Japanese, Korean or Arabic (up to 100
    /// characters). Ranked: exact name (the shape's name, emoji or CLDR name), synonym,
    /// CLDR keyword, a word starting with `q`, a name or keyword containing it.
    q: Option<String>,
    /// From a previous page's `next_cursor`.
    cursor: Option<String>,
    /// Page size, 1..=200 (default 50).
    limit: Option<String>,
}

const SHAPES_PAGE: usize = 50;
pub const SHAPES_PAGE_MAX: usize = 200;
/// The longest `q`, in characters.
pub const MAX_QUERY: usize = 100;

/// Built-in shapes, a page at a time: all of them in the library's order (the
/// hand-chosen ones first), or with `q` those it finds, best first.
#[utoipa::path(get, path = "/v1/shapes", tag = "catalog", params(ShapeParams),
    responses((status = 200, body = ShapeList), (status = 400, body = mst_proto::ErrorBody)))]
pub async fn shapes(
    State(app): State<SharedApp>,
    params: Result<Query<ShapeParams>, axum::extract::rejection::QueryRejection>,
) -> Result<Json<ShapeList>, ApiError> {
    let Query(p) = params.map_err(|e| {
        ApiError::new(ErrorCode::InvalidQuery, format!("The query string is not valid: {}.", e.body_text()))
    })?;
    let query = p.q.as_deref().map(str::trim).filter(|q| !q.is_empty());
    if query.is_some_and(|q| q.chars().count() > MAX_QUERY) {
        return Err(ApiError::new(ErrorCode::InvalidQuery, format!("'q' must be at most {MAX_QUERY} characters.")));
    }
    let offset = match p.cursor.as_deref() {
        None => 0,
        Some(c) => c
            .parse::<usize>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| ApiError::new(ErrorCode::InvalidCursor, "That cursor is not one this server issued."))?,
    };
    let limit = match p.limit.as_deref() {
        None => SHAPES_PAGE,
        Some(s) => s.parse::<usize>().ok().filter(|n| (1..=SHAPES_PAGE_MAX).contains(n)).ok_or_else(|| {
            ApiError::new(ErrorCode::InvalidQuery, format!("'limit' must be a number from 1 to {SHAPES_PAGE_MAX}."))
        })?,
    };
    let (shapes, total) = app.engine.shapes(query, offset, limit);
    let next_cursor = (offset + limit < total).then(|| (offset + limit).to_string());
    Ok(Json(ShapeList { shapes, total: total as u32, next_cursor }))
}

/// A shape's thumbnail: `/v1/shapes/{name}.png`.
#[utoipa::path(get, path = "/v1/shapes/{file}", tag = "catalog", params(("file" = String, Path, description = "NAME.png")),
    responses((status = 200, description = "image/png"), (status = 404, body = mst_proto::ErrorBody)))]
pub async fn thumbnail(State(app): State<SharedApp>, Path(file): Path<String>) -> Result<Response, ApiError> {
    let name = file
        .strip_suffix(".png")
        .filter(|n| {
            !n.is_empty() && n.len() <= 64 && n.bytes().all(|b| b.is_ascii_alphanumeric() || b"_- '".contains(&b))
        })
        // Names may hold spaces and apostrophes ("maple leaf", "man's shoe"): the path
        // arrives percent-decoded.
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
