//! The scheduler's two-level flow over the worker protocol, driven by hand: K global
//! tasks → culling by score → N local tasks → results ranked by score; and fairness
//! (round-robin across users, local work before new global work).
//!
//! This test plays the worker, completing with a small real candidate.

use mst_proto::PROTOCOL_VERSION;
use mst_tests::{Server, ServerOpts, multipart};
use serde_json::{Value, json};

fn lease(server: &Server, key: &str, kinds: &[&str]) -> Option<Value> {
    let req =
        json!({ "worker": "hand", "protocol": PROTOCOL_VERSION, "capabilities": { "kinds": kinds }, "wait_ms": 0 });
    let r = server.post_json("/v1/worker/lease", key, &req);
    assert_eq!(r.status, 200, "{}", r.text());
    let t = r.json()["task"].clone();
    (!t.is_null()).then_some(t)
}

fn complete(server: &Server, key: &str, t: &Value, hull: f64, score: f64) {
    complete_with(server, key, t, json!({ "hull_iou": hull, "score": score }));
}

/// Completes task `t` with a square candidate and `summary` (its seed filled in).
fn complete_with(server: &Server, key: &str, t: &Value, mut summary: Value) {
    let seed = t["payload"]["seed"].clone();
    let mut candidate = mst_tests::square_candidate(10.0);
    candidate["seed"] = seed.clone();
    summary["seed"] = seed;
    let body = json!({ "lease_id": t["lease_id"], "candidate": candidate, "summary": summary });
    let r = server.post_json(&format!("/v1/worker/tasks/{}/complete", t["task_id"].as_str().unwrap()), key, &body);
    assert_eq!(r.status, 200, "{}", r.text());
}

#[test]
fn global_then_cull_then_local_then_ranked_results() {
    let server = Server::start(ServerOpts::default());
    let w = server.create_user("w", "worker");
    let alice = server.create_user("alice", "user");
    let id =
        server
            .submit(&alice, &json!({ "word": "SHARK", "shape": "shark", "candidates": 4, "top": 2, "iterations": 10 }))
            ["id"]
            .as_str()
            .unwrap()
            .to_string();
    // Global scores by seed: 0.1, 0.9, 0.5, 0.7 → culling keeps seeds 1 and 3. Hull IoU
    // runs the other way, so a cull by hull IoU would keep seeds 0 and 2.
    let score = [0.1, 0.9, 0.5, 0.7];
    for _ in 0..4 {
        let t = lease(&server, &w, &["global", "local"]).expect("a global task");
        assert_eq!(t["kind"], "global");
        let seed = t["payload"]["seed"].as_u64().unwrap() as usize;
        complete(&server, &w, &t, 1.0 - score[seed], score[seed]);
    }
    let v = server.job(&id, &alice);
    assert_eq!(v["state"], "local", "{v}");
    assert_eq!(v["progress"]["local"]["total"], 2);
    // Local tasks carry the culled candidates; the refined scores reverse the order.
    let mut seeds = vec![];
    for _ in 0..2 {
        let t = lease(&server, &w, &["global", "local"]).expect("a local task");
        assert_eq!(t["kind"], "local");
        let seed = t["payload"]["seed"].as_u64().unwrap();
        assert_eq!(t["payload"]["candidate"]["seed"], seed, "the global candidate travels with the task");
        seeds.push(seed);
        complete(&server, &w, &t, 0.5, if seed == 1 { 0.2 } else { 0.8 });
    }
    seeds.sort();
    assert_eq!(seeds, vec![1, 3], "the top 2 by score were refined");
    let v = server.job(&id, &alice);
    assert_eq!(v["state"], "succeeded", "{v}");
    assert_eq!(v["local"], "done");
    let r = v["results"].as_array().unwrap();
    assert_eq!((r[0]["seed"].as_u64(), r[0]["level"].as_str()), (Some(3), Some("local")), "ranked by final score: {v}");
    assert_eq!(r[1]["seed"], 1);
    assert!(lease(&server, &w, &["global", "local"]).is_none());
    for t in server.tasks(&id) {
        assert_eq!(t["completions"], 1, "{t}");
    }
}

#[test]
fn leasing_is_fair_across_users_and_finishes_started_jobs_first() {
    let server = Server::start(ServerOpts::default());
    let w = server.create_user("w", "worker");
    let alice = server.create_user("alice", "user");
    let bob = server.create_user("bob", "user");
    // Alice floods the queue first; Bob's one job must not wait behind all of it.
    let spec = json!({ "word": "SHARK", "shape": "shark", "candidates": 2, "top": 1, "iterations": 10 });
    let alice_jobs: Vec<String> =
        (0..5).map(|_| server.submit(&alice, &spec)["id"].as_str().unwrap().to_string()).collect();
    let bob_job = server.submit(&bob, &spec)["id"].as_str().unwrap().to_string();
    let mut owners = vec![];
    let mut held = vec![];
    for _ in 0..4 {
        let t = lease(&server, &w, &["global", "local"]).unwrap();
        owners.push(if t["job_id"] == *bob_job { "bob" } else { "alice" });
        held.push(t);
    }
    assert_eq!(owners.iter().filter(|o| **o == "bob").count(), 2, "round-robin between users: {owners:?}");
    // Finish alice's first job's global tasks → its local task is queued, and it is
    // leased before any of alice's new global work.
    for t in held.iter().filter(|t| t["job_id"] == *alice_jobs[0]) {
        complete(&server, &w, t, 0.5, 0.5);
    }
    let t = lease(&server, &w, &["global", "local"]).unwrap();
    assert_eq!(
        (t["kind"].as_str(), t["job_id"].as_str()),
        (Some("local"), Some(alice_jobs[0].as_str())),
        "local first: {t}"
    );
}

#[test]
fn local_work_waits_for_gpu_workers_when_there_are_any() {
    let server = Server::start(ServerOpts::default());
    let w = server.create_user("w", "worker");
    let alice = server.create_user("alice", "user");
    let id =
        server
            .submit(&alice, &json!({ "word": "SHARK", "shape": "shark", "candidates": 1, "top": 1, "iterations": 10 }))
            ["id"]
            .as_str()
            .unwrap()
            .to_string();
    let t = lease(&server, &w, &["global", "local"]).unwrap();
    complete(&server, &w, &t, 0.5, 0.5);
    assert_eq!(server.job(&id, &alice)["state"], "local");
    // A GPU worker announces itself (and finds nothing else to do)...
    let gpu = json!({ "worker": "gpu", "protocol": PROTOCOL_VERSION, "capabilities": { "kinds": ["global"], "gpu": true }, "wait_ms": 0 });
    assert!(server.post_json("/v1/worker/lease", &w, &gpu).json()["task"].is_null());
    // ...so a CPU worker is not given the local task,
    assert!(lease(&server, &w, &["global", "local"]).is_none(), "local work is kept for the GPU pool");
    // and a GPU worker that takes local work is.
    let gpu = json!({ "worker": "gpu", "protocol": PROTOCOL_VERSION, "capabilities": { "kinds": ["local"], "gpu": true }, "wait_ms": 0 });
    let t = server.post_json("/v1/worker/lease", &w, &gpu).json()["task"].clone();
    assert_eq!(t["kind"], "local");
}

/// A worker's account of a mask in several pieces (`summary.pieces`, issue 12) is stored
/// and shown in the job view, with each candidate and result; absent, it stays absent.
#[test]
fn the_pieces_a_candidate_used_show_in_the_job_view() {
    let server = Server::start(ServerOpts::default());
    let w = server.create_user("w", "worker");
    let alice = server.create_user("alice", "user");
    let spec = json!({ "word": "HI", "shape": "shark", "candidates": 2, "top": 1, "iterations": 10, "refine": false });
    let id = server.submit(&alice, &spec)["id"].as_str().unwrap().to_string();
    for k in 0..2 {
        let t = lease(&server, &w, &["global"]).expect("a global task");
        let mut summary = json!({ "hull_iou": 0.5, "score": 0.5 + k as f64 });
        if k == 1 {
            summary["pieces"] = json!({ "used": 2, "left_out": 1, "dropped_specks": 0 });
        }
        complete_with(&server, &w, &t, summary);
    }
    let v = server.job(&id, &alice);
    assert_eq!(v["state"], "succeeded", "{v}");
    let best = &v["results"][0];
    assert_eq!(best["pieces"], json!({ "used": 2, "left_out": 1, "dropped_specks": 0 }), "{v}");
    let plain: Vec<&Value> =
        v["global_candidates"].as_array().unwrap().iter().filter(|c| c["pieces"].is_null()).collect();
    assert_eq!(plain.len(), 1, "the one-piece candidate says nothing of pieces: {v}");
}

/// The legibility a worker read (`summary.legibility`), its most stretched glyph
/// (`summary.widest`) and its most leaning one (`summary.lean`) are stored and shown
/// with each candidate and result, so a client sees why a score falls below its hull
/// IoU; a script no recognizer reads reports no legibility, and none is shown.
#[test]
fn the_legibility_a_worker_read_shows_with_its_result() {
    let server = Server::start(ServerOpts::default());
    let w = server.create_user("w", "worker");
    let alice = server.create_user("alice", "user");
    let spec = json!({ "word": "HI", "shape": "shark", "candidates": 2, "top": 2, "iterations": 10, "refine": false });
    let id = server.submit(&alice, &spec)["id"].as_str().unwrap().to_string();
    for k in 0..2 {
        let t = lease(&server, &w, &["global"]).expect("a global task");
        let mut summary = json!({ "hull_iou": 0.8, "score": 0.6 + k as f64 });
        if k == 0 {
            summary["legibility"] = json!(0.7);
            summary["widest"] = json!(2.5);
            summary["lean"] = json!(21.0);
        }
        complete_with(&server, &w, &t, summary);
    }
    let v = server.job(&id, &alice);
    assert_eq!(v["state"], "succeeded", "{v}");
    let results = v["results"].as_array().unwrap();
    assert!(results[0]["legibility"].is_null(), "the best (score 1.6) was read by no one: {v}");
    assert!((results[1]["legibility"].as_f64().unwrap() - 0.7).abs() < 1e-6, "{v}");
    assert!(results[0]["widest"].is_null(), "{v}");
    assert!((results[1]["widest"].as_f64().unwrap() - 2.5).abs() < 1e-6, "{v}");
    assert!(results[0]["lean"].is_null(), "{v}");
    assert!((results[1]["lean"].as_f64().unwrap() - 21.0).abs() < 1e-6, "{v}");
    let stretched: Vec<&Value> =
        v["global_candidates"].as_array().unwrap().iter().filter(|c| !c["widest"].is_null()).collect();
    assert_eq!(stretched.len(), 1, "one candidate carries its glyphs' stretch: {v}");
    let read: Vec<&Value> =
        v["global_candidates"].as_array().unwrap().iter().filter(|c| !c["legibility"].is_null()).collect();
    assert_eq!(read.len(), 1, "one candidate carries its legibility: {v}");
}

/// An upload with specks: the server drops them when it binarises the upload at submit,
/// and the task tells the worker how many (its stored canvases hold only what was kept).
#[test]
fn the_specks_dropped_at_submit_travel_with_the_task() {
    let server = Server::start(ServerOpts::default());
    let w = server.create_user("w", "worker");
    let alice = server.create_user("alice", "user");
    // Two discs and two one-pixel-square specks, black on white.
    let img = image::GrayImage::from_fn(300, 150, |x, y| {
        let disc = |cx: f32| (x as f32 - cx).powi(2) + (y as f32 - 75.0).powi(2) < 50.0f32.powi(2);
        let speck = (x, y) == (5, 5) || (x, y) == (290, 140);
        image::Luma([if disc(70.0) || disc(230.0) || speck { 0 } else { 255 }])
    });
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png).unwrap();
    let spec = json!({ "word": "HI", "candidates": 1, "top": 1, "iterations": 10, "refine": false }).to_string();
    let (ct, body) = multipart(&[
        ("spec", None, "application/json", spec.as_bytes()),
        ("mask", Some("discs.png"), "image/png", png.get_ref()),
    ]);
    let r = server.call("POST", "/v1/jobs", Some(&alice), &[("Content-Type", &ct)], &body);
    assert!(r.status == 201 || r.status == 202 || r.status == 200, "{} {}", r.status, r.text());
    let t = lease(&server, &w, &["global"]).expect("a global task");
    assert_eq!(t["payload"]["mask"]["type"], "stored", "{t}");
    assert_eq!(t["payload"]["mask"]["dropped_specks"], 2, "{t}");
}
