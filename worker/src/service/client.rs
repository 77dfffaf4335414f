//! A small JSON-over-HTTP/1.1 client (hyper) for the worker protocol. Connection errors,
//! timeouts and 5xx are transient and retried with exponential backoff; a 4xx is an
//! answer (e.g. `stale_lease`) and returned at once.

use std::time::Duration;

use bytes::Bytes;
use http_body_util::{BodyExt, Full};
use hyper_util::client::legacy::Client;
use hyper_util::client::legacy::connect::HttpConnector;
use hyper_util::rt::TokioExecutor;
use mst_proto::ErrorBody;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Why a call to the server did not succeed.
#[derive(Debug)]
pub enum CallError {
    /// Worth retrying: the server is down, restarting or overloaded.
    Transient(String),
    /// The server answered no (4xx), with its error body when it sent one.
    Rejected {
        /// The HTTP status.
        status: u16,
        /// The server's error body, when it sent one.
        body: Option<ErrorBody>,
    },
}

impl std::fmt::Display for CallError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CallError::Transient(m) => write!(f, "transient: {m}"),
            CallError::Rejected { status, body: Some(b) } => write!(f, "{status}: {}", b.error.message),
            CallError::Rejected { status, body: None } => write!(f, "HTTP {status}"),
        }
    }
}

/// The server's API as the worker calls it: a base URL and a key.
pub struct Api {
    client: Client<HttpConnector, Full<Bytes>>,
    base: String,
    auth: String,
}

impl Api {
    /// A client of the server at `base` (plain `http://`) that sends `key`.
    pub fn new(base: &str, key: &str) -> anyhow::Result<Api> {
        let base = base.trim_end_matches('/').to_string();
        if !base.starts_with("http://") {
            anyhow::bail!("the server URL must start with http:// (got {base})");
        }
        let client = Client::builder(TokioExecutor::new()).pool_idle_timeout(Duration::from_secs(30)).build_http();
        Ok(Api { client, base, auth: format!("Bearer {key}") })
    }

    async fn send(
        &self,
        method: &str,
        path: &str,
        body: Option<Vec<u8>>,
        timeout: Duration,
    ) -> Result<Bytes, CallError> {
        let mut req = hyper::Request::builder()
            .method(method)
            .uri(format!("{}{path}", self.base))
            .header("authorization", &self.auth);
        if body.is_some() {
            req = req.header("content-type", "application/json");
        }
        let req = req
            .body(Full::new(Bytes::from(body.unwrap_or_default())))
            .map_err(|e| CallError::Transient(e.to_string()))?;
        let res = tokio::time::timeout(timeout, async {
            let res = self.client.request(req).await.map_err(|e| CallError::Transient(e.to_string()))?;
            let status = res.status().as_u16();
            let bytes = res.into_body().collect().await.map_err(|e| CallError::Transient(e.to_string()))?.to_bytes();
            Ok::<_, CallError>((status, bytes))
        })
        .await
        .map_err(|_| CallError::Transient(format!("no answer within {timeout:?}")))??;
        match res.0 {
            200..=299 => Ok(res.1),
            s @ 400..=499 if s != 408 && s != 429 => {
                Err(CallError::Rejected { status: s, body: serde_json::from_slice(&res.1).ok() })
            }
            s => Err(CallError::Transient(format!("HTTP {s}"))),
        }
    }

    /// One POST of JSON, one JSON answer; no retries.
    pub async fn post_once<B: Serialize, R: DeserializeOwned>(
        &self,
        path: &str,
        body: &B,
        timeout: Duration,
    ) -> Result<R, CallError> {
        let bytes = self.send("POST", path, Some(serde_json::to_vec(body).unwrap_or_default()), timeout).await?;
        serde_json::from_slice(&bytes).map_err(|e| CallError::Transient(format!("bad answer: {e}")))
    }

    /// POST with retries on transient errors, for up to `budget` in total.
    pub async fn post<B: Serialize, R: DeserializeOwned>(
        &self,
        path: &str,
        body: &B,
        budget: Duration,
    ) -> Result<R, CallError> {
        retry(budget, || self.post_once(path, body, Duration::from_secs(30))).await
    }

    /// GET raw bytes with retries.
    pub async fn get_bytes(&self, path: &str, budget: Duration) -> Result<Bytes, CallError> {
        retry(budget, || self.send("GET", path, None, Duration::from_secs(30))).await
    }
}

/// Retries `f` on transient errors with exponential backoff (100 ms doubling to 5 s,
/// with jitter), until it succeeds, is rejected, or `budget` is spent.
pub async fn retry<T, F, Fut>(budget: Duration, mut f: F) -> Result<T, CallError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, CallError>>,
{
    let start = tokio::time::Instant::now();
    let mut delay = Duration::from_millis(100);
    loop {
        match f().await {
            Err(CallError::Transient(m)) if start.elapsed() + delay < budget => {
                tracing::debug!("retrying after transient error: {m}");
                let jitter = Duration::from_millis((start.elapsed().subsec_nanos() % 50) as u64);
                tokio::time::sleep(delay + jitter).await;
                delay = (delay * 2).min(Duration::from_secs(5));
            }
            other => return other,
        }
    }
}
