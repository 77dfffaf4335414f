//! Faults: workers and the server die mid-job; nothing is lost and nothing done twice.

use mst_tests::{Server, ServerOpts, Worker, wait_for};
use serde_json::{Value, json};

fn counts(server: &Server, id: &str) -> (usize, i64) {
    let tasks = server.tasks(id);
    let done = tasks.iter().filter(|t| t["state"] == "done").count();
    let completions: i64 = tasks.iter().map(|t| t["completions"].as_i64().unwrap()).sum();
    for t in &tasks {
        assert!(t["completions"].as_i64() <= Some(1), "a task completed twice: {t}");
    }
    (done, completions)
}

fn running(server: &Server, id: &str, key: &str) -> bool {
    server.job(id, key)["progress"]["global"]["running"].as_u64() >= Some(1)
}

#[test]
fn worker_killed_mid_task_the_job_still_succeeds() {
    let server = Server::start(ServerOpts { lease_ttl_ms: 1_500, ..ServerOpts::default() });
    let wkey = server.create_user("w", "worker");
    let key = server.create_user("alice", "user");
    let mut a = Worker::start(&server, &wkey, 1, "a");
    let id =
        server
            .submit(&key, &json!({ "word": "SHARK", "shape": "shark", "candidates": 2, "top": 1, "iterations": 2000 }))
            ["id"]
            .as_str()
            .unwrap()
            .to_string();
    wait_for(60.0, "worker a to be running a task", || running(&server, &id, &key).then_some(()));
    let victim: Value = server.tasks(&id).into_iter().find(|t| t["state"] == "leased").expect("a leased task");
    a.kill9();
    let _b = Worker::start(&server, &wkey, 1, "b");
    let v = server.wait_state(&id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(v["state"], "succeeded", "{v}");
    let again = server.tasks(&id).into_iter().find(|t| t["id"] == victim["id"]).unwrap();
    assert!(again["attempts"].as_i64() >= Some(2), "the killed worker's task was re-leased: {again}");
    assert_eq!(again["worker"].as_str().map(|w| w.starts_with("b")), Some(true), "worker b finished it: {again}");
    assert!(again["error"].is_null(), "a task done on a retry keeps no stale error: {again}");
    let (done, completions) = counts(&server, &id);
    // K = 2 global tasks and N = 1 local task.
    assert_eq!((done, completions), (3, 3), "every task done exactly once");
    let m = server.get("/metrics", None).unwrap().text();
    assert!(!m.contains("mst_leases_expired_total 0\n"), "the lease expired:\n{m}");
}

#[test]
fn server_killed_mid_job_and_restarted_the_job_succeeds() {
    let mut server = Server::start(ServerOpts { lease_ttl_ms: 3_000, ..ServerOpts::default() });
    let wkey = server.create_user("w", "worker");
    let key = server.create_user("alice", "user");
    let _w = Worker::start(&server, &wkey, 1, "w");
    let id =
        server
            .submit(&key, &json!({ "word": "SHARK", "shape": "shark", "candidates": 3, "top": 1, "iterations": 1500 }))
            ["id"]
            .as_str()
            .unwrap()
            .to_string();
    wait_for(90.0, "one candidate done and another running", || {
        let v = server.job(&id, &key);
        (v["progress"]["global"]["done"].as_u64() >= Some(1) && v["progress"]["global"]["running"].as_u64() >= Some(1))
            .then_some(())
    });
    server.restart(); // kill -9, then start again on the same port and data
    let v = server.wait_state(&id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(v["state"], "succeeded", "{v}");
    let (done, completions) = counts(&server, &id);
    // K = 3 global tasks and N = 1 local task.
    assert_eq!((done, completions), (4, 4), "nothing lost, nothing done twice");
    assert_eq!(v["results"].as_array().unwrap().len(), 1);
}

#[test]
fn worker_sigterm_hands_back_its_lease() {
    // A long TTL: the task can only be back in the queue quickly if it was handed back.
    let server = Server::start(ServerOpts { lease_ttl_ms: 60_000, ..ServerOpts::default() });
    let wkey = server.create_user("w", "worker");
    let key = server.create_user("alice", "user");
    let mut w = Worker::start(&server, &wkey, 1, "w");
    let id =
        server
            .submit(&key, &json!({ "word": "SHARK", "shape": "shark", "candidates": 1, "top": 1, "iterations": 2000 }))
            ["id"]
            .as_str()
            .unwrap()
            .to_string();
    wait_for(60.0, "a running task", || running(&server, &id, &key).then_some(()));
    let t0 = std::time::Instant::now();
    assert!(w.terminate(15), "the worker exits 0 on SIGTERM");
    assert!(t0.elapsed().as_secs() < 10, "and promptly ({:?})", t0.elapsed());
    let t = &server.tasks(&id)[0];
    assert_eq!(t["state"], "queued", "the lease was handed back: {t}");
    assert_eq!(t["attempts"], 0, "a hand-back does not use up a try: {t}");
}

#[test]
fn a_stale_lease_cannot_complete_a_task() {
    let server = Server::start(ServerOpts { lease_ttl_ms: 60_000, ..ServerOpts::default() });
    let wkey = server.create_user("w", "worker");
    let key = server.create_user("alice", "user");
    let id = server.submit(
        &key,
        // No local stage: the job is over when its one global task is.
        &json!({ "word": "SHARK", "shape": "shark", "candidates": 1, "top": 1, "iterations": 10, "refine": false }),
    )["id"]
        .as_str()
        .unwrap()
        .to_string();
    let lease_req = json!({ "worker": "manual", "protocol": mst_proto::PROTOCOL_VERSION, "capabilities": { "kinds": ["global"] }, "wait_ms": 0 });
    let lease = server.post_json("/v1/worker/lease", &wkey, &lease_req).json()["task"].clone();
    let task = lease["task_id"].as_str().unwrap();
    let good = lease["lease_id"].as_str().unwrap();
    let result = |lease_id: &str| {
        json!({ "lease_id": lease_id, "candidate": mst_tests::square_candidate(10.0),
                "summary": { "seed": 0, "hull_iou": 0.5, "score": 0.5 } })
    };
    let hb =
        server.post_json(&format!("/v1/worker/tasks/{task}/heartbeat"), &wkey, &json!({ "lease_id": "0000" })).json();
    assert_eq!(hb["directive"], "stop");
    assert_eq!(hb["reason"], "lease_lost");
    let r = server.post_json(&format!("/v1/worker/tasks/{task}/complete"), &wkey, &result("0000"));
    assert_eq!((r.status, r.code().as_str()), (409, "stale_lease"));
    let r = server.post_json(&format!("/v1/worker/tasks/{task}/complete"), &wkey, &result(good));
    assert_eq!(r.status, 200, "{}", r.text());
    let r = server.post_json(&format!("/v1/worker/tasks/{task}/complete"), &wkey, &result(good));
    assert_eq!((r.status, r.code().as_str()), (409, "stale_lease"), "a second completion is ignored");
    let tasks = server.tasks(&id);
    assert_eq!(tasks[0]["completions"], 1);
    assert_eq!(server.job(&id, &key)["state"], "succeeded");
    // What was accepted downloads as an image.
    let svg = server.get(&format!("/v1/jobs/{id}/results/1.svg"), Some(&key)).unwrap();
    assert_eq!(svg.status, 200, "{}", svg.text());
    assert!(svg.text().contains("<path"), "{}", svg.text());
}
