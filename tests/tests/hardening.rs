//! The hostile pass's smaller findings (issue 13): repeated multipart parts, what an
//! admin may do, the case of the auth scheme, early 413s and slow bodies, and mask
//! canvases only at the levels' sizes.

use std::time::{Duration, Instant};

use mst_tests::http::{raw, request};
use mst_tests::{Server, ServerOpts, ellipse_png, multipart};
use serde_json::json;

#[test]
fn a_repeated_multipart_part_is_refused_and_changes_nothing() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    let before = server.stats();
    let spec = json!({ "word": "FISH", "candidates": 2, "top": 1 }).to_string();
    let (a, b) = (ellipse_png(64), ellipse_png(96));
    for (what, parts) in [
        (
            "mask",
            vec![
                ("spec", None, "application/json", spec.as_bytes()),
                ("mask", Some("a.png"), "image/png", &a[..]),
                ("mask", Some("b.png"), "image/png", &b[..]),
            ],
        ),
        (
            "spec",
            vec![
                ("spec", None, "application/json", spec.as_bytes()),
                ("spec", None, "application/json", spec.as_bytes()),
                ("mask", Some("a.png"), "image/png", &a[..]),
            ],
        ),
    ] {
        let (ct, body) = multipart(&parts);
        let r = server.call("POST", "/v1/jobs", Some(&alice), &[("Content-Type", &ct)], &body);
        assert_eq!((r.status, r.code().as_str()), (400, "invalid_multipart"), "{what} twice: {}", r.text());
        assert!(r.text().contains(&format!("'{what}' part appears more than once")), "{}", r.text());
    }
    assert_eq!(server.stats(), before);
}

#[test]
fn an_admin_lists_and_cancels_any_job() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    let bob = server.create_user("bob", "user");
    let admin = server.admin_key.clone();
    let spec = json!({ "word": "FISH", "shape": "fish", "candidates": 2, "top": 1 });
    let a = server.submit(&alice, &spec)["id"].as_str().unwrap().to_string();
    let b = server.submit(&bob, &spec)["id"].as_str().unwrap().to_string();
    let ids = |path: &str, key: &str| -> Vec<String> {
        let r = server.call("GET", path, Some(key), &[], b"");
        assert_eq!(r.status, 200, "{path}: {}", r.text());
        r.json()["jobs"].as_array().unwrap().iter().map(|j| j["id"].as_str().unwrap().to_string()).collect()
    };
    assert_eq!(ids("/v1/jobs", &admin), vec![b.clone(), a.clone()], "every user's jobs, newest first");
    assert_eq!(ids("/v1/jobs?user=alice", &admin), vec![a.clone()], "by name");
    let alice_id = server.job(&a, &admin)["id"].clone();
    assert_eq!(alice_id, json!(a));
    assert_eq!(ids("/v1/jobs?user=nobody", &admin), Vec::<String>::new());
    assert_eq!(ids("/v1/jobs", &alice), vec![a.clone()], "a user still sees only their own");
    assert_eq!(ids("/v1/jobs?user=alice", &alice), vec![a.clone()], "naming oneself is fine");
    let r = server.call("GET", "/v1/jobs?user=bob", Some(&alice), &[], b"");
    assert_eq!((r.status, r.code().as_str()), (403, "forbidden"), "{}", r.text());

    let r = server.call("POST", &format!("/v1/jobs/{a}/cancel"), Some(&admin), &[], b"");
    assert_eq!(r.status, 200, "an admin cancels alice's job: {}", r.text());
    assert_eq!(r.json()["state"], "cancelled");
    assert_eq!(server.job(&a, &alice)["state"], "cancelled");
    let r = server.call("POST", &format!("/v1/jobs/{b}/cancel"), Some(&alice), &[], b"");
    assert_eq!(r.status, 404, "alice still cannot cancel bob's: {}", r.text());
    assert_eq!(server.job(&b, &bob)["state"], "queued");
}

#[test]
fn the_bearer_scheme_is_case_insensitive() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    for scheme in ["bearer", "BEARER", "Bearer"] {
        let auth = format!("{scheme} {alice}");
        let r = server.call("GET", "/v1/jobs", None, &[("Authorization", &auth)], b"");
        assert_eq!(r.status, 200, "{scheme}: {}", r.text());
    }
    let r = server.call("GET", "/v1/jobs", None, &[("Authorization", &format!("Basic {alice}"))], b"");
    assert_eq!(r.status, 401);
}

#[test]
fn a_declared_length_over_the_limit_is_refused_before_the_body_is_read() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    for path in ["/v1/jobs", "/v1/admin/users", "/v1/worker/lease"] {
        let head = format!(
            "POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {alice}\r\n\
             Content-Type: application/json\r\nContent-Length: 100000000\r\n\r\n{{}}"
        );
        let t = Instant::now();
        let r = raw(server.addr, head.as_bytes(), Duration::from_secs(20)).expect("an answer");
        assert!(t.elapsed() < Duration::from_secs(5), "{path}: answered only after {:?}", t.elapsed());
        assert_eq!((r.status, r.code().as_str()), (413, "payload_too_large"), "{path}: {}", r.text());
    }
}

#[test]
fn a_body_that_arrives_too_slowly_is_cut_off_with_408() {
    let server =
        Server::start(ServerOpts { extra: vec!["--body-timeout-ms".into(), "1000".into()], ..ServerOpts::default() });
    let alice = server.create_user("alice", "user");
    let before = server.stats();
    // 60 bytes declared, 13 sent, and the client goes quiet.
    let mut bytes = request("POST", "/v1/jobs", Some(&alice), &[("Content-Type", "application/json")], b"");
    let head = String::from_utf8(bytes.clone()).unwrap().replace("Content-Length: 0", "Content-Length: 60");
    bytes = head.into_bytes();
    bytes.extend_from_slice(b"{\"word\": \"FI");
    let t = Instant::now();
    let r = raw(server.addr, &bytes, Duration::from_secs(20)).expect("an answer");
    assert!(t.elapsed() < Duration::from_secs(8), "answered only after {:?}", t.elapsed());
    assert_eq!((r.status, r.code().as_str()), (408, "request_timeout"), "{}", r.text());
    // A multipart upload that stalls is cut off the same way.
    let (ct, body) = multipart(&[("mask", Some("a.png"), "image/png", &ellipse_png(64))]);
    let mut bytes = format!(
        "POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {alice}\r\nContent-Type: {ct}\r\n\
         Content-Length: {}\r\n\r\n",
        body.len() + 1000
    )
    .into_bytes();
    bytes.extend_from_slice(&body[..body.len() - 10]);
    let r = raw(server.addr, &bytes, Duration::from_secs(20)).expect("an answer");
    assert_eq!((r.status, r.code().as_str()), (408, "request_timeout"), "{}", r.text());
    assert_eq!(server.stats(), before);
}

/// A built-in shape can be drawn at any size, so the mask routes once drew whatever
/// `?size=` asked: 2³¹ was a 500 (the drawing thread died allocating it) and 1 an
/// undocumented 422. Only the levels' canvases are served now, the rest is a 404.
#[test]
fn a_mask_is_served_only_at_the_levels_sizes() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    let worker = server.create_user("w", "worker");
    let spec = json!({ "word": "FISH", "shape": "fish", "candidates": 1, "top": 1 });
    let id = server.submit(&alice, &spec)["id"].as_str().unwrap().to_string();
    for size in [256, 512] {
        let r = server.call("GET", &format!("/v1/worker/jobs/{id}/mask?size={size}"), Some(&worker), &[], b"");
        assert_eq!(r.status, 200, "size {size}: {}", r.text());
        let png = image::load_from_memory(&r.body).expect("a PNG");
        assert_eq!((png.width(), png.height()), (size, size));
    }
    for size in ["2147483648", "1", "300", "0"] {
        let r = server.call("GET", &format!("/v1/worker/jobs/{id}/mask?size={size}"), Some(&worker), &[], b"");
        assert_eq!((r.status, r.code().as_str()), (404, "not_found"), "size {size}: {}", r.text());
        assert!(r.text().contains("served at [256, 512] pixels"), "{}", r.text());
    }
    assert_eq!(server.get("/healthz", None).map(|r| r.status), Some(200), "the server still answers");
}
