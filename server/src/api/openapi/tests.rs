//! The document as served: its structure, the error table against it, the limits
//! against the constants the validation uses. (The live check that the server keeps
//! to it is the schemathesis run in `tests/tests/openapi.rs`.)

use mst_proto::{ErrorCode, bounds};
use serde_json::Value;

use super::*;

fn doc() -> Value {
    build(&crate::engine::Engine::new())
}

fn operations(doc: &Value) -> Vec<(String, String, &Value)> {
    let mut out = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            out.push((method.clone(), path.clone(), op));
        }
    }
    out
}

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

#[test]
fn every_operation_is_in_the_error_table_and_every_secured_one_answers_401_and_403() {
    let doc = doc();
    let ops = operations(&doc);
    assert_eq!(ops.len(), errors::TABLE.len(), "one table row per documented operation");
    for (method, path, op) in ops {
        let responses = op["responses"].as_object().unwrap();
        if op.get("security").is_some() {
            for status in ["401", "403"] {
                assert!(responses.contains_key(status), "{method} {path} lacks {status}");
            }
        }
        for (status, res) in responses {
            let s: u16 = status.parse().unwrap();
            if s < 400 {
                continue;
            }
            let body = &res["content"]["application/json"]["schema"];
            assert_eq!(body["allOf"][0]["$ref"], "#/components/schemas/ErrorBody", "{method} {path} {status}");
            let codes = body["allOf"][1]["properties"]["error"]["properties"]["code"]["enum"].as_array().unwrap();
            assert!(!codes.is_empty(), "{method} {path} {status} lists its codes");
            for c in codes {
                let code: ErrorCode = serde_json::from_value(c.clone()).unwrap();
                assert_eq!(code.status(), s, "{method} {path}: {c} is sent with {}, not {status}", code.status());
            }
        }
    }
}

#[test]
fn the_statuses_the_issue_names_are_documented() {
    let doc = doc();
    let has = |method: &str, path: &str, status: &str| {
        let p = format!("/paths/{}/{method}/responses/{status}", path.replace('/', "~1"));
        assert!(doc.pointer(&p).is_some(), "{method} {path} documents {status}");
    };
    for status in ["400", "401", "403", "409", "413", "415", "422", "429"] {
        has("post", "/v1/jobs", status);
    }
    has("get", "/v1/jobs/{id}", "400");
    has("get", "/v1/jobs/{id}", "404");
    has("get", "/readyz", "503");
    has("post", "/v1/worker/lease", "415");
    assert!(doc.pointer("/paths/~1v1~1jobs/post/responses/429/headers/Retry-After").is_some());
}

#[test]
fn refusals_are_in_the_description_and_the_extension() {
    let doc = doc();
    let op = &doc["paths"]["/v1/jobs"]["post"];
    let listed: Vec<&str> = op["x-mst-refusals"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert!(listed.contains(&"uncovered_character") && listed.contains(&"mask_empty"), "{listed:?}");
    let description = op["description"].as_str().unwrap();
    for code in &listed {
        assert!(description.contains(&format!("`{code}`")), "{code} is not in the description");
    }
    assert!(!listed.contains(&"invalid_field"), "a bad field is something the schema says");
}

#[test]
fn the_limits_are_the_ones_the_server_enforces() {
    let doc = doc();
    let spec = &doc["components"]["schemas"]["JobSpec"]["properties"];
    assert_eq!(spec["word"]["minLength"], 1);
    assert_eq!(spec["word"]["maxLength"], mst::text::MAX_CHARS);
    assert_eq!(spec["candidates"]["minimum"], *bounds::CANDIDATES.start());
    assert_eq!(spec["candidates"]["maximum"], *bounds::CANDIDATES.end());
    assert_eq!(spec["top"]["maximum"], *bounds::CANDIDATES.end());
    assert_eq!(spec["iterations"]["minimum"], *bounds::ITERATIONS.start());
    assert_eq!(spec["iterations"]["maximum"], *bounds::ITERATIONS.end());
    assert_eq!(spec["seed"]["maximum"], bounds::MAX_SEED);
    let shapes = spec["shape"]["enum"].as_array().unwrap();
    assert!(shapes.iter().any(|s| s == "shark") && shapes.iter().any(|s| s.is_null()), "names, and null (absent)");
    for (name, synonyms, _) in crate::engine::Engine::new().shapes() {
        assert!(shapes.iter().any(|s| *s == name.as_str()), "{name}");
        for syn in synonyms {
            assert!(shapes.iter().any(|s| *s == syn.as_str()), "{syn}, a synonym the server accepts");
        }
    }
    let submission = &doc["components"]["schemas"]["JobSubmission"];
    assert!(submission["required"].as_array().unwrap().iter().any(|r| r == "shape"), "JSON names a shape");
    assert!(!submission["properties"]["shape"]["enum"].as_array().unwrap().iter().any(Value::is_null));
    assert!(doc["components"]["schemas"]["JobUploadSpec"]["properties"].get("shape").is_none());
    let lease = &doc["components"]["schemas"]["LeaseRequest"]["properties"];
    assert_eq!(lease["protocol"]["enum"][0], mst_proto::PROTOCOL_VERSION);
    let id = &doc["paths"]["/v1/jobs/{id}"]["get"]["parameters"][0]["schema"]["pattern"];
    let re = id.as_str().unwrap();
    assert_eq!(re, limits::JOB_ID);
    let id = crate::store::new_id('j');
    assert!(crate::store::is_id('j', &id) && id.len() == 21 && re.contains("{20}"), "{id} matches {re}");
}
