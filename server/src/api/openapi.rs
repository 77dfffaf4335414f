//! The OpenAPI document: generated from the handlers' annotations and proto's schemas,
//! then completed with what a derive cannot know — every error each operation answers
//! ([`errors`]), the limits the server enforces ([`limits`]) and the media types of its
//! non-JSON answers ([`media`]). Built once, on first
//! request (the shape and font lists it states are fixed for the process's life).

mod errors;
mod limits;
mod media;

use std::sync::OnceLock;

use axum::Json;
use axum::extract::State;
use serde_json::Value;
use utoipa::OpenApi;
use utoipa::openapi::security::{Http, HttpAuthScheme, SecurityScheme};

#[derive(OpenApi)]
#[openapi(
    info(title = "MSTypography", description = "Semantic typography: a word deformed into the shape of its meaning."),
    paths(
        super::jobs::submit, super::jobs::get, super::jobs::list, super::jobs::cancel,
        super::events::stream, super::downloads::result, super::downloads::candidate, super::downloads::mask,
        super::catalog::shapes, super::catalog::thumbnail, super::catalog::fonts,
        super::worker::lease, super::worker::heartbeat, super::worker::complete, super::worker::fail,
        super::worker::release, super::worker::mask,
        super::admin::create_user, super::admin::job_tasks, super::admin::stats, super::admin::purge,
        super::health::healthz, super::health::readyz, super::health::metrics,
    ),
    components(schemas(
        mst_proto::JobSpec, mst_proto::JobView, mst_proto::JobList, mst_proto::JobState, mst_proto::JobEvent,
        mst_proto::ErrorBody, mst_proto::ErrorCode, mst_proto::Lease, mst_proto::LeaseRequest,
        mst_proto::Heartbeat, mst_proto::HeartbeatReply, mst_proto::TaskResult, mst_proto::TaskFailure,
        mst_proto::Release, mst_proto::Ack, mst_proto::ShapeList, mst_proto::FontList,
    )),
    modifiers(&Bearer),
)]
struct Doc;

struct Bearer;

impl utoipa::Modify for Bearer {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        if let Some(c) = doc.components.as_mut() {
            c.add_security_scheme("bearer", SecurityScheme::Http(Http::new(HttpAuthScheme::Bearer)));
        }
    }
}

/// The whole document, as served.
pub fn build(engine: &crate::engine::Engine) -> Value {
    let mut doc = serde_json::to_value(Doc::openapi()).expect("the document serialises");
    errors::apply(&mut doc);
    media::apply(&mut doc);
    limits::apply(&mut doc, &limits::Catalog::of(engine));
    doc
}

/// `GET /v1/openapi.json`
pub async fn document(State(app): State<crate::SharedApp>) -> Json<Value> {
    static DOC: OnceLock<Value> = OnceLock::new();
    Json(DOC.get_or_init(|| build(&app.engine)).clone())
}

#[cfg(test)]
mod tests;
