//! The API's error type: every failure is `{ "error": { "code", "message" } }` with the
//! status its code implies. Nothing a client sends reaches a panic.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use mst_proto::{ErrorBody, ErrorCode};

#[derive(Debug, Clone)]
pub struct ApiError {
    pub code: ErrorCode,
    pub message: String,
    /// Seconds, for 429 and 503.
    pub retry_after: Option<u64>,
}

impl ApiError {
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        ApiError { code, message: message.into(), retry_after: None }
    }
    pub fn not_found(what: &str) -> Self {
        ApiError::new(ErrorCode::NotFound, format!("No {what} with that id exists."))
    }
    pub fn field(message: impl Into<String>) -> Self {
        ApiError::new(ErrorCode::InvalidField, message)
    }
}

impl From<sqlx::Error> for ApiError {
    fn from(e: sqlx::Error) -> Self {
        // The database is away (restarting, failing over): nothing was changed, so the
        // client may simply retry; a load balancer sees /readyz fail meanwhile.
        if crate::store::is_unavailable(&e) {
            tracing::warn!("store unavailable: {e}");
            let mut err = ApiError::new(ErrorCode::Unavailable, "The store does not answer just now; please retry.");
            err.retry_after = Some(1);
            return err;
        }
        tracing::error!("store error: {e}");
        ApiError::new(ErrorCode::Internal, "The store failed; please retry.")
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.code.status()).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let mut res = (status, axum::Json(ErrorBody::new(self.code, self.message))).into_response();
        if let Some(s) = self.retry_after {
            res.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        res
    }
}

/// Parses a JSON body, telling syntax errors (400) from wrong fields (422). A number
/// with an integral value is an integer however it is written (`2.0`, `2e0`), as JSON
/// Schema and so the OpenAPI document's `integer` say ([`super::json_integers`]).
pub fn parse_json<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, ApiError> {
    let body = super::json_integers::rewrite(body);
    serde_json::from_slice(&body).map_err(|e| {
        use serde_json::error::Category;
        match e.classify() {
            Category::Data => ApiError::field(format!("The body's fields are not valid: {e}.")),
            _ => ApiError::new(ErrorCode::InvalidJson, format!("The body is not valid JSON: {e}.")),
        }
    })
}

/// Reads a whole body up to `limit` bytes (413 beyond, 408 when it arrives too slowly).
pub async fn read_body(body: axum::body::Body, limit: usize) -> Result<bytes::Bytes, ApiError> {
    axum::body::to_bytes(body, limit).await.map_err(|e| {
        if let Some(t) = timeout_of(&e) {
            return t;
        }
        ApiError::new(ErrorCode::PayloadTooLarge, format!("The body is larger than the {limit}-byte limit."))
    })
}

/// The 408 for an error that is a body arriving too slowly (see [`super::body`]).
pub fn timeout_of(e: &(dyn std::error::Error + 'static)) -> Option<ApiError> {
    let mut cur = Some(e);
    while let Some(e) = cur {
        if let Some(t) = e.downcast_ref::<super::body::TimedOut>() {
            return Some(super::body::timeout_error(t.millis()));
        }
        cur = e.source();
    }
    None
}

/// Requires `Content-Type: application/json` (415 otherwise).
pub fn require_json(headers: &axum::http::HeaderMap) -> Result<(), ApiError> {
    let ct = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("");
    if ct.split(';').next().is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json")) {
        Ok(())
    } else {
        Err(ApiError::new(ErrorCode::UnsupportedMediaType, "Send the body as 'Content-Type: application/json'."))
    }
}

/// Reads and parses a JSON request body with the configured limit.
pub async fn json_body<T: serde::de::DeserializeOwned>(
    req: axum::extract::Request,
    limit: usize,
) -> Result<T, ApiError> {
    require_json(req.headers())?;
    let bytes = read_body(req.into_body(), limit).await?;
    parse_json(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug, PartialEq)]
    struct Spec {
        candidates: u32,
        seed: u64,
        loss: f32,
    }

    #[test]
    fn integral_floats_are_integers_and_fractions_are_not() {
        let s: Spec = parse_json(br#"{"candidates": 4.0, "seed": 1722762403922.0, "loss": 3.0}"#).unwrap();
        assert_eq!(s, Spec { candidates: 4, seed: 1_722_762_403_922, loss: 3.0 });
        let s: Spec = parse_json(br#"{"candidates": 4e0, "seed": 0, "loss": -0.5}"#).unwrap();
        assert_eq!((s.candidates, s.loss), (4, -0.5));
        for bad in [r#"{"candidates": 4.5, "seed": 0, "loss": 0}"#, r#"{"candidates": -1.0, "seed": 0, "loss": 0}"#] {
            assert_eq!(parse_json::<Spec>(bad.as_bytes()).unwrap_err().code, ErrorCode::InvalidField, "{bad}");
        }
        assert_eq!(parse_json::<Spec>(b"{").unwrap_err().code, ErrorCode::InvalidJson);
        let too_big = r#"{"candidates": 1, "seed": 1e30, "loss": 0}"#;
        assert_eq!(parse_json::<Spec>(too_big.as_bytes()).unwrap_err().code, ErrorCode::InvalidField);
        let twice = r#"{"candidates": 1.0, "seed": 0, "loss": 0, "seed": 1}"#;
        assert_eq!(parse_json::<Spec>(twice.as_bytes()).unwrap_err().code, ErrorCode::InvalidField, "duplicates");
    }
}
