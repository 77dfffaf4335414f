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
//! Signing in as the local user (`GET /studio/local-key`). The single-machine default
//! must open signed in; the only key it has is the local admin's, in `DATA/admin.key`
//! (written at first start, mode 0600). This endpoint hands that key to the page, and
//! only when all of these hold (otherwise it is a plain 404, as if it did not exist):
//! - the server is bound to a loopback address, so every caller is on this machine;
//! - the request's `Host` is a loopback name (`127.0.0.1`, `localhost`, `[::1]`, any
//!   port), so a DNS-rebinding page (whose Host is its own name) cannot read it;
//! - the browser marks the request `Sec-Fetch-Site: same-origin`, so it comes from the
//!   studio page itself (other sites are also stopped by the same-origin policy: the
//!   server sends no CORS headers).
//!
//! The response is `no-store`. The trade-off: on a loopback-bound server any process of
//! any OS user of this machine can ask for the key (a header is easy to forge outside a
//! browser), where the file itself is readable by its owner only. That is the meaning of
//! the single-machine default ("this machine is yours"); bind to another address (and
//! hand out user keys) on a shared host, which turns this endpoint off.

use std::sync::OnceLock;

use axum::Router;
use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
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

/// `/`, `/studio/local-key` and `/studio/{version}/{file}`.
pub fn router() -> Router<SharedApp> {
    Router::new()
        .route("/", get(index))
        .route("/studio/local-key", get(local_key))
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

fn loopback_host(headers: &HeaderMap) -> bool {
    let Some(host) = headers.get(header::HOST).and_then(|v| v.to_str().ok()) else { return false };
    let name = if let Some(rest) = host.strip_prefix('[') {
        rest.split(']').next().unwrap_or("")
    } else {
        host.rsplit_once(':').map_or(host, |(n, _)| n)
    };
    name.eq_ignore_ascii_case("localhost") || name.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// `GET /studio/local-key`: the local admin key, under the conditions in the module docs.
pub async fn local_key(State(app): State<SharedApp>, headers: HeaderMap) -> Result<Response, ApiError> {
    let nf = || ApiError::new(ErrorCode::NotFound, "There is nothing at this path.");
    let same_origin = headers.get("sec-fetch-site").is_some_and(|v| v.as_bytes() == b"same-origin");
    if !app.cfg.bind.ip().is_loopback() || !loopback_host(&headers) || !same_origin {
        return Err(nf());
    }
    let key = std::fs::read_to_string(app.cfg.data.join("admin.key")).map_err(|_| nf())?;
    let key = key.trim();
    if key.is_empty() || app.store.user_by_key(key).await?.is_none() {
        return Err(nf());
    }
    let body = serde_json::json!({ "key": key, "name": "admin", "role": "admin" }).to_string();
    let mut res = (StatusCode::OK, [(header::CONTENT_TYPE, "application/json")], body).into_response();
    res.headers_mut().insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    Ok(res)
}

#[cfg(test)]
mod tests;
