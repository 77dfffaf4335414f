//! The OpenAPI document against the live server (issue 13, item 6): schemathesis
//! (PyPI, pinned in deploy/schemathesis.sh) generates requests from
//! `/v1/openapi.json` — valid ones and invalid ones, each operation a bounded number of
//! times — and runs every check it has (server errors, status codes and content types
//! as documented, response schemas and headers, valid data accepted, invalid data
//! rejected, auth not ignored, …) plus ours in `tests/schemathesis/hooks.py`: a
//! schema-valid request is refused with 422 only with a code the operation documents.
//!
//! The server runs with no workers (jobs stay queued: nothing long-running), an in-flight
//! cap high enough that submissions are not all 429, and lease long polls cut to 50 ms.
//! schemathesis runs one worker: with two, Hypothesis hit an internal race ("AST
//! constructor recursion depth mismatch", a run error, not a server failure) in one run of
//! four here; with one, none of the runs since failed, in the same ~20 s.

use std::path::{Path, PathBuf};
use std::process::Command;

use mst_tests::{Server, ServerOpts};

/// Examples per operation and phase: enough to reach every operation's statuses, few
/// enough to keep the run to seconds.
const EXAMPLES: &str = "30";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The `st` executable: `MST_SCHEMATHESIS`, else whatever deploy/schemathesis.sh
/// installs (idempotent: a second call only checks).
fn schemathesis() -> PathBuf {
    if let Some(p) = std::env::var_os("MST_SCHEMATHESIS") {
        return PathBuf::from(p);
    }
    let out =
        Command::new("bash").arg(repo().join("deploy/schemathesis.sh")).output().expect("run deploy/schemathesis.sh");
    assert!(out.status.success(), "deploy/schemathesis.sh failed:\n{}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim().lines().last().expect("it prints the path"))
}

#[test]
fn the_live_server_keeps_to_its_openapi_document() {
    let st = schemathesis();
    let server = Server::start(ServerOpts {
        max_inflight: 1_000_000,
        extra: vec!["--max-lease-wait-ms".into(), "50".into()],
        ..ServerOpts::default()
    });
    let dir = repo().join("tests/schemathesis");
    // Hypothesis keeps its example database in the working directory: a fresh one each run.
    let work = server.data.join("schemathesis");
    std::fs::create_dir_all(&work).unwrap();
    let hook_log = work.join("refusals.log");
    let t = std::time::Instant::now();
    let out = Command::new(&st)
        .args(["--config-file".as_ref(), dir.join("schemathesis.toml").as_os_str()])
        .arg("run")
        .arg(format!("{}/v1/openapi.json", server.url()))
        .args(["--header", &format!("Authorization: Bearer {}", server.admin_key)])
        .args(["--max-examples", EXAMPLES, "--seed", "13", "--workers", "1"])
        .args(["--phases", "examples,coverage,fuzzing"])
        .args(["--request-timeout", "10", "--no-color", "--generation-database", "none"])
        .env("SCHEMATHESIS_HOOKS", "hooks")
        .env("MST_HOOK_LOG", &hook_log)
        .env("MST_URL", server.url())
        .env("MST_KEY", &server.admin_key)
        .env("PYTHONPATH", &dir)
        .current_dir(&work)
        .output()
        .expect("run schemathesis");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("schemathesis ran in {:.1} s", t.elapsed().as_secs_f64());
    assert!(
        out.status.success(),
        "schemathesis found failures:\n{stdout}\n{stderr}\n--- server log ---\n{}",
        server.log_tail()
    );
    // Our check ran and met refusals (a hook that failed to register would pass silently):
    // schema-valid submissions refused for a word no font covers, an upload that is not
    // an image, top above candidates, each with its documented code.
    let seen = std::fs::read_to_string(&hook_log).unwrap_or_default();
    assert!(seen.lines().any(|l| l.starts_with("ok POST /v1/jobs ")), "no refusal was checked:\n{seen}\n{stdout}");
    assert!(!seen.lines().any(|l| l.starts_with("refused")), "{seen}");
    assert!(stdout.contains("24 selected / 24 total"), "every operation is in the run:\n{stdout}");
}
