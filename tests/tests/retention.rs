//! Retention: the admin purge (and `--keep-days`, which runs the same purge on a timer)
//! deletes finished jobs with their tasks, events and masks, never a job in flight.

use mst_tests::{Server, ServerOpts, Worker};
use serde_json::json;

#[test]
fn purge_deletes_finished_jobs_only() {
    let server = Server::start(ServerOpts::default());
    let key = server.create_user("alice", "user");
    let wkey = server.create_user("w", "worker");
    let spec = json!({ "word": "CAT", "shape": "cat", "candidates": 2, "top": 1, "iterations": 100 });
    let done = server.submit(&key, &spec)["id"].as_str().unwrap().to_string();
    let w = Worker::start(&server, &wkey, 1, "w");
    server.wait_state(&done, &key, &["succeeded"], 120.0);
    drop(w);
    let waiting = server.submit(&key, &spec)["id"].as_str().unwrap().to_string();
    let before = server.stats();

    // Bad requests change nothing.
    for (body, code) in [
        (&b"{\"older_than_days\": -1}"[..], "invalid_field"),
        (b"{\"older_than_days\": 99999}", "invalid_field"),
        (b"{}", "invalid_field"),
        (b"{", "invalid_json"),
    ] {
        let r = server.call(
            "POST",
            "/v1/admin/purge",
            Some(&server.admin_key),
            &[("content-type", "application/json")],
            body,
        );
        assert_eq!((r.status / 100, r.code()), (4, code.to_string()), "{}", r.text());
    }
    let r = server.call(
        "POST",
        "/v1/admin/purge",
        Some(&key),
        &[("content-type", "application/json")],
        b"{\"older_than_days\": 0}",
    );
    assert_eq!(r.status, 403, "only an admin purges");
    assert_eq!(server.stats(), before, "refused purges changed nothing");

    // A day's retention keeps a job finished a moment ago.
    let r = server.post_json("/v1/admin/purge", &server.admin_key, &json!({ "older_than_days": 1 }));
    assert_eq!(r.json(), json!({ "jobs": 0, "tasks": 0, "events": 0 }));
    let r = server.post_json("/v1/admin/purge", &server.admin_key, &json!({ "older_than_days": 0 }));
    assert_eq!(r.status, 200, "{}", r.text());
    let purged = r.json();
    assert_eq!(purged["jobs"], 1, "{purged}");
    assert_eq!(purged["tasks"], 3, "2 global tasks and 1 local task: {purged}");
    assert!(purged["events"].as_u64() >= Some(5), "{purged}");
    assert_eq!(server.call("GET", &format!("/v1/jobs/{done}"), Some(&key), &[], b"").status, 404);
    assert_eq!(server.job(&waiting, &key)["state"], "queued", "a job in flight is kept");
    let after = server.stats();
    assert_eq!(after["jobs"], 1);
    assert_eq!(after["tasks"], 2);
    assert_eq!(after["inflight"], 1, "the waiting job still holds its slot");
}
