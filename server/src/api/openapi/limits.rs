//! The limits the server enforces, stated in the document: lengths, ranges, patterns
//! and the closed sets (shapes, scripts, fonts, roles) as JSON Schema keywords, each
//! read from the constant or list the validation code itself uses — so a schema-valid
//! request is refused only for what a schema cannot say (see `errors.rs`).
//!
//! Applied to the generated document as JSON: utoipa's derive knows the types, not the
//! limits, which live in `mst_proto::bounds`, the engine and the handlers.

use mst_proto::{PROTOCOL_VERSION, bounds};
use serde_json::{Value, json};

use crate::api::{admin, catalog, jobs, submission, worker};

/// The closed sets the server checks names against. (Shapes are not among them: the
/// library has a thousand, with synonyms and keywords in five languages, searchable at
/// `/v1/shapes?q=`; an unknown one is a refusal, `unknown_shape`.)
/// Built-in shape names given as examples of `shape`.
const SHAPE_EXAMPLES: usize = 8;

pub(super) struct Catalog {
    pub scripts: Vec<String>,
    pub fonts: Vec<String>,
}

impl Catalog {
    pub(super) fn of(engine: &crate::engine::Engine) -> Catalog {
        Catalog {
            scripts: mst::text::Script::ALL.iter().map(|s| s.name().to_string()).collect(),
            fonts: engine.fonts().into_iter().map(|f| f.name).collect(),
        }
    }
}

/// The id patterns `store::is_id` and `store::is_task_id` accept.
pub(super) const JOB_ID: &str = "^j[0-9a-f]{20}$";
pub(super) const TASK_ID: &str = "^j[0-9a-f]{20}\\.[gl][0-9]{1,13}$";
/// A download's name (`downloads::parse_file`): a rank or seed of up to 13 digits.
const DOWNLOAD: &str = "^[0-9]{1,13}\\.(svg|png|json)$";
/// A thumbnail's name (`catalog::thumbnail`).
const THUMBNAIL: &str = "^[A-Za-z0-9_ -]{1,64}\\.png$";

/// Merges `extra`'s keywords into the schema at `pointer` (which must exist). A
/// nullable schema's `enum` keeps null allowed.
fn restrict(doc: &mut Value, pointer: &str, extra: Value) {
    let schema = doc.pointer_mut(pointer).unwrap_or_else(|| panic!("no schema at {pointer}"));
    let nullable = schema["type"].as_array().is_some_and(|t| t.iter().any(|t| t == "null"));
    for (k, mut v) in extra.as_object().cloned().unwrap_or_default() {
        if k == "enum" && nullable {
            v.as_array_mut().expect("an enum is a list").push(Value::Null);
        }
        schema[k] = v;
    }
}

/// Every unsigned integer gets the top of its Rust type as `maximum` (serde refuses a
/// larger number), so no schema-valid number is refused for overflowing.
fn bound_integers(v: &mut Value) {
    match v {
        Value::Object(map) => {
            let integer = match &map.get("type") {
                Some(Value::String(t)) => t == "integer",
                Some(Value::Array(ts)) => ts.iter().any(|t| t == "integer"),
                _ => false,
            };
            let unsigned = map.get("minimum").and_then(Value::as_f64) == Some(0.0);
            if integer && unsigned && !map.contains_key("maximum") {
                let max = match map.get("format").and_then(Value::as_str) {
                    Some("int32") => Some(json!(u32::MAX)),
                    Some("int64") => Some(json!(u64::MAX)),
                    _ => None,
                };
                if let Some(max) = max {
                    map.insert("maximum".into(), max);
                }
            }
            map.values_mut().for_each(bound_integers);
        }
        Value::Array(items) => items.iter_mut().for_each(bound_integers),
        _ => {}
    }
}

fn param(doc: &mut Value, path: &str, method: &str, name: &str, schema: Value) {
    let escaped = path.replace('~', "~0").replace('/', "~1");
    let params = doc
        .pointer_mut(&format!("/paths/{escaped}/{method}/parameters"))
        .and_then(Value::as_array_mut)
        .unwrap_or_else(|| panic!("{method} {path} has no parameters"));
    let p = params
        .iter_mut()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("{method} {path} has no parameter {name}"));
    p["schema"] = schema;
}

pub(super) fn apply(doc: &mut Value, cat: &Catalog) {
    bound_integers(&mut doc["components"]["schemas"]);
    let spec = "/components/schemas/JobSpec/properties";
    restrict(doc, &format!("{spec}/word"), json!({ "minLength": 1, "maxLength": mst::text::MAX_CHARS }));
    // Not an enum (a thousand names and their synonyms), but real names as examples,
    // so generated requests reach past `unknown_shape` into the rest of the checks.
    let shapes: Vec<&str> = mst::mask::shapes::all().iter().take(SHAPE_EXAMPLES).map(|s| s.name).collect();
    restrict(doc, &format!("{spec}/shape"), json!({ "minLength": 1, "examples": shapes }));
    // Trimmed before it is checked: something besides white space (what Rust trims is
    // white space to the schema's `\s` too).
    let concept = json!({ "minLength": 1, "maxLength": submission::MAX_CONCEPT, "pattern": "\\S" });
    restrict(doc, &format!("{spec}/concept"), concept);
    restrict(doc, &format!("{spec}/script"), json!({ "enum": cat.scripts }));
    restrict(doc, &format!("{spec}/font"), json!({ "enum": cat.fonts }));
    let (k0, k1) = (*bounds::CANDIDATES.start(), *bounds::CANDIDATES.end());
    restrict(doc, &format!("{spec}/candidates"), json!({ "minimum": k0, "maximum": k1 }));
    restrict(doc, &format!("{spec}/top"), json!({ "minimum": 1, "maximum": k1 }));
    let (i0, i1) = (*bounds::ITERATIONS.start(), *bounds::ITERATIONS.end());
    restrict(doc, &format!("{spec}/iterations"), json!({ "minimum": i0, "maximum": i1 }));
    restrict(doc, &format!("{spec}/seed"), json!({ "minimum": 0, "maximum": bounds::MAX_SEED }));
    submission_bodies(doc);

    let lease = "/components/schemas/LeaseRequest/properties";
    restrict(doc, &format!("{lease}/worker"), json!({ "maxLength": worker::MAX_WORKER_NAME }));
    restrict(doc, &format!("{lease}/protocol"), json!({ "enum": [PROTOCOL_VERSION] }));

    let user = "/components/schemas/NewUser/properties";
    restrict(
        doc,
        &format!("{user}/name"),
        json!({ "pattern": format!("^[A-Za-z0-9._@-]{{1,{}}}$", admin::MAX_USER_NAME) }),
    );
    restrict(doc, &format!("{user}/role"), json!({ "enum": ["user", "admin", "worker"] }));
    restrict(
        doc,
        "/components/schemas/Purge/properties/older_than_days",
        json!({ "minimum": 0, "maximum": admin::MAX_PURGE_DAYS }),
    );

    for (method, path) in [
        ("get", "/v1/jobs/{id}"),
        ("post", "/v1/jobs/{id}/cancel"),
        ("get", "/v1/jobs/{id}/events"),
        ("get", "/v1/jobs/{id}/results/{file}"),
        ("get", "/v1/jobs/{id}/candidates/{file}"),
        ("get", "/v1/jobs/{id}/mask.png"),
        ("get", "/v1/worker/jobs/{id}/mask"),
        ("get", "/v1/admin/jobs/{id}/tasks"),
    ] {
        param(doc, path, method, "id", json!({ "type": "string", "pattern": JOB_ID }));
    }
    for action in ["heartbeat", "complete", "fail", "release"] {
        let path = format!("/v1/worker/tasks/{{id}}/{action}");
        param(doc, &path, "post", "id", json!({ "type": "string", "pattern": TASK_ID }));
    }
    for path in ["/v1/jobs/{id}/results/{file}", "/v1/jobs/{id}/candidates/{file}"] {
        param(doc, path, "get", "file", json!({ "type": "string", "pattern": DOWNLOAD }));
    }
    param(doc, "/v1/shapes/{file}", "get", "file", json!({ "type": "string", "pattern": THUMBNAIL }));
    param(doc, "/v1/shapes", "get", "q", json!({ "type": "string", "maxLength": catalog::MAX_QUERY }));
    param(doc, "/v1/shapes", "get", "cursor", json!({ "type": "string", "pattern": "^[1-9][0-9]{0,8}$" }));
    let s1 = catalog::SHAPES_PAGE_MAX;
    param(doc, "/v1/shapes", "get", "limit", json!({ "type": "integer", "minimum": 1, "maximum": s1 }));
    let user = json!({ "type": "string", "pattern": format!("^[A-Za-z0-9._@-]{{1,{}}}$", admin::MAX_USER_NAME) });
    param(doc, "/v1/jobs", "get", "user", user);
    let states: Vec<&str> = mst_proto::JobState::ALL.iter().map(|s| s.as_str()).collect();
    param(doc, "/v1/jobs", "get", "state", json!({ "type": "string", "enum": states }));
    param(doc, "/v1/jobs", "get", "cursor", json!({ "type": "string", "pattern": JOB_ID }));
    let (p0, p1) = (*jobs::PAGE.start(), *jobs::PAGE.end());
    param(doc, "/v1/jobs", "get", "limit", json!({ "type": "integer", "minimum": p0, "maximum": p1 }));
    param(
        doc,
        "/v1/jobs",
        "post",
        "Idempotency-Key",
        json!({ "type": "string", "pattern": format!("^[!-~]{{1,{}}}$", submission::MAX_IDEMPOTENCY_KEY) }),
    );
}

/// `POST /v1/jobs` takes a JobSpec two ways: as JSON, naming a built-in `shape`, or as
/// multipart with the spec (no `shape`, no `concept`) beside the `mask` image: JobSpec
/// with one of them required, or both left out, so neither allows `mask_missing`.
fn submission_bodies(doc: &mut Value) {
    let spec = doc["components"]["schemas"]["JobSpec"].clone();
    let mut named = spec.clone();
    // As JSON: exactly one of `shape` and `concept`, a string.
    for field in ["shape", "concept"] {
        named["properties"][field]["type"] = json!("string");
    }
    named["oneOf"] = json!([{ "required": ["shape"] }, { "required": ["concept"] }]);
    let mut uploaded = spec;
    for field in ["shape", "concept"] {
        uploaded["properties"].as_object_mut().expect("JobSpec has properties").remove(field);
    }
    uploaded["description"] = json!("The JobSpec of a job whose mask is the uploaded image: no 'shape', no 'concept'.");
    doc["components"]["schemas"]["JobSubmission"] = named;
    doc["components"]["schemas"]["JobUploadSpec"] = uploaded;

    let body = doc.pointer_mut("/paths/~1v1~1jobs/post/requestBody").expect("POST /v1/jobs has a request body");
    body["required"] = json!(true);
    body["content"] = json!({
        "application/json": { "schema": { "$ref": "#/components/schemas/JobSubmission" } },
        "multipart/form-data": {
            "schema": {
                "type": "object",
                "required": ["spec", "mask"],
                "additionalProperties": false,
                "properties": {
                    "spec": { "$ref": "#/components/schemas/JobUploadSpec" },
                    "mask": { "type": "string", "contentMediaType": "application/octet-stream",
                              "description": "The mask image: PNG or baseline JPEG at most 8192 pixels a side, WebP or progressive JPEG at most 4096." }
                }
            },
            "encoding": {
                "spec": { "contentType": "application/json" },
                "mask": { "contentType": "image/png, image/jpeg, image/webp" }
            }
        }
    });
}
