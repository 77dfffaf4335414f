//! The studio: one static page (`server/studio/`: index.html, style.css and the page's
//! ES modules, `main.js` first) that works against the same `/v1` API as any client. The
//! files are embedded in the binary; there is no build step.
//!
//! Caching: `/` is `no-cache` (always revalidated, with an ETag) and names every file
//! under `/studio/VERSION/`, VERSION a hash of all of them. The modules import each other
//! by relative URL (`./api.js`), so their imports resolve under the same VERSION without
//! rewriting. The files are therefore cached for a year as immutable: a new binary changes
//! VERSION, browsers fetch every file anew, and one page never mixes modules of two builds
//! (a path with another VERSION is a 404, not today's file under yesterday's name).
//!
//! Signing in as the local user: the link a loopback-bound server prints at start
//! ([`crate::signin`]), whose one-time token the page trades at `POST /studio/sign-in`
//! ([`super::signin`]). No key is ever handed out for a header.

use std::sync::OnceLock;

use axum::Router;
use axum::body::Body;
use axum::extract::Path;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use mst_proto::ErrorCode;
use sha2::{Digest, Sha256};

use super::error::ApiError;
use crate::SharedApp;

const INDEX: &str = include_str!("../../studio/index.html");
const JS: &str = "text/javascript; charset=utf-8";

/// Every file the page loads: its name under `/studio/VERSION/`, content and type. A
/// module missing here is a failed import in the browser (a test below reads the folder).
const FILES: &[(&str, &str, &str)] = &[
    ("style.css", include_str!("../../studio/style.css"), "text/css; charset=utf-8"),
    ("favicon.svg", include_str!("../../studio/favicon.svg"), "image/svg+xml"),
    ("main.js", include_str!("../../studio/main.js"), JS),
    ("api.js", include_str!("../../studio/api.js"), JS),
    ("events.js", include_str!("../../studio/events.js"), JS),
    ("mask.js", include_str!("../../studio/mask.js"), JS),
    ("language.js", include_str!("../../studio/language.js"), JS),
    ("format.js", include_str!("../../studio/format.js"), JS),
    ("dom.js", include_str!("../../studio/dom.js"), JS),
    ("images.js", include_str!("../../studio/images.js"), JS),
    ("draw.js", include_str!("../../studio/draw.js"), JS),
    ("preview.js", include_str!("../../studio/preview.js"), JS),
    ("shape.js", include_str!("../../studio/shape.js"), JS),
    ("picker.js", include_str!("../../studio/picker.js"), JS),
    ("compose.js", include_str!("../../studio/compose.js"), JS),
    ("results.js", include_str!("../../studio/results.js"), JS),
    ("job.js", include_str!("../../studio/job.js"), JS),
    ("history.js", include_str!("../../studio/history.js"), JS),
];

/// `/`, `/studio/sign-in` and `/studio/{version}/{file}`.
pub fn router() -> Router<SharedApp> {
    Router::new()
        .route("/", get(index))
        .route("/studio/sign-in", post(super::signin::sign_in))
        .route("/studio/{version}/{file}", get(asset))
}

fn short_hash(parts: &[&str]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        // Length-prefixed, so moving text from one file to the next changes the hash too.
        h.update((p.len() as u64).to_le_bytes());
        h.update(p.as_bytes());
    }
    crate::store::hex(&h.finalize()[..8])
}

/// The studio as served (computed once): its VERSION, the page and the page's ETag.
struct Page {
    version: String,
    html: String,
    etag: String,
}

fn page() -> &'static Page {
    static PAGE: OnceLock<Page> = OnceLock::new();
    PAGE.get_or_init(|| {
        let contents: Vec<&str> = FILES.iter().flat_map(|(name, body, _)| [*name, *body]).collect();
        let version = short_hash(&contents);
        // Every module is fetched at once, not level by level as the imports are found.
        let preload: String = FILES
            .iter()
            .filter(|(name, _, ct)| *ct == JS && *name != "main.js")
            .map(|(name, _, _)| format!("<link rel=\"modulepreload\" href=\"/studio/{version}/{name}\">\n"))
            .collect();
        let html = INDEX.replace("{{MODULEPRELOAD}}\n", &preload).replace("{{V}}", &version);
        let etag = format!("\"{}\"", short_hash(&[&html]));
        Page { version, html, etag }
    })
}

/// The file at `/studio/{version}/{file}`: its content and type; `None` for another
/// version or an unknown name.
fn lookup(version: &str, file: &str) -> Option<(&'static str, &'static str)> {
    if version != page().version {
        return None;
    }
    FILES.iter().find(|(name, _, _)| *name == file).map(|(_, body, ct)| (*body, *ct))
}

fn etag_of(body: &str) -> String {
    format!("\"{}\"", short_hash(&[body]))
}

/// 200 with the body, or 304 when the client's `If-None-Match` already has it.
fn serve(
    headers: &HeaderMap,
    body: &'static str,
    etag: String,
    content_type: &'static str,
    cache: &'static str,
) -> Response {
    let fresh = headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|t| t.trim() == etag || t.trim() == "*"));
    let mut res = if fresh { StatusCode::NOT_MODIFIED.into_response() } else { Body::from(body).into_response() };
    let h = res.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static(cache));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    if let Ok(v) = HeaderValue::from_str(&etag) {
        h.insert(header::ETAG, v);
    }
    res
}

/// `GET /`: the studio page.
pub async fn index(headers: HeaderMap) -> Response {
    let page = page();
    let mut res = serve(&headers, &page.html, page.etag.clone(), "text/html; charset=utf-8", "no-cache");
    let h = res.headers_mut();
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' blob: data:; script-src 'self'; style-src 'self'; \
             connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
        ),
    );
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    res
}

/// `GET /studio/{version}/{file}`: the page's modules, style sheet and icon.
pub async fn asset(headers: HeaderMap, Path((version, file)): Path<(String, String)>) -> Result<Response, ApiError> {
    let Some((body, ct)) = lookup(&version, &file) else {
        return Err(ApiError::new(
            ErrorCode::NotFound,
            "The studio has no such file in this version (if the server was updated, reload the page).",
        ));
    };
    Ok(serve(&headers, body, etag_of(body), ct, "public, max-age=31536000, immutable"))
}

#[cfg(test)]
mod tests;
