//! Malformed and hostile requests: each gets the right 4xx, a machine-readable code and
//! a sentence, and leaves the store exactly as it was.

use mst_proto::PROTOCOL_VERSION;
use mst_tests::http::request;
use mst_tests::{Server, ServerOpts, ellipse_png, multipart, square_candidate};
use serde_json::json;

struct Case {
    name: &'static str,
    bytes: Vec<u8>,
    status: u16,
    code: &'static str,
}

#[test]
fn hostile_requests_get_the_right_4xx_and_change_nothing() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    let bob = server.create_user("bob", "user");
    let worker = server.create_user("w", "worker");
    // One real job of alice's, with an Idempotency-Key, to aim at.
    let good = json!({ "word": "SHARK", "shape": "shark", "candidates": 4, "top": 2, "iterations": 20 });
    let r = server.call(
        "POST",
        "/v1/jobs",
        Some(&alice),
        &[("Content-Type", "application/json"), ("Idempotency-Key", "k1")],
        good.to_string().as_bytes(),
    );
    assert_eq!(r.status, 201);
    let id = r.json()["id"].as_str().unwrap().to_string();
    let before = server.stats();

    let json_h = [("Content-Type", "application/json")];
    let post = |key: Option<&str>, body: &str| request("POST", "/v1/jobs", key, &json_h, body.as_bytes());
    let a = Some(alice.as_str());
    let spec = |extra: serde_json::Value| {
        let mut s = json!({ "word": "SHARK", "shape": "shark", "candidates": 4, "top": 2 });
        for (k, v) in extra.as_object().unwrap() {
            s[k] = v.clone();
        }
        s.to_string()
    };
    let png = ellipse_png(64);
    let mp = |parts: &[(&str, Option<&str>, &str, &[u8])]| {
        let (ct, body) = multipart(parts);
        request("POST", "/v1/jobs", a, &[("Content-Type", &ct)], &body)
    };
    let good_spec = json!({ "word": "SHARK", "candidates": 2, "top": 1 }).to_string();
    let huge_upload = vec![0x42u8; 9 * 1024 * 1024];
    let black = {
        let img = image::GrayImage::new(256, 256);
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    };

    let cases = vec![
        Case { name: "no key", bytes: post(None, &spec(json!({}))), status: 401, code: "unauthorized" },
        Case {
            name: "wrong key",
            bytes: post(Some("mst_0000000000000000000000000000000"), &spec(json!({}))),
            status: 401,
            code: "unauthorized",
        },
        Case {
            name: "basic auth instead of bearer",
            bytes: request(
                "POST",
                "/v1/jobs",
                None,
                &[("Authorization", "Basic YWxpY2U6cHc="), ("Content-Type", "application/json")],
                spec(json!({})).as_bytes(),
            ),
            status: 401,
            code: "unauthorized",
        },
        Case { name: "bad JSON", bytes: post(a, "{\"word\": \"SHARK\","), status: 400, code: "invalid_json" },
        Case {
            name: "not UTF-8",
            bytes: request("POST", "/v1/jobs", a, &json_h, b"{\"word\": \"\xff\xfe\"}"),
            status: 400,
            code: "invalid_json",
        },
        Case {
            name: "wrong type",
            bytes: post(a, &spec(json!({ "candidates": "four" }))),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "unknown field",
            bytes: post(a, &spec(json!({ "colour": "red" }))),
            status: 422,
            code: "invalid_field",
        },
        Case { name: "missing word", bytes: post(a, "{\"shape\": \"shark\"}"), status: 422, code: "invalid_field" },
        Case { name: "empty word", bytes: post(a, &spec(json!({ "word": "   " }))), status: 422, code: "word_empty" },
        Case {
            name: "word too long",
            bytes: post(a, &spec(json!({ "word": "ABCDEFGHIJKLM" }))),
            status: 422,
            code: "word_too_long",
        },
        Case {
            name: "uncovered character",
            bytes: post(a, &spec(json!({ "word": "SH\u{E000}RK" }))),
            status: 422,
            code: "uncovered_character",
        },
        Case {
            name: "unknown shape",
            bytes: post(a, &spec(json!({ "shape": "sharkk" }))),
            status: 422,
            code: "unknown_shape",
        },
        Case {
            name: "unknown font",
            bytes: post(a, &spec(json!({ "font": "../../etc/passwd" }))),
            status: 422,
            code: "unknown_font",
        },
        Case {
            name: "unknown script",
            bytes: post(a, &spec(json!({ "script": "klingon" }))),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "negative K",
            bytes: post(a, &spec(json!({ "candidates": -1 }))),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "huge K",
            bytes: post(a, &spec(json!({ "candidates": 100000, "top": 2 }))),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "zero K",
            bytes: post(a, &spec(json!({ "candidates": 0, "top": 0 }))),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "top above K",
            bytes: post(a, &spec(json!({ "top": 5 }))),
            status: 422,
            code: "top_exceeds_candidates",
        },
        Case {
            name: "too few iterations",
            bytes: post(a, &spec(json!({ "iterations": 5 }))),
            status: 422,
            code: "invalid_field",
        },
        Case { name: "no mask at all", bytes: post(a, "{\"word\": \"SHARK\"}"), status: 400, code: "mask_missing" },
        Case {
            name: "huge body",
            bytes: post(a, &format!("{{\"word\": \"{}\"}}", "A".repeat(1024 * 1024))),
            status: 413,
            code: "payload_too_large",
        },
        Case {
            name: "wrong content type",
            bytes: request("POST", "/v1/jobs", a, &[("Content-Type", "text/plain")], b"SHARK"),
            status: 415,
            code: "unsupported_media_type",
        },
        Case {
            name: "upload that is not an image",
            bytes: mp(&[
                ("spec", None, "application/json", good_spec.as_bytes()),
                ("mask", Some("m.png"), "image/png", b"GIF89a not really"),
            ]),
            status: 422,
            code: "mask_not_image",
        },
        Case {
            name: "empty mask image",
            bytes: mp(&[
                ("spec", None, "application/json", good_spec.as_bytes()),
                ("mask", Some("m.png"), "image/png", &black),
            ]),
            status: 422,
            code: "mask_empty",
        },
        Case {
            name: "huge upload",
            bytes: mp(&[
                ("spec", None, "application/json", good_spec.as_bytes()),
                ("mask", Some("m.png"), "image/png", &huge_upload),
            ]),
            status: 413,
            code: "payload_too_large",
        },
        Case {
            name: "multipart without spec",
            bytes: mp(&[("mask", Some("m.png"), "image/png", &png)]),
            status: 400,
            code: "invalid_multipart",
        },
        Case {
            name: "shape and upload both",
            bytes: mp(&[
                ("spec", None, "application/json", spec(json!({})).as_bytes()),
                ("mask", Some("m.png"), "image/png", &png),
            ]),
            status: 400,
            code: "mask_missing",
        },
        Case {
            name: "garbage multipart",
            bytes: request(
                "POST",
                "/v1/jobs",
                a,
                &[("Content-Type", "multipart/form-data; boundary=zz")],
                b"--yy\r\nnonsense",
            ),
            status: 400,
            code: "invalid_multipart",
        },
        Case {
            name: "path traversal in id",
            bytes: request("GET", "/v1/jobs/..%2F..%2Fetc%2Fpasswd", a, &[], b""),
            status: 400,
            code: "invalid_id",
        },
        Case {
            name: "raw traversal",
            bytes: request("GET", "/v1/jobs/../../etc/passwd", a, &[], b""),
            status: 404,
            code: "not_found",
        },
        Case {
            name: "SQL in id",
            bytes: request("GET", "/v1/jobs/j'%20OR%201=1--", a, &[], b""),
            status: 400,
            code: "invalid_id",
        },
        Case {
            name: "another user's job",
            bytes: request("GET", &format!("/v1/jobs/{id}"), Some(&bob), &[], b""),
            status: 404,
            code: "not_found",
        },
        Case {
            name: "cancel another user's job",
            bytes: request("POST", &format!("/v1/jobs/{id}/cancel"), Some(&bob), &[], b""),
            status: 404,
            code: "not_found",
        },
        Case {
            name: "download traversal",
            bytes: request("GET", &format!("/v1/jobs/{id}/results/..%2F..%2Fmst.db"), a, &[], b""),
            status: 404,
            code: "not_found",
        },
        Case {
            name: "worker key submits",
            bytes: post(Some(&worker), &spec(json!({}))),
            status: 403,
            code: "forbidden",
        },
        Case {
            name: "user key leases",
            bytes: request("POST", "/v1/worker/lease", a, &json_h, lease_body(PROTOCOL_VERSION).as_bytes()),
            status: 403,
            code: "forbidden",
        },
        Case {
            name: "user creates users",
            bytes: request("POST", "/v1/admin/users", a, &json_h, br#"{"name":"eve","role":"admin"}"#),
            status: 403,
            code: "forbidden",
        },
        Case {
            name: "bad state filter",
            bytes: request("GET", "/v1/jobs?state=bogus", a, &[], b""),
            status: 400,
            code: "invalid_query",
        },
        Case {
            name: "forged cursor",
            bytes: request("GET", "/v1/jobs?cursor=%27%3BDROP%20TABLE%20jobs", a, &[], b""),
            status: 400,
            code: "invalid_cursor",
        },
        Case {
            name: "limit out of range",
            bytes: request("GET", "/v1/jobs?limit=100000", a, &[], b""),
            status: 400,
            code: "invalid_query",
        },
        Case {
            name: "idempotency key reused with another body",
            bytes: request(
                "POST",
                "/v1/jobs",
                a,
                &[("Content-Type", "application/json"), ("Idempotency-Key", "k1")],
                spec(json!({ "word": "CAT" })).as_bytes(),
            ),
            status: 409,
            code: "idempotency_conflict",
        },
        Case {
            name: "method not allowed",
            bytes: request("DELETE", "/v1/jobs", a, &[], b""),
            status: 405,
            code: "method_not_allowed",
        },
        Case {
            name: "forged lease completes a task",
            bytes: request(
                "POST",
                &format!("/v1/worker/tasks/{id}.g0/complete"),
                Some(&worker),
                &json_h,
                completion(&square_candidate(10.0)).as_bytes(),
            ),
            status: 409,
            code: "stale_lease",
        },
        Case {
            name: "worker sends a candidate that is not one",
            bytes: request(
                "POST",
                &format!("/v1/worker/tasks/{id}.g0/complete"),
                Some(&worker),
                &json_h,
                completion(&json!({ "seed": 0, "glyphs": "none" })).as_bytes(),
            ),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "worker sends a candidate far off its canvas",
            bytes: request(
                "POST",
                &format!("/v1/worker/tasks/{id}.g0/complete"),
                Some(&worker),
                &json_h,
                completion(&square_candidate(1e9)).as_bytes(),
            ),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "worker of an older protocol leases",
            bytes: request(
                "POST",
                "/v1/worker/lease",
                Some(&worker),
                &json_h,
                lease_body(PROTOCOL_VERSION - 1).as_bytes(),
            ),
            status: 422,
            code: "invalid_field",
        },
        Case {
            name: "unknown task action",
            bytes: request("POST", &format!("/v1/worker/tasks/{id}.g0/finish"), Some(&worker), &json_h, b"{}"),
            status: 404,
            code: "not_found",
        },
        Case {
            name: "task action on a malformed task id",
            bytes: request("POST", "/v1/worker/tasks/..%2Fjobs/heartbeat", Some(&worker), &json_h, b"{}"),
            status: 400,
            code: "invalid_id",
        },
        Case {
            name: "user key heartbeats",
            bytes: request(
                "POST",
                &format!("/v1/worker/tasks/{id}.g0/heartbeat"),
                a,
                &json_h,
                br#"{"lease_id":"deadbeef"}"#,
            ),
            status: 403,
            code: "forbidden",
        },
        Case {
            name: "unknown path",
            bytes: request("GET", "/v1/nothing-here", a, &[], b""),
            status: 404,
            code: "not_found",
        },
    ];
    assert!(cases.len() >= 20);
    let mut failures = Vec::new();
    for c in &cases {
        match server.send(&c.bytes) {
            None => failures.push(format!("{}: no answer", c.name)),
            Some(r) => {
                let body = r.text();
                let parsed: Option<serde_json::Value> = serde_json::from_slice(&r.body).ok();
                let code =
                    parsed.as_ref().and_then(|v| v["error"]["code"].as_str().map(String::from)).unwrap_or_default();
                let message =
                    parsed.as_ref().and_then(|v| v["error"]["message"].as_str().map(String::from)).unwrap_or_default();
                if r.status != c.status || code != c.code || message.is_empty() {
                    failures.push(format!("{}: want {} {}, got {} {body}", c.name, c.status, c.code, r.status));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} of {} cases wrong:\n{}", failures.len(), cases.len(), failures.join("\n"));
    // The old worker's refusal says which protocols (it logs this sentence and backs off).
    let old = PROTOCOL_VERSION - 1;
    let r = server.call("POST", "/v1/worker/lease", Some(&worker), &json_h, lease_body(old).as_bytes());
    let message = r.json()["error"]["message"].as_str().unwrap_or_default().to_string();
    assert!(message.contains(&format!("protocol {PROTOCOL_VERSION}, not {old}")), "{message}");
    assert_eq!(server.stats(), before, "the store is unchanged");
    assert_eq!(server.job(&id, &alice)["state"], "queued");
    assert_eq!(server.get("/healthz", None).unwrap().status, 200, "and the server is still up");
}

/// A lease request speaking worker protocol `protocol`.
fn lease_body(protocol: u32) -> String {
    json!({ "worker": "x", "protocol": protocol, "capabilities": { "kinds": ["global"] } }).to_string()
}

/// A task completion with a forged lease carrying `candidate`.
fn completion(candidate: &serde_json::Value) -> String {
    json!({ "lease_id": "deadbeef", "candidate": candidate, "summary": { "seed": 0, "hull_iou": 1, "score": 1 } })
        .to_string()
}

/// Words with nothing to draw, or with control and format characters in them, are
/// refused at the door (422 `invalid_word`, naming the code points), and no job is made:
/// before, they were accepted and failed late, after the lease expired three times.
#[test]
fn invisible_characters_in_a_word_are_refused_at_the_door() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    let before = server.stats();
    for (word, named) in [
        ("\u{200B}\u{200B}", "U+200B"),
        ("\u{0}", "U+0000"),
        ("\u{202E}", "U+202E"),
        ("\u{FEFF}", "U+FEFF"),
        ("\u{AD}", "U+00AD"),
        ("\u{7}", "U+0007"),
        ("FI\u{0}SH", "U+0000"),
    ] {
        let r =
            server.post_json("/v1/jobs", &alice, &json!({ "word": word, "shape": "fish", "candidates": 2, "top": 1 }));
        assert_eq!(r.status, 422, "{word:?}: {}", r.text());
        let v = r.json();
        assert_eq!(v["error"]["code"], "invalid_word", "{word:?}: {v}");
        let message = v["error"]["message"].as_str().unwrap_or_default();
        assert!(message.contains(named), "{word:?}: the message names {named}: {message}");
    }
    assert_eq!(server.stats(), before, "no job was created");
    let r = server.call("GET", "/v1/jobs", Some(&alice), &[], b"");
    assert_eq!(r.json()["jobs"].as_array().map(Vec::len), Some(0), "{}", r.text());
}
