//! `POST /studio/sign-in`: the studio page trades the one-time token of the link the
//! server printed at start ([`crate::signin`]) for a new API key of the local user.
//! Not part of `/v1`: it exists for the page on a loopback-bound server only (elsewhere
//! it is a plain 404, as if it were not there).

use axum::extract::{Request, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use mst_proto::ErrorCode;
use serde::{Deserialize, Serialize};

use super::error::{ApiError, json_body};
use crate::SharedApp;
use crate::store::signin::Redeemed;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SignIn {
    token: String,
}

#[derive(Serialize)]
struct SignedIn {
    key: String,
    name: String,
    role: &'static str,
}

pub async fn sign_in(State(app): State<SharedApp>, req: Request) -> Result<Response, ApiError> {
    if !crate::signin::offered(app.cfg.bind) {
        return Err(ApiError::new(ErrorCode::NotFound, "There is nothing at this path."));
    }
    let body: SignIn = json_body(req, app.cfg.max_json).await?;
    let token = body.token.trim();
    let refused = || {
        ApiError::new(
            ErrorCode::Unauthorized,
            format!(
                "This sign-in link is not valid (any more): a link works once, within {} of the server's start. \
                 Restart the server for a new one, or sign in with a key (data/admin.key).",
                crate::signin::lifetime(app.cfg.signin_ttl_ms)
            ),
        )
    };
    // Tokens are 64 hex digits: anything else is refused without a store round trip.
    if token.len() != 64 || !token.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(refused());
    }
    match app.store.redeem_signin_token(token).await? {
        Redeemed::Key(user, key) => {
            // The link is spent: its file would only hold a dead secret.
            let _ = std::fs::remove_file(crate::signin::url_file(&app.cfg));
            tracing::info!("studio sign-in as {} with the start-up link", user.name);
            let body = SignedIn { key, name: user.name, role: user.role.as_str() };
            let mut res = axum::Json(body).into_response();
            res.headers_mut().insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
            Ok(res)
        }
        Redeemed::Refused => Err(refused()),
    }
}
