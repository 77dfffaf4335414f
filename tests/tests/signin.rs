//! The studio's local sign-in (issue 13, item 8): no key for a header any more; a
//! loopback-bound server prints a one-time link at start, writes it to a 0600 file,
//! keeps only the token's hash, and the token works once, before it expires.

use std::os::unix::fs::PermissionsExt;

use mst_tests::{Response, Server, ServerOpts};
use serde_json::json;
use sha2::{Digest, Sha256};

/// The printed link, checked against the file it is also written to (mode 0600).
fn printed_link(server: &Server) -> String {
    let file = server.data.join("sign-in.url");
    let url = std::fs::read_to_string(&file).expect("sign-in.url written at start").trim().to_string();
    assert_eq!(std::fs::metadata(&file).unwrap().permissions().mode() & 0o777, 0o600, "readable by its user only");
    let log = std::fs::read_to_string(server.data.join("server.log")).unwrap();
    let line = log.lines().rev().find(|l| l.contains("#signin=")).expect("the link is printed");
    assert!(line.ends_with(&url), "the printed line ends with the file's link: {line}");
    let base = format!("{}/#signin=", server.url());
    assert!(url.starts_with(&base), "{url}");
    url
}

fn token_of(url: &str) -> String {
    url.split_once("#signin=").unwrap().1.to_string()
}

fn redeem(server: &Server, token: &str) -> Response {
    let body = json!({ "token": token }).to_string();
    server.call("POST", "/studio/sign-in", None, &[("Content-Type", "application/json")], body.as_bytes())
}

fn keys(server: &Server) -> i64 {
    server.stats()["api_keys"].as_i64().unwrap()
}

#[test]
fn the_header_only_local_key_route_is_gone() {
    let server = Server::start(ServerOpts::default());
    // What the old route handed the admin key for: a loopback Host and the browser's marker.
    for headers in [
        vec![("Sec-Fetch-Site", "same-origin")],
        vec![("Sec-Fetch-Site", "same-origin"), ("Accept", "application/json")],
    ] {
        let r = server.call("GET", "/studio/local-key", None, &headers, b"");
        assert_eq!(r.status, 404, "{}", r.text());
        assert_eq!(r.code(), "not_found");
        assert!(!r.text().contains(&server.admin_key), "no key in the answer");
    }
}

#[test]
fn the_printed_link_signs_in_once_and_only_its_hash_is_stored() {
    let server = Server::start(ServerOpts::default());
    let url = printed_link(&server);
    let token = token_of(&url);
    assert_eq!(token.len(), 64);
    // Only the sha256 is in the store (its file and write-ahead log, before the row is deleted).
    let stored: Vec<u8> =
        ["mst.db", "mst.db-wal"].iter().flat_map(|f| std::fs::read(server.data.join(f)).unwrap_or_default()).collect();
    let hash: String = Sha256::digest(token.as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    let has = |needle: &str| stored.windows(needle.len()).any(|w| w == needle.as_bytes());
    assert!(has(&hash), "the token's hash is stored");
    assert!(!has(&token), "the token itself is not");

    let before = keys(&server);
    let r = redeem(&server, &token);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.header("cache-control"), Some("no-store"));
    let body = r.json();
    assert_eq!((body["name"].as_str(), body["role"].as_str()), (Some("admin"), Some("admin")));
    let key = body["key"].as_str().unwrap().to_string();
    assert_ne!(key, server.admin_key, "a key of its own");
    assert_eq!(keys(&server), before + 1);
    let jobs = server.call("GET", "/v1/jobs?limit=1", Some(&key), &[], b"");
    assert_eq!(jobs.status, 200, "the key works: {}", jobs.text());
    assert!(!server.data.join("sign-in.url").exists(), "the spent link's file is removed");

    let again = redeem(&server, &token);
    assert_eq!(again.status, 401, "a second use: {}", again.text());
    assert_eq!(again.code(), "unauthorized");
    assert!(again.json()["error"]["message"].as_str().unwrap().contains("works once"));
    assert_eq!(keys(&server), before + 1, "nothing minted by the refused try");
}

#[test]
fn an_expired_link_is_refused_and_a_restart_ends_the_old_one() {
    let opts = ServerOpts { extra: vec!["--signin-ttl-ms".into(), "600".into()], ..ServerOpts::default() };
    let mut server = Server::start(opts);
    let stale = token_of(&printed_link(&server));
    std::thread::sleep(std::time::Duration::from_millis(900));
    let before = keys(&server);
    let r = redeem(&server, &stale);
    assert_eq!((r.status, r.code()), (401, "unauthorized".to_string()), "expired: {}", r.text());
    assert_eq!(keys(&server), before);

    server.opts.extra.clear();
    server.restart();
    let fresh = token_of(&printed_link(&server));
    assert_ne!(fresh, stale, "a new link at each start");
    let r = redeem(&server, &stale);
    assert_eq!(r.status, 401, "the old link died with the restart");
    assert_eq!(redeem(&server, &fresh).status, 200);
}

#[test]
fn malformed_sign_in_requests_get_a_4xx_and_mint_nothing() {
    let server = Server::start(ServerOpts::default());
    let token = token_of(&printed_link(&server));
    let before = keys(&server);
    // Well formed (64 hex digits), differing from the real token in every place.
    let other: String = token.chars().map(|c| if c == 'a' { 'b' } else { 'a' }).collect();
    let post =
        |ct: &str, body: &str| server.call("POST", "/studio/sign-in", None, &[("Content-Type", ct)], body.as_bytes());
    let cases = [
        (post("text/plain", &json!({ "token": token }).to_string()), 415, "unsupported_media_type"),
        (post("application/json", "{\"token\":"), 400, "invalid_json"),
        (post("application/json", &json!({ "token": token, "user": "root" }).to_string()), 422, "invalid_field"),
        (post("application/json", &json!({ "token": "../../admin.key" }).to_string()), 401, "unauthorized"),
        (post("application/json", &json!({ "token": other }).to_string()), 401, "unauthorized"),
    ];
    for (i, (r, status, code)) in cases.iter().enumerate() {
        assert_eq!((r.status, r.code()), (*status, code.to_string()), "case {i}: {}", r.text());
    }
    let get = server.call("GET", "/studio/sign-in", None, &[], b"");
    assert_eq!(get.status, 405);
    assert_eq!(keys(&server), before);
    assert_eq!(redeem(&server, &token).status, 200, "the good token still works after the bad tries");
}
