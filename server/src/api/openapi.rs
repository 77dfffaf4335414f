//! The OpenAPI document, generated from the handlers' annotations and proto's schemas.

use axum::Json;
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
        super::admin::create_user, super::admin::job_tasks, super::admin::stats,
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

/// `GET /v1/openapi.json`
pub async fn document() -> Json<utoipa::openapi::OpenApi> {
    Json(Doc::openapi())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_task_action_is_its_own_documented_path() {
        let doc = Doc::openapi();
        for action in ["heartbeat", "complete", "fail", "release"] {
            let path = format!("/v1/worker/tasks/{{id}}/{action}");
            let item = doc.paths.paths.get(&path).unwrap_or_else(|| panic!("{path} is not documented"));
            let op = item.post.as_ref().unwrap_or_else(|| panic!("{path} has no POST"));
            assert!(op.request_body.is_some(), "{path} documents its body");
        }
        assert!(!doc.paths.paths.contains_key("/v1/worker/tasks/{id}/{action}"), "no combined path any more");
    }
}
