//! The binary's command line. (Also makes `cargo test --workspace` build the
//! `mst-server` binary that the end-to-end tests in `tests/` start.)

use std::process::Command;

#[test]
fn help_lists_the_flags() {
    let out = Command::new(env!("CARGO_BIN_EXE_mst-server")).arg("--help").output().expect("run mst-server");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in ["--bind", "--data", "--embedded-workers", "--lease-ttl-ms", "--max-inflight"] {
        assert!(text.contains(flag), "{flag} missing from --help:\n{text}");
    }
}

#[test]
fn a_bad_flag_is_an_error_not_a_panic() {
    let out = Command::new(env!("CARGO_BIN_EXE_mst-server")).arg("--bind").arg("nowhere").output().expect("run");
    assert_eq!(out.status.code(), Some(2), "clap usage error");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}

#[test]
fn an_unusable_data_dir_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_mst-server"))
        .args(["--bind", "127.0.0.1:0", "--data", "/proc/mst-cannot-be-here"])
        .output()
        .expect("run");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("Error"), "{err}");
}
