//! Several server replicas on one PostgreSQL: the deployment of issue 14. Jobs are
//! submitted to both replicas, workers lease from both, one replica is killed with -9
//! mid-run and restarted, and still every job succeeds with every task completed exactly
//! once; a client on one replica sees what was reported to the other.
//!
//! Runs on `MST_TEST_POSTGRES` when set (`deploy/with-postgres.sh`), otherwise on a
//! throwaway cluster of its own.

use std::collections::HashMap;

use mst_tests::postgres::Postgres;
use mst_tests::{Server, ServerOpts, Worker, wait_for};
use serde_json::{Value, json};

const ADMIN_KEY: &str = "replica-test-admin-key-0123456789abcdef";

fn replica(db: &str) -> Server {
    Server::start(ServerOpts {
        lease_ttl_ms: 2_000,
        database: Some(db.to_string()),
        env: vec![("MST_ADMIN_KEY".into(), ADMIN_KEY.into())],
        ..ServerOpts::default()
    })
}

fn spec(word: &str, shape: &str, seed: u64) -> Value {
    json!({ "word": word, "shape": shape, "candidates": 2, "top": 1, "iterations": 150, "seed": seed })
}

#[test]
fn two_replicas_three_workers_one_killed_every_job_once() {
    let pg = Postgres::start();
    let db = pg.new_database();
    let a = replica(&db);
    let mut b = replica(&db);
    // Users made on one replica are users on both.
    let wkey = a.create_user("w", "worker");
    let keys: Vec<String> = ["alice", "bob", "carol"].iter().map(|u| b.create_user(u, "user")).collect();
    let _w1 = Worker::start(&a, &wkey, 1, "w1");
    let _w2 = Worker::start(&b, &wkey, 1, "w2");
    let _w3 = Worker::start(&a, &wkey, 1, "w3");

    let words = [("SHARK", "shark"), ("CAT", "cat"), ("BIRD", "bird"), ("HORSE", "horse")];
    let mut jobs: Vec<(String, usize)> = Vec::new(); // (job id, user index)
    for i in 0..20 {
        let user = i % 3;
        let (word, shape) = words[i % words.len()];
        let to = if i % 2 == 0 { &a } else { &b };
        let id = to.submit(&keys[user], &spec(word, shape, i as u64 * 7))["id"].as_str().unwrap().to_string();
        jobs.push((id, user));
        if i == 9 {
            // Mid-run: replica B dies without a chance to clean up, and comes back.
            wait_for(60.0, "some work to be leased", || {
                let v = a.job(&jobs[0].0, &keys[jobs[0].1]);
                (v["state"] != "queued").then_some(())
            });
            b.kill9();
            std::thread::sleep(std::time::Duration::from_millis(500));
            b.restart();
        }
    }

    for (i, (id, user)) in jobs.iter().enumerate() {
        let on = if i % 2 == 0 { &b } else { &a }; // read each job on the other replica
        let v = on.wait_state(id, &keys[*user], &["succeeded", "failed", "cancelled"], 300.0);
        assert_eq!(v["state"], "succeeded", "job {i}: {v}\nA:\n{}\nB:\n{}", a.log_tail(), b.log_tail());
        let tasks = a.tasks(id);
        let completions: i64 = tasks.iter().map(|t| t["completions"].as_i64().unwrap()).sum();
        assert!(tasks.iter().all(|t| t["state"] == "done"), "job {i}: {tasks:?}");
        assert_eq!(completions, tasks.len() as i64, "job {i}: every task completed exactly once: {tasks:?}");
        assert_eq!(tasks.len(), 3, "2 global tasks and 1 local task");
    }

    // Per-user isolation, on both replicas: each user lists exactly their own jobs and
    // gets 404 for everyone else's.
    let mut own: HashMap<usize, Vec<&str>> = HashMap::new();
    for (id, user) in &jobs {
        own.entry(*user).or_default().push(id);
    }
    for server in [&a, &b] {
        for (u, key) in keys.iter().enumerate() {
            let listed = server.call("GET", "/v1/jobs?limit=100", Some(key), &[], b"").json();
            let mut ids: Vec<&str> =
                listed["jobs"].as_array().unwrap().iter().map(|j| j["id"].as_str().unwrap()).collect();
            ids.sort_unstable();
            let mut want = own[&u].clone();
            want.sort_unstable();
            assert_eq!(ids, want, "user {u} lists their jobs");
            for (id, owner) in &jobs {
                if *owner != u {
                    let r = server.call("GET", &format!("/v1/jobs/{id}"), Some(key), &[], b"");
                    assert_eq!(r.status, 404, "user {u} reads another's job");
                }
            }
        }
    }

    // A download from either replica, of a job computed through the other.
    let (id, user) = &jobs[1];
    for server in [&a, &b] {
        let svg = server.call("GET", &format!("/v1/jobs/{id}/results/1.svg"), Some(&keys[*user]), &[], b"");
        assert_eq!(svg.status, 200, "{}", svg.text());
        assert!(svg.text().contains("<svg"));
    }

    // The counters are the cluster's: both replicas report every job (the killed
    // replica's last second of counts may be lost, not more).
    for server in [&a, &b] {
        let m = server.get("/metrics", None).unwrap().text();
        let line = m.lines().find(|l| l.starts_with("mst_jobs_submitted_total ")).unwrap();
        let n: i64 = line.split(' ').nth(1).unwrap().parse().unwrap();
        assert!(n >= 10, "{line}");
        assert!(m.contains("mst_workers{pool=\"cpu\"} 3"), "three CPU workers seen:\n{m}");
    }

    // Every user's in-flight count went back to zero, once per job.
    let inflight = pg.psql(&db, "SELECT COALESCE(SUM(inflight), 0) FROM users");
    assert_eq!(inflight, "0");
}

/// A client following a job's events on replica B sees the work reported to replica A
/// (the only replica with workers), live, and a reconnect with `Last-Event-ID` resumes
/// exactly; a worker long-polling B wakes for a job submitted to A.
#[test]
fn events_and_wakeups_cross_replicas() {
    let pg = Postgres::start();
    let db = pg.new_database();
    let a = replica(&db);
    let b = replica(&db);
    let wkey = a.create_user("w", "worker");
    let key = a.create_user("alice", "user");
    let id = a.submit(&key, &spec("SHARK", "shark", 3))["id"].as_str().unwrap().to_string();
    let follow = {
        let (addr, id, key) = (b.addr, id.clone(), key.clone());
        std::thread::spawn(move || {
            let req = mst_tests::http::request("GET", &format!("/v1/jobs/{id}/events"), Some(&key), &[], b"");
            mst_tests::http::raw(addr, &req, std::time::Duration::from_secs(120)).expect("event stream").text()
        })
    };
    std::thread::sleep(std::time::Duration::from_millis(300));
    let _w = Worker::start(&a, &wkey, 1, "wa");
    let events = follow.join().unwrap();
    for needle in ["event: candidate", "event: result", "\"state\":\"succeeded\""] {
        assert!(events.contains(needle), "{needle} missing from B's stream:\n{events}");
    }
    // Resume after the second stored event: exactly the rest, in order.
    let ids: Vec<i64> = events.lines().filter_map(|l| l.strip_prefix("id: ")).map(|s| s.parse().unwrap()).collect();
    assert!(ids.len() >= 5 && ids.windows(2).all(|w| w[1] == w[0] + 1), "{ids:?}");
    let rest = b.call("GET", &format!("/v1/jobs/{id}/events"), Some(&key), &[("Last-Event-ID", "2")], b"").text();
    let resumed: Vec<i64> = rest.lines().filter_map(|l| l.strip_prefix("id: ")).map(|s| s.parse().unwrap()).collect();
    assert_eq!(resumed, ids[2..].to_vec());

    // A worker waiting on B is woken by a job submitted to A (NOTIFY), well before its
    // long poll (20 s) or its 5 s re-check would find it: three times in a row, which a
    // re-check alone would manage by chance about once in thirty.
    let _wb = Worker::start(&b, &wkey, 1, "wb");
    drop(_w);
    for round in 0..3 {
        std::thread::sleep(std::time::Duration::from_secs(2)); // wb is long-polling B
        let started = std::time::Instant::now();
        let id = a.submit(&key, &spec("CAT", "cat", 5 + round))["id"].as_str().unwrap().to_string();
        wait_for(30.0, "wb to lease the new job", || {
            a.tasks(&id).iter().any(|t| t["worker"].as_str().is_some_and(|w| w.starts_with("wb"))).then_some(())
        });
        let waited = started.elapsed();
        assert!(waited < std::time::Duration::from_millis(1_500), "round {round}: woken after {waited:?}");
        a.wait_state(&id, &key, &["succeeded", "failed"], 60.0);
    }
}

/// The database goes away mid-job and comes back: meanwhile `/readyz` says not ready and
/// requests get 503 `unavailable` (not 500), nothing is lost, and the job then finishes
/// with every task completed once.
#[test]
fn database_away_and_back() {
    let pg = Postgres::own();
    let db = pg.new_database();
    let server = replica(&db);
    let wkey = server.create_user("w", "worker");
    let key = server.create_user("alice", "user");
    let id = server.submit(&key, &spec("SHARK", "shark", 11))["id"].as_str().unwrap().to_string();
    let _w = Worker::start(&server, &wkey, 1, "w");
    wait_for(60.0, "the job to start", || (server.job(&id, &key)["state"] != "queued").then_some(()));
    pg.pause();
    let ready = server.get("/readyz", None).unwrap();
    assert_eq!(ready.status, 503, "{}", ready.text());
    let r = server.call("GET", &format!("/v1/jobs/{id}"), Some(&key), &[], b"");
    assert_eq!((r.status, r.code()), (503, "unavailable".to_string()), "{}", r.text());
    assert_eq!(r.header("retry-after"), Some("1"));
    std::thread::sleep(std::time::Duration::from_secs(2));
    pg.resume();
    wait_for(30.0, "/readyz to be ready again", || {
        (server.get("/readyz", None).map(|r| r.status) == Some(200)).then_some(())
    });
    let v = server.wait_state(&id, &key, &["succeeded", "failed"], 120.0);
    assert_eq!(v["state"], "succeeded", "{v}\n{}", server.log_tail());
    let tasks = server.tasks(&id);
    assert!(tasks.iter().all(|t| t["completions"] == 1), "{tasks:?}");
}

/// The in-flight cap and idempotency hold across replicas: submissions racing on two
/// replicas for one user never exceed the cap, and one Idempotency-Key sent to both at
/// once makes one job.
#[test]
fn cap_and_idempotency_hold_across_replicas() {
    let pg = Postgres::start();
    let db = pg.new_database();
    let start = || {
        Server::start(ServerOpts {
            max_inflight: 5,
            database: Some(db.clone()),
            env: vec![("MST_ADMIN_KEY".into(), ADMIN_KEY.into())],
            ..ServerOpts::default()
        })
    };
    let (a, b) = (start(), start());
    let key = a.create_user("alice", "user");
    let body = spec("CAT", "cat", 1).to_string();
    let statuses: Vec<u16> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..16)
            .map(|i| {
                let (server, body, key) = (if i % 2 == 0 { &a } else { &b }, &body, &key);
                s.spawn(move || {
                    server
                        .call("POST", "/v1/jobs", Some(key), &[("Content-Type", "application/json")], body.as_bytes())
                        .status
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(statuses.iter().filter(|s| **s == 201).count(), 5, "exactly the cap accepted: {statuses:?}");
    assert!(statuses.iter().all(|s| *s == 201 || *s == 429), "{statuses:?}");
    assert_eq!(pg.psql(&db, "SELECT inflight FROM users WHERE name = 'alice'"), "5");
    assert_eq!(pg.psql(&db, "SELECT COUNT(*) FROM jobs"), "5");

    let bob = b.create_user("bob", "user");
    let ids: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|i| {
                let (server, body, bob) = (if i % 2 == 0 { &a } else { &b }, &body, &bob);
                s.spawn(move || {
                    let h = [("Content-Type", "application/json"), ("Idempotency-Key", "order-7")];
                    let r = server.call("POST", "/v1/jobs", Some(bob), &h, body.as_bytes());
                    assert!(r.status == 201 || r.status == 200, "{} {}", r.status, r.text());
                    r.json()["id"].as_str().unwrap().to_string()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(ids.windows(2).all(|w| w[0] == w[1]), "one job for one key: {ids:?}");
    assert_eq!(pg.psql(&db, "SELECT COUNT(*) FROM jobs WHERE idem_key = 'order-7'"), "1");
    assert_eq!(pg.psql(&db, "SELECT inflight FROM users WHERE name = 'bob'"), "1");
}
