//! What each non-JSON success answers, by media type: images, SSE, plain text. (The
//! derive documents JSON bodies; these are bytes it would describe as JSON arrays.)

use serde_json::{Value, json};

/// (method, path, status, the media types it may answer with).
const MEDIA: &[(&str, &str, &str, &[&str])] = &[
    ("get", "/v1/jobs/{id}/events", "200", &["text/event-stream"]),
    ("get", "/v1/jobs/{id}/results/{file}", "200", &["image/svg+xml", "image/png", "application/json"]),
    ("get", "/v1/jobs/{id}/candidates/{file}", "200", &["image/svg+xml", "image/png", "application/json"]),
    ("get", "/v1/jobs/{id}/mask.png", "200", &["image/png"]),
    ("get", "/v1/shapes/{file}", "200", &["image/png"]),
    ("get", "/v1/worker/jobs/{id}/mask", "200", &["application/octet-stream"]),
    ("get", "/healthz", "200", &["text/plain"]),
    ("get", "/readyz", "200", &["text/plain"]),
    ("get", "/metrics", "200", &["text/plain"]),
];

/// One event of a job's stream: its name, a JobEvent as JSON, and (for stored events,
/// not sampled progress) its sequence number, which `Last-Event-ID` resumes after.
fn sse_event() -> Value {
    json!({
        "type": "object",
        "required": ["event", "data"],
        "properties": {
            "event": { "type": "string", "enum": ["state", "progress", "candidate", "result"] },
            "data": { "type": "string", "contentMediaType": "application/json",
                      "contentSchema": { "$ref": "#/components/schemas/JobEvent" } },
            "id": { "type": "string", "pattern": "^[0-9]+$" }
        }
    })
}

pub(super) fn apply(doc: &mut Value) {
    for (method, path, status, types) in MEDIA {
        let pointer = format!("/paths/{}/{method}/responses/{status}", path.replace('/', "~1"));
        let res = doc.pointer_mut(&pointer).unwrap_or_else(|| panic!("{method} {path} has no {status}"));
        let content: serde_json::Map<String, Value> = types
            .iter()
            .map(|t| {
                let media = match *t {
                    "application/json" => json!({ "schema": {} }),
                    "text/event-stream" => json!({ "itemSchema": sse_event() }),
                    _ => json!({ "schema": { "type": "string" } }),
                };
                (t.to_string(), media)
            })
            .collect();
        res["content"] = Value::Object(content);
    }
}
