//! The happy paths, end to end: the real server binary, real worker processes, HTTP.

use mst_tests::{Server, ServerOpts, Worker, ellipse_png, multipart, wait_for};
use serde_json::{Value, json};

/// Small jobs keep the suite fast: K=4, N=2, few iterations.
fn spec(word: &str, shape: &str, iterations: u32) -> Value {
    json!({ "word": word, "shape": shape, "candidates": 4, "top": 2, "iterations": iterations })
}

fn assert_completed_once(server: &Server, id: &str) {
    for t in server.tasks(id) {
        if t["state"] == "done" {
            assert_eq!(t["completions"], 1, "task completed more than once: {t}");
        } else {
            assert_eq!(t["completions"], 0, "unfinished task with a completion: {t}");
        }
    }
}

#[test]
fn shark_succeeds_and_downloads_are_valid() {
    let server = Server::start(ServerOpts::default());
    let wkey = server.create_user("w", "worker");
    let _w = Worker::start(&server, &wkey, 2, "w1");
    let key = server.create_user("alice", "user");

    let job = server.submit(&key, &spec("SHARK", "shark", 40));
    let id = job["id"].as_str().unwrap();
    assert_eq!(job["state"], "queued");
    let done = server.wait_state(id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(done["state"], "succeeded", "{done}");
    let results = done["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    assert!(results[0]["score"].as_f64() >= results[1]["score"].as_f64(), "results ranked by score");
    assert_eq!(done["global_candidates"].as_array().unwrap().len(), 4);
    assert_eq!(done["local"], "done", "the local level refined the top N: {done}");

    let svg = server.call("GET", results[0]["links"]["svg"].as_str().unwrap(), Some(&key), &[], b"");
    assert_eq!(svg.status, 200);
    assert_eq!(svg.header("content-type"), Some("image/svg+xml"));
    let text = svg.text();
    assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"), "not an SVG: {text}");
    assert!(text.contains("<path"), "the SVG has no glyph paths: {text}");
    assert!(text.contains("viewBox"), "the SVG has no viewBox: {text}");

    let png = server.call("GET", results[0]["links"]["png"].as_str().unwrap(), Some(&key), &[], b"");
    assert_eq!(png.status, 200);
    assert!(png.body.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    let cjson = server.call("GET", results[1]["links"]["json"].as_str().unwrap(), Some(&key), &[], b"");
    assert_eq!(cjson.status, 200);
    assert!(cjson.json().is_object());
    let cand = server.call("GET", &format!("/v1/jobs/{id}/candidates/3.svg"), Some(&key), &[], b"");
    assert_eq!(cand.status, 200);
    let mask = server.call("GET", &format!("/v1/jobs/{id}/mask.png"), Some(&key), &[], b"");
    assert_eq!(mask.status, 200);
    assert!(mask.body.starts_with(b"\x89PNG"));

    // The event log tells the whole story, in order.
    let ev = server.call("GET", &format!("/v1/jobs/{id}/events"), Some(&key), &[], b"").text();
    let order: Vec<&str> =
        ["\"queued\"", "\"global\"", "event: candidate", "\"culling\"", "event: result", "\"succeeded\""]
            .into_iter()
            .collect();
    let mut at = 0;
    for needle in order {
        let p = ev[at..].find(needle).unwrap_or_else(|| panic!("{needle} missing (in order) from events:\n{ev}"));
        at += p;
    }
    assert_completed_once(&server, id);
}

#[test]
fn uploaded_mask_job_succeeds() {
    let server = Server::start(ServerOpts::default());
    let wkey = server.create_user("w", "worker");
    let _w = Worker::start(&server, &wkey, 2, "w1");
    let key = server.create_user("alice", "user");
    let png = ellipse_png(256);
    let spec = json!({ "word": "FISH", "candidates": 2, "top": 1, "iterations": 30 }).to_string();
    let (ct, body) =
        multipart(&[("spec", None, "application/json", spec.as_bytes()), ("mask", Some("m.png"), "image/png", &png)]);
    let r = server.call("POST", "/v1/jobs", Some(&key), &[("Content-Type", &ct)], &body);
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    assert_eq!(r.json()["mask"], "upload");
    let done = server.wait_state(&id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(done["state"], "succeeded", "{done}");
    let mask = server.call("GET", &format!("/v1/jobs/{id}/mask.png"), Some(&key), &[], b"");
    assert_eq!(mask.status, 200);
    assert!(mask.body.starts_with(b"\x89PNG"));
    let svg = server.call("GET", &format!("/v1/jobs/{id}/results/1.svg"), Some(&key), &[], b"");
    assert_eq!(svg.status, 200, "{}", svg.text());
    assert_completed_once(&server, &id);
}

#[test]
fn users_cannot_see_each_others_jobs() {
    let server = Server::start(ServerOpts::default());
    let alice = server.create_user("alice", "user");
    let bob = server.create_user("bob", "user");
    let job = server.submit(&alice, &spec("SHARK", "shark", 20));
    let id = job["id"].as_str().unwrap();
    for path in [
        format!("/v1/jobs/{id}"),
        format!("/v1/jobs/{id}/events"),
        format!("/v1/jobs/{id}/mask.png"),
        format!("/v1/jobs/{id}/results/1.svg"),
        format!("/v1/jobs/{id}/candidates/0.json"),
    ] {
        let r = server.call("GET", &path, Some(&bob), &[], b"");
        assert_eq!(r.status, 404, "{path}: {}", r.text());
        assert_eq!(r.code(), "not_found");
    }
    let r = server.call("POST", &format!("/v1/jobs/{id}/cancel"), Some(&bob), &[], b"");
    assert_eq!(r.status, 404);
    let bobs = server.call("GET", "/v1/jobs", Some(&bob), &[], b"").json();
    assert_eq!(bobs["jobs"].as_array().unwrap().len(), 0);
    let alices = server.call("GET", "/v1/jobs", Some(&alice), &[], b"").json();
    assert_eq!(alices["jobs"][0]["id"], *id);
    assert_eq!(server.job(id, &alice)["state"], "queued", "bob's cancel changed nothing");
}

#[test]
fn idempotent_resubmission_returns_the_same_job() {
    let server = Server::start(ServerOpts::default());
    let key = server.create_user("alice", "user");
    let body = spec("SHARK", "shark", 20).to_string();
    let h = [("Content-Type", "application/json"), ("Idempotency-Key", "order-42")];
    let a = server.call("POST", "/v1/jobs", Some(&key), &h, body.as_bytes());
    let b = server.call("POST", "/v1/jobs", Some(&key), &h, body.as_bytes());
    assert_eq!(a.status, 201);
    assert_eq!(b.status, 200);
    assert_eq!(a.json()["id"], b.json()["id"]);
    assert_eq!(server.stats()["jobs"], 1);
    let other = spec("CAT", "shark", 20).to_string();
    let c = server.call("POST", "/v1/jobs", Some(&key), &h, other.as_bytes());
    assert_eq!(c.status, 409);
    assert_eq!(c.code(), "idempotency_conflict");
    // Another user's identical key is another job.
    let bob = server.create_user("bob", "user");
    let d = server.call("POST", "/v1/jobs", Some(&bob), &h, body.as_bytes());
    assert_eq!(d.status, 201);
    assert_ne!(d.json()["id"], a.json()["id"]);
}

#[test]
fn cancel_mid_run_stops_the_work() {
    let server = Server::start(ServerOpts::default());
    let wkey = server.create_user("w", "worker");
    let _w = Worker::start(&server, &wkey, 1, "w1");
    let key = server.create_user("alice", "user");
    let long = json!({ "word": "SHARK", "shape": "shark", "candidates": 2, "top": 1, "iterations": 2000 });
    let id = server.submit(&key, &long)["id"].as_str().unwrap().to_string();
    // Mid-run: a task has started and reported iterations in a heartbeat.
    wait_for(60.0, "a running task that reported progress", || {
        let v = server.job(&id, &key);
        let running = v["progress"]["global"]["running"].as_u64() >= Some(1);
        (running && v["progress"]["fraction"].as_f64() > Some(0.0)).then_some(())
    });
    let r = server.call("POST", &format!("/v1/jobs/{id}/cancel"), Some(&key), &[], b"");
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["state"], "cancelled");
    // The progress says what was done: a few iterations of one task, not ≈ all of it.
    let progress = &r.json()["progress"];
    assert_eq!(progress["global"]["cancelled"], 2, "{progress}");
    assert_eq!(progress["global"]["failed"], 0, "{progress}");
    assert!(progress["fraction"].as_f64() < Some(0.34), "less than one task's worth was done: {progress}");
    let tasks = server.tasks(&id);
    assert!(tasks.iter().all(|t| t["state"] == "cancelled"), "no task left queued or running: {tasks:?}");
    // The worker learns on its next heartbeat (every 200 ms here) and the engine stops at its
    // next iteration, which frees the only worker slot: a new small job can then start.
    let small =
        server.submit(&key, &json!({ "word": "AB", "shape": "shark", "candidates": 1, "top": 1, "iterations": 10 }));
    let sid = small["id"].as_str().unwrap();
    // No bound on how soon: on a loaded two-core CI machine a wall-clock bound flakes. The
    // wait's 60 s only keeps a cancel that never arrives from hanging the test; the worker's
    // own account below is what shows the cancel worked.
    let v = server.wait_state(sid, &key, &["succeeded", "failed"], 60.0);
    assert_eq!(v["state"], "succeeded");
    // The cancel reached the worker while the task ran, and the engine stopped there: long
    // before its 2000 iterations, and without reporting a result.
    let log = std::fs::read_to_string(server.data.join("worker-w1.log")).unwrap_or_default();
    let ids: Vec<&str> = tasks.iter().filter_map(|t| t["id"].as_str()).collect();
    let stop = log
        .lines()
        .find(|l| l.contains("stopped by the server") && ids.iter().any(|t| l.contains(t)))
        .unwrap_or_else(|| panic!("the worker did not stop a task of the cancelled job {ids:?}:\n{log}"));
    // "… stopped by the server at iteration N of M task=… reason=cancelled"
    let number = |s: &str| s.chars().take_while(char::is_ascii_digit).collect::<String>().parse::<u32>().ok();
    let at = stop.split("stopped by the server at iteration ").nth(1).unwrap_or_default();
    let (iteration, total) = at
        .split_once(" of ")
        .and_then(|(i, t)| Some((number(i)?, number(t)?)))
        .unwrap_or_else(|| panic!("no iteration in the worker's stop line: {stop}"));
    assert_eq!(total, 2000, "{stop}");
    assert!(iteration < total, "the cancelled task ran to its end: {stop}");
    let tasks = server.tasks(&id);
    assert!(tasks.iter().all(|t| t["completions"] == 0), "a cancelled task reported a result: {tasks:?}");
    // Cancelling again is harmless; cancelling a finished job is a 409.
    assert_eq!(server.call("POST", &format!("/v1/jobs/{id}/cancel"), Some(&key), &[], b"").status, 200);
    let r = server.call("POST", &format!("/v1/jobs/{sid}/cancel"), Some(&key), &[], b"");
    assert_eq!((r.status, r.code().as_str()), (409, "job_finished"));
}

#[test]
fn embedded_workers_and_graceful_shutdown() {
    let mut server = Server::start(ServerOpts { embedded_workers: 2, ..ServerOpts::default() });
    let key = server.create_user("alice", "user");
    let id = server.submit(&key, &spec("SHARK", "shark", 30))["id"].as_str().unwrap().to_string();
    let v = server.wait_state(&id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(v["state"], "succeeded", "{v}");
    // A job in progress when SIGTERM comes: leases are handed back, the process exits 0.
    let long = json!({ "word": "SHARK", "shape": "shark", "candidates": 2, "top": 1, "iterations": 2000 });
    let id2 = server.submit(&key, &long)["id"].as_str().unwrap().to_string();
    wait_for(60.0, "a running task", || {
        (server.job(&id2, &key)["progress"]["global"]["running"].as_u64() >= Some(1)).then_some(())
    });
    assert!(server.terminate(20), "exits 0 on SIGTERM:\n{}", server.log_tail());
    assert!(server.log_tail().contains("stopped"));
}

#[test]
fn list_filters_and_paginates() {
    let server = Server::start(ServerOpts::default());
    let key = server.create_user("alice", "user");
    let ids: Vec<String> =
        (0..3).map(|_| server.submit(&key, &spec("SHARK", "shark", 20))["id"].as_str().unwrap().to_string()).collect();
    let p1 = server.call("GET", "/v1/jobs?limit=2", Some(&key), &[], b"").json();
    assert_eq!(p1["jobs"].as_array().unwrap().len(), 2);
    assert_eq!(p1["jobs"][0]["id"], *ids[2], "newest first");
    let cursor = p1["next_cursor"].as_str().expect("a next page");
    let p2 = server.call("GET", &format!("/v1/jobs?limit=2&cursor={cursor}"), Some(&key), &[], b"").json();
    assert_eq!(p2["jobs"].as_array().unwrap().len(), 1);
    assert_eq!(p2["jobs"][0]["id"], *ids[0]);
    assert!(p2["next_cursor"].is_null());
    let q = server.call("GET", "/v1/jobs?state=queued", Some(&key), &[], b"").json();
    assert_eq!(q["jobs"].as_array().unwrap().len(), 3);
    let s = server.call("GET", "/v1/jobs?state=succeeded", Some(&key), &[], b"").json();
    assert_eq!(s["jobs"].as_array().unwrap().len(), 0);
}

#[test]
fn in_flight_cap_gives_429_with_retry_after() {
    let server = Server::start(ServerOpts { max_inflight: 2, ..ServerOpts::default() });
    let key = server.create_user("alice", "user");
    server.submit(&key, &spec("SHARK", "shark", 20));
    let second = server.submit(&key, &spec("SHARK", "shark", 20));
    let r = server.post_json("/v1/jobs", &key, &spec("SHARK", "shark", 20));
    assert_eq!(r.status, 429);
    assert_eq!(r.code(), "too_many_requests");
    assert!(r.header("retry-after").is_some());
    assert_eq!(server.stats()["jobs"], 2);
    // A cancel frees a slot.
    server.call("POST", &format!("/v1/jobs/{}/cancel", second["id"].as_str().unwrap()), Some(&key), &[], b"");
    assert_eq!(server.post_json("/v1/jobs", &key, &spec("SHARK", "shark", 20)).status, 201);
}

#[test]
fn catalogue_openapi_health_and_metrics() {
    let server = Server::start(ServerOpts::default());
    let shapes = server.get("/v1/shapes", None).unwrap().json();
    let first = &shapes["shapes"][0];
    assert!(first["name"].is_string(), "{shapes}");
    // Every shape's thumbnail link works, names with spaces included.
    for shape in shapes["shapes"].as_array().unwrap() {
        let thumb = server.get(shape["thumbnail"].as_str().unwrap(), None).unwrap();
        assert_eq!(thumb.status, 200, "{shape}");
        assert!(thumb.body.starts_with(b"\x89PNG"), "thumbnail is a PNG: {shape}");
    }
    let fonts = server.get("/v1/fonts", None).unwrap().json();
    let names: Vec<&str> = fonts["fonts"].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap()).collect();
    let unique: std::collections::HashSet<&&str> = names.iter().collect();
    assert_eq!(unique.len(), names.len(), "each font listed once: {names:?}");
    let doc = server.get("/v1/openapi.json", None).unwrap().json();
    for path in [
        "/v1/jobs",
        "/v1/jobs/{id}",
        "/v1/jobs/{id}/events",
        "/v1/jobs/{id}/results/{file}",
        "/v1/worker/lease",
        "/metrics",
    ] {
        assert!(doc["paths"][path].is_object(), "{path} missing from the OpenAPI document");
    }
    assert!(doc["components"]["schemas"]["ErrorCode"].is_object());
    assert_eq!(server.get("/healthz", None).unwrap().status, 200);
    assert_eq!(server.get("/readyz", None).unwrap().status, 200);
    let m = server.get("/metrics", None).unwrap().text();
    for name in [
        "mst_queue_depth{kind=\"global\"}",
        "mst_tasks_leased_total",
        "mst_tasks_completed_total",
        "mst_tasks_failed_total",
        "mst_job_duration_seconds_bucket",
    ] {
        assert!(m.contains(name), "{name} missing from /metrics:\n{m}");
    }
}

#[test]
fn a_seed_gives_other_candidates_and_is_bounded() {
    let server = Server::start(ServerOpts { embedded_workers: 2, ..ServerOpts::default() });
    let key = server.create_user("sam", "user");
    let mut s = spec("CAT", "cat", 20);
    s["seed"] = json!(100);
    let job = server.submit(&key, &s);
    let id = job["id"].as_str().unwrap();
    let done = server.wait_state(id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(done["state"], "succeeded", "{done}");
    let mut seeds: Vec<u64> =
        done["global_candidates"].as_array().unwrap().iter().map(|c| c["seed"].as_u64().unwrap()).collect();
    seeds.sort();
    assert_eq!(seeds, vec![100, 101, 102, 103]);
    let cand = server.call("GET", &format!("/v1/jobs/{id}/candidates/101.svg"), Some(&key), &[], b"");
    assert_eq!(cand.status, 200);

    s["seed"] = json!(1u64 << 41);
    let r = server.post_json("/v1/jobs", &key, &s);
    assert_eq!(r.status, 422, "{}", r.text());
    assert!(r.text().contains("'seed'"), "{}", r.text());
}
