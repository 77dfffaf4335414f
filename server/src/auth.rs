//! Bearer API keys and roles. The store keeps only sha256 hashes; a small in-memory
//! cache (30 s) keeps key lookups off the hot path of GET/submit.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use mst_proto::ErrorCode;

use crate::SharedApp;
use crate::api::error::ApiError;
use crate::store::users::{Role, User};

const TTL: Duration = Duration::from_secs(30);

#[derive(Default)]
pub struct KeyCache(Mutex<HashMap<String, (User, Instant)>>);

/// The authenticated caller of a request.
pub struct Caller(pub User);

impl Caller {
    /// Refuses callers whose role is not in `roles`.
    pub fn require(&self, roles: &[Role]) -> Result<&User, ApiError> {
        if roles.contains(&self.0.role) {
            Ok(&self.0)
        } else {
            Err(ApiError::new(ErrorCode::Forbidden, format!("A {} key may not do this.", self.0.role.as_str())))
        }
    }
}

impl FromRequestParts<SharedApp> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, app: &SharedApp) -> Result<Self, ApiError> {
        let header = parts.headers.get(axum::http::header::AUTHORIZATION).and_then(|v| v.to_str().ok());
        let Some(key) = header.and_then(bearer) else {
            return Err(ApiError::new(ErrorCode::Unauthorized, "Send your API key as 'Authorization: Bearer KEY'."));
        };
        if key.is_empty() || key.len() > 128 {
            return Err(ApiError::new(ErrorCode::Unauthorized, "That API key is not valid."));
        }
        if let Some((user, at)) = app.auth.0.lock().unwrap().get(key)
            && at.elapsed() < TTL
        {
            return Ok(Caller(user.clone()));
        }
        match app.store.user_by_key(key).await? {
            Some(user) => {
                let mut cache = app.auth.0.lock().unwrap();
                if cache.len() > 10_000 {
                    cache.clear();
                }
                cache.insert(key.to_string(), (user.clone(), Instant::now()));
                Ok(Caller(user))
            }
            None => Err(ApiError::new(ErrorCode::Unauthorized, "That API key is not valid.")),
        }
    }
}

/// The key of a `Bearer KEY` credential; the scheme is case-insensitive (RFC 9110
/// §11.1), so `bearer KEY` and `BEARER KEY` are the same.
fn bearer(header: &str) -> Option<&str> {
    let (scheme, key) = header.trim_start().split_once(' ')?;
    scheme.eq_ignore_ascii_case("bearer").then(|| key.trim())
}

#[cfg(test)]
mod tests {
    use super::bearer;

    #[test]
    fn the_scheme_is_case_insensitive_and_others_are_not_bearer() {
        for h in ["Bearer k1", "bearer k1", "BEARER  k1 ", "bEaReR k1"] {
            assert_eq!(bearer(h), Some("k1"), "{h}");
        }
        for h in ["Basic YWxpY2U6cHc=", "Bearerk1", "k1", ""] {
            assert_eq!(bearer(h), None, "{h}");
        }
    }
}
