//! Every error status each operation can answer, with the codes it is sent with. The
//! handlers' annotations give the successes; this table gives the failures, one place
//! to read them and to keep them true (the schemathesis run, `tests/tests/openapi.rs`,
//! fails on any status or code a live server sends that is not listed here).
//!
//! Each status's response is the error body with `code` narrowed to the codes listed
//! for it, so a response's schema check also checks its code. An operation's
//! *refusals* are the 422 codes a schema-valid request can still get, for what a schema
//! cannot say (a character no font covers, an image with no object); they are listed
//! in its description and as `x-mst-refusals`.

use mst_proto::ErrorCode::{self, *};
use serde_json::{Value, json};

/// An operation's failures: every code it can answer with, and its refusals.
pub(super) struct Failures {
    pub method: &'static str,
    pub path: &'static str,
    pub codes: &'static [ErrorCode],
    pub refusals: &'static [(ErrorCode, &'static str)],
}

/// What a worker's report under its lease (complete, fail, release) can be answered
/// with: the body's errors, the lease's (`stale_lease`) and the task id's.
const UNDER_A_LEASE: &[ErrorCode] = &[
    InvalidId,
    InvalidJson,
    Unauthorized,
    Forbidden,
    StaleLease,
    PayloadTooLarge,
    RequestTimeout,
    UnsupportedMediaType,
    InvalidField,
    Internal,
    Unavailable,
];

/// What an operation reading a JSON body as a signed-in caller may answer.
const A_JSON_BODY: &[ErrorCode] = &[
    InvalidJson,
    Unauthorized,
    Forbidden,
    PayloadTooLarge,
    RequestTimeout,
    UnsupportedMediaType,
    InvalidField,
    Internal,
    Unavailable,
];

/// Each operation's failures. `const` slices, so a code here is a code of the enum.
pub(super) const TABLE: &[Failures] = &[
    Failures {
        method: "post",
        path: "/v1/jobs",
        codes: &[
            InvalidJson,
            InvalidMultipart,
            MaskMissing,
            Unauthorized,
            Forbidden,
            IdempotencyConflict,
            PayloadTooLarge,
            RequestTimeout,
            UnsupportedMediaType,
            InvalidField,
            WordEmpty,
            WordTooLong,
            UncoveredCharacter,
            InvalidWord,
            UnknownShape,
            UnknownFont,
            TopExceedsCandidates,
            MaskEmpty,
            MaskTooSmall,
            MaskTooLarge,
            MaskNotImage,
            TooManyRequests,
            Internal,
            Unavailable,
        ],
        refusals: &[
            (WordEmpty, "the word is only white space, which is trimmed"),
            (WordTooLong, "the word has more characters than allowed once NFC-normalised"),
            (UncoveredCharacter, "no installed font covers one of the word's characters"),
            (InvalidWord, "the word has a control or format character, or nothing to draw"),
            (TopExceedsCandidates, "'top' is larger than 'candidates'"),
            (UnknownShape, "no built-in shape has that name, or none matches the concept (see /v1/shapes?q=)"),
            (
                MaskNotImage,
                "the uploaded mask is not a PNG, JPEG or WebP image, or is over its side limit (8192; 4096 for WebP and progressive JPEG)",
            ),
            (MaskTooLarge, "the uploaded image's object covers over 95% of it, leaving no background"),
            (MaskEmpty, "the uploaded image has no object pixels"),
            (MaskTooSmall, "the uploaded image's object is too small to fill"),
        ],
    },
    Failures {
        method: "get",
        path: "/v1/jobs",
        codes: &[InvalidQuery, InvalidCursor, Unauthorized, Forbidden, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/jobs/{id}",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "post",
        path: "/v1/jobs/{id}/cancel",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, JobFinished, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/jobs/{id}/events",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/jobs/{id}/results/{file}",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, NotReady, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/jobs/{id}/candidates/{file}",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, NotReady, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/jobs/{id}/mask.png",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, Internal, Unavailable],
        refusals: &[],
    },
    Failures { method: "get", path: "/v1/shapes", codes: &[InvalidQuery, InvalidCursor], refusals: &[] },
    Failures { method: "get", path: "/v1/shapes/{file}", codes: &[NotFound, Internal], refusals: &[] },
    Failures { method: "get", path: "/v1/fonts", codes: &[], refusals: &[] },
    Failures { method: "post", path: "/v1/worker/lease", codes: A_JSON_BODY, refusals: &[] },
    Failures {
        method: "post",
        path: "/v1/worker/tasks/{id}/heartbeat",
        codes: &[
            InvalidId,
            InvalidJson,
            Unauthorized,
            Forbidden,
            PayloadTooLarge,
            RequestTimeout,
            UnsupportedMediaType,
            InvalidField,
            Internal,
            Unavailable,
        ],
        refusals: &[],
    },
    Failures {
        method: "post",
        path: "/v1/worker/tasks/{id}/complete",
        codes: UNDER_A_LEASE,
        refusals: &[(
            InvalidField,
            "the candidate is not the engine's Candidate (its geometry is checked, not described)",
        )],
    },
    Failures { method: "post", path: "/v1/worker/tasks/{id}/fail", codes: UNDER_A_LEASE, refusals: &[] },
    Failures { method: "post", path: "/v1/worker/tasks/{id}/release", codes: UNDER_A_LEASE, refusals: &[] },
    Failures {
        method: "get",
        path: "/v1/worker/jobs/{id}/mask",
        codes: &[InvalidId, InvalidQuery, Unauthorized, Forbidden, NotFound, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "post",
        path: "/v1/admin/users",
        codes: &[
            InvalidJson,
            Unauthorized,
            Forbidden,
            NameTaken,
            PayloadTooLarge,
            RequestTimeout,
            UnsupportedMediaType,
            InvalidField,
            Internal,
            Unavailable,
        ],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/admin/jobs/{id}/tasks",
        codes: &[InvalidId, Unauthorized, Forbidden, NotFound, Internal, Unavailable],
        refusals: &[],
    },
    Failures {
        method: "get",
        path: "/v1/admin/stats",
        codes: &[Unauthorized, Forbidden, Internal, Unavailable],
        refusals: &[],
    },
    Failures { method: "get", path: "/healthz", codes: &[], refusals: &[] },
    Failures { method: "get", path: "/readyz", codes: &[Unavailable], refusals: &[] },
    Failures { method: "get", path: "/metrics", codes: &[Unavailable], refusals: &[] },
    Failures { method: "post", path: "/v1/admin/purge", codes: A_JSON_BODY, refusals: &[] },
];

fn code_name(code: ErrorCode) -> String {
    serde_json::to_value(code).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

/// The response for one error status: the error body, its code one of `codes`.
fn response(status: u16, codes: &[ErrorCode]) -> Value {
    let names: Vec<String> = codes.iter().map(|c| code_name(*c)).collect();
    let listed = names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ");
    let mut res = json!({
        "description": format!("{}: {listed}", reason(status)),
        "content": { "application/json": { "schema": {
            "allOf": [
                { "$ref": "#/components/schemas/ErrorBody" },
                { "type": "object", "properties": { "error": { "type": "object",
                    "properties": { "code": { "type": "string", "enum": names } } } } }
            ]
        } } }
    });
    if status == 429 {
        res["headers"] = json!({ "Retry-After": {
            "description": "Seconds to wait before trying again.",
            "required": true,
            "schema": { "type": "integer", "minimum": 0 }
        } });
    }
    res
}

fn reason(status: u16) -> &'static str {
    match status {
        400 => "The request is malformed",
        401 => "No API key, or one this server does not know",
        403 => "The key's role may not do this",
        404 => "No such resource (or it is not yours)",
        409 => "It conflicts with the resource's state",
        413 => "The body is larger than the limit",
        415 => "The body's content type is not one this operation takes",
        422 => "A field is not valid",
        429 => "Too many jobs in flight: retry after Retry-After seconds",
        503 => "Not ready (shutting down, or the store does not answer)",
        _ => "The server failed; the message says what",
    }
}

/// Adds each operation's error responses (replacing any the annotations gave) and its
/// refusals. Panics on a table row naming an operation the document lacks: a test
/// builds the document, so a stale row fails there.
pub(super) fn apply(doc: &mut Value) {
    for row in TABLE {
        let op = doc
            .pointer_mut(&format!("/paths/{}/{}", row.path.replace('~', "~0").replace('/', "~1"), row.method))
            .unwrap_or_else(|| panic!("the error table names {} {}, which is not documented", row.method, row.path));
        let responses = op["responses"].as_object_mut().expect("an operation has responses");
        responses.retain(|status, _| !status.starts_with('4') && !status.starts_with('5'));
        let mut statuses: Vec<u16> = row.codes.iter().map(|c| c.status()).collect();
        statuses.sort_unstable();
        statuses.dedup();
        for status in statuses {
            let codes: Vec<ErrorCode> = row.codes.iter().copied().filter(|c| c.status() == status).collect();
            responses.insert(status.to_string(), response(status, &codes));
        }
        if !row.refusals.is_empty() {
            let lines: Vec<String> =
                row.refusals.iter().map(|(c, why)| format!("- `{}`: {why}", code_name(*c))).collect();
            let text = format!(
                "Refusals: a request the schema allows can still be refused with 422 for what a schema cannot \
                 express, with one of these codes:\n{}",
                lines.join("\n")
            );
            let description = match op["description"].as_str() {
                Some(d) if !d.is_empty() => format!("{d}\n\n{text}"),
                _ => text,
            };
            op["description"] = Value::String(description);
            op["x-mst-refusals"] = row.refusals.iter().map(|(c, _)| Value::String(code_name(*c))).collect();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_are_422_codes_the_operation_lists() {
        for row in TABLE {
            for (code, _) in row.refusals {
                assert_eq!(code.status(), 422, "{} {}: {code:?}", row.method, row.path);
                assert!(row.codes.contains(code), "{} {}: {code:?} is a refusal but not listed", row.method, row.path);
            }
        }
    }

    #[test]
    fn each_operation_is_listed_once() {
        let mut seen = std::collections::HashSet::new();
        for row in TABLE {
            assert!(seen.insert((row.method, row.path)), "{} {} twice", row.method, row.path);
        }
    }
}
