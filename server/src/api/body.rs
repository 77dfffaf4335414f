//! Request bodies at the door: refused at once when their declared length is over the
//! route's limit (a `Content-Length: 100000000` with two bytes behind it used to hold the
//! connection until the client gave up), and cut off with `408` when they arrive too
//! slowly (`--body-timeout-ms` for the whole body), so a slow client cannot hold a
//! handler — and the memory it reserved — for ever.

use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::extract::{Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use http_body::{Frame, SizeHint};
use mst_proto::ErrorCode;

use super::error::ApiError;
use crate::SharedApp;
use crate::config::Config;

/// The largest body a route takes: uploads where uploads go, JSON elsewhere.
pub fn limit_for(cfg: &Config, method: &Method, path: &str) -> usize {
    if method == Method::POST && path == "/v1/jobs" {
        cfg.max_upload + cfg.max_json + 16 * 1024
    } else if method == Method::POST && path.starts_with("/v1/worker/tasks/") && path.ends_with("/complete") {
        // A result carries a whole candidate: it may be as large as an upload.
        cfg.max_upload.max(cfg.max_json)
    } else {
        cfg.max_json
    }
}

/// The middleware: the early 413, then the body under its deadline.
pub async fn guard(State(app): State<SharedApp>, req: Request, next: Next) -> Response {
    let limit = limit_for(&app.cfg, req.method(), req.uri().path());
    let declared = req.headers().get(header::CONTENT_LENGTH).and_then(|v| v.to_str().ok()?.trim().parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        let e = ApiError::new(ErrorCode::PayloadTooLarge, format!("The body is larger than the {limit}-byte limit."));
        // The body is not read: the connection closes after the answer.
        let mut res = e.into_response();
        res.headers_mut().insert(header::CONNECTION, header::HeaderValue::from_static("close"));
        return res;
    }
    let within = Duration::from_millis(app.cfg.body_timeout_ms);
    next.run(req.map(|body| Body::new(Deadline::new(body, within)))).await
}

/// Why a body stopped: it did not arrive within its deadline.
#[derive(Debug)]
pub struct TimedOut(Duration);

impl std::fmt::Display for TimedOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the body did not arrive within {} ms", self.0.as_millis())
    }
}

impl std::error::Error for TimedOut {}

impl TimedOut {
    pub fn millis(&self) -> u64 {
        self.0.as_millis() as u64
    }
}

/// The API error for a body that timed out.
pub fn timeout_error(within_ms: u64) -> ApiError {
    ApiError::new(
        ErrorCode::RequestTimeout,
        format!("The body did not arrive within {within_ms} ms; send it faster, or in a smaller request."),
    )
}

/// A body that must be read in full within `within` of its first poll.
struct Deadline {
    inner: Body,
    within: Duration,
    sleep: Option<Pin<Box<tokio::time::Sleep>>>,
}

impl Deadline {
    fn new(inner: Body, within: Duration) -> Deadline {
        Deadline { inner, within, sleep: None }
    }
}

impl http_body::Body for Deadline {
    type Data = Bytes;
    type Error = axum::BoxError;

    fn poll_frame(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Result<Frame<Bytes>, Self::Error>>> {
        let within = self.within;
        let sleep = self.sleep.get_or_insert_with(|| Box::pin(tokio::time::sleep(within)));
        if sleep.as_mut().poll(cx).is_ready() {
            return Poll::Ready(Some(Err(Box::new(TimedOut(within)))));
        }
        Pin::new(&mut self.inner).poll_frame(cx).map_err(Into::into)
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}
