//! What a worker says when a task cannot end well: a result the server refuses is
//! reported as the task's failure with the server's reason (not left to its lease
//! expiring three times), and an input that cannot run where it landed fails the job
//! at once with the client-error code, not `internal`. A worker the server will not
//! lease to at all (a wrong key or role, another protocol) exits and says why.

use mst_tests::{Server, ServerOpts, Worker};
use serde_json::json;

/// The server refuses results larger than 4 KiB (every real candidate is): the worker
/// must report that refusal, and the job fails after one try of each task, saying why.
#[test]
fn a_refused_result_fails_the_task_with_the_servers_reason() {
    let server = Server::start(ServerOpts {
        embedded_workers: 1,
        lease_ttl_ms: 30_000,
        extra: ["--max-json", "4096", "--max-upload", "4096"].map(String::from).to_vec(),
        ..ServerOpts::default()
    });
    let alice = server.create_user("alice", "user");
    let spec = json!({ "word": "FISH", "shape": "fish", "candidates": 2, "top": 1, "iterations": 20, "refine": false });
    let id = server.submit(&alice, &spec)["id"].as_str().unwrap().to_string();
    // A 30 s lease: before, the job could only fail after 3 × 30 s of silence.
    let job = server.wait_state(&id, &alice, &["failed", "succeeded"], 25.0);
    assert_eq!(job["state"], "failed", "{job}");
    let message = job["error"]["message"].as_str().unwrap_or_default();
    assert!(message.contains("refused") && message.contains("4096-byte limit"), "the server's reason: {message}");
    for t in server.tasks(&id) {
        assert_eq!(t["attempts"], 1, "a refusal is not retried: {t}");
        assert_eq!(t["state"], "failed", "{t}");
    }
}

/// A font only the server has: the job is valid at the door, but the worker cannot
/// load the font, so no task of the job can run anywhere. The job fails at the first
/// failure with `unknown_font`, and its other tasks are revoked, not tried.
#[test]
fn an_input_the_worker_cannot_run_fails_the_job_at_once_with_its_code() {
    let fonts = std::env::temp_dir().join(format!("mst-server-only-fonts-{}", std::process::id()));
    std::fs::create_dir_all(&fonts).unwrap();
    std::fs::write(fonts.join("server-only.otf"), renamed_font()).unwrap();
    let server = Server::start(ServerOpts {
        env: vec![("MST_FONT_DIRS".into(), fonts.display().to_string())],
        lease_ttl_ms: 30_000,
        ..ServerOpts::default()
    });
    let alice = server.create_user("alice", "user");
    let worker_key = server.create_user("w", "worker");
    let spec = json!({ "word": "FISH", "shape": "fish", "font": FONT, "candidates": 4, "top": 1, "iterations": 20 });
    let id = server.submit(&alice, &spec)["id"].as_str().unwrap().to_string();
    let _worker = Worker::start(&server, &worker_key, 1, "no-fonts");
    let job = server.wait_state(&id, &alice, &["failed", "succeeded"], 30.0);
    let _ = std::fs::remove_dir_all(&fonts);
    assert_eq!(job["state"], "failed", "{job}");
    assert_eq!(job["error"]["code"], "unknown_font", "a client-error code, not internal: {job}");
    let message = job["error"]["message"].as_str().unwrap_or_default();
    assert!(message.contains(FONT), "{message}");
    let tasks = server.tasks(&id);
    let tried: Vec<_> = tasks.iter().filter(|t| t["attempts"].as_i64() > Some(0)).collect();
    assert_eq!(tried.len(), 1, "one try was enough to know: {tasks:?}");
    assert!(tasks.iter().all(|t| t["state"] == "failed" || t["state"] == "cancelled"), "{tasks:?}");
}

/// The font's PostScript name as renamed below (as long as the original).
const FONT: &str = "ServerOnlySpartan-X";

/// League Spartan under another name: an installed font the engine's embedded copy
/// does not stand in for (names in the `name` table are ASCII or UTF-16BE).
/// A key without the worker role: every lease is refused (403), and no retry can mend
/// that, so the worker exits non-zero naming the refusal instead of polling forever.
#[test]
fn a_worker_the_server_refuses_to_lease_to_exits_and_says_why() {
    let server = Server::start(ServerOpts { embedded_workers: 0, ..ServerOpts::default() });
    let alice = server.create_user("alice", "user");
    let mut worker = Worker::start(&server, &alice, 2, "refused");
    let status = worker.exited_within(20.0).expect("the refused worker must exit on its own");
    assert!(!status.success(), "a refused worker exits non-zero: {status}");
    let log = std::fs::read_to_string(server.data.join("worker-refused.log")).unwrap();
    assert!(log.contains("refused to lease") && log.contains("403"), "the log says why: {log}");
}

fn renamed_font() -> Vec<u8> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worker/assets/fonts/LeagueSpartan-Black.otf");
    let mut bytes = std::fs::read(path).expect("the embedded font's source file");
    let (from, to) = ("LeagueSpartan-Black", FONT);
    assert_eq!(from.len(), to.len());
    let utf16 = |s: &str| s.encode_utf16().flat_map(u16::to_be_bytes).collect::<Vec<u8>>();
    let mut replaced = 0;
    for (a, b) in [(from.as_bytes().to_vec(), to.as_bytes().to_vec()), (utf16(from), utf16(to))] {
        let mut i = 0;
        while i + a.len() <= bytes.len() {
            if bytes[i..i + a.len()] == a[..] {
                bytes[i..i + a.len()].copy_from_slice(&b);
                replaced += 1;
            }
            i += 1;
        }
    }
    assert!(replaced > 0, "the font names itself");
    bytes
}
