//! The studio: one static page (`server/studio/`: index.html, app.js, style.css) that
//! works against the same `/v1` API as any client. The files are embedded in the binary;
//! there is no build step.
//!
//! Caching: `/` is `no-cache` (always revalidated, with an ETag) and names the assets
//! with `?v=HASH` of their content, so the assets themselves are cached for a year as
//! immutable: a new binary changes the hash, and browsers fetch the new files.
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
const APP_JS: &str = include_str!("../../studio/app.js");
const STYLE_CSS: &str = include_str!("../../studio/style.css");
const FAVICON: &str = include_str!("../../studio/favicon.svg");

/// `/`, `/studio/local-key` and `/studio/{file}`.
pub fn router() -> Router<SharedApp> {
    Router::new().route("/", get(index)).route("/studio/local-key", get(local_key)).route("/studio/{file}", get(asset))
}

fn short_hash(parts: &[&str]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p.as_bytes());
    }
    crate::store::hex(&h.finalize()[..8])
}

/// The page with asset URLs versioned, and its ETag (computed once).
fn page() -> &'static (String, String) {
    static PAGE: OnceLock<(String, String)> = OnceLock::new();
    PAGE.get_or_init(|| {
        let v = short_hash(&[APP_JS, STYLE_CSS, FAVICON]);
        let html = INDEX.replace("{{V}}", &v);
        let etag = format!("\"{}\"", short_hash(&[&html]));
        (html, etag)
    })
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
    let (html, etag) = page();
    let mut res = serve(&headers, html, etag.clone(), "text/html; charset=utf-8", "no-cache");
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

/// `GET /studio/{file}`: the page's script, style sheet and icon.
pub async fn asset(headers: HeaderMap, Path(file): Path<String>) -> Result<Response, ApiError> {
    let (body, ct) = match file.as_str() {
        "app.js" => (APP_JS, "text/javascript; charset=utf-8"),
        "style.css" => (STYLE_CSS, "text/css; charset=utf-8"),
        "favicon.svg" => (FAVICON, "image/svg+xml"),
        _ => return Err(ApiError::new(ErrorCode::NotFound, "The studio has no such file.")),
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
