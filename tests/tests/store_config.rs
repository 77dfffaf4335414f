//! `--database`: a bad URL, an unreachable database and a database migrated by a newer
//! build each stop the server at start with a sentence naming the problem (and never
//! the password), and change nothing.

use std::process::Command;
use std::time::{Duration, Instant};

use mst_tests::postgres::Postgres;
use mst_tests::procs::bin;

/// Runs `mst-server` with `args`; its exit status and what it wrote to stderr.
fn start_fails(args: &[&str]) -> String {
    let data = std::env::temp_dir().join(format!("mst-store-config-{}", std::process::id()));
    let t = Instant::now();
    let out = Command::new(bin("mst-server"))
        .args(["--bind", "127.0.0.1:0", "--data"])
        .arg(&data)
        .args(args)
        .output()
        .expect("run mst-server");
    assert!(t.elapsed() < Duration::from_secs(30), "gave up within the connect timeout");
    assert!(!out.status.success(), "{args:?} must not start");
    let _ = std::fs::remove_dir_all(&data);
    String::from_utf8_lossy(&out.stderr).to_string()
}

#[test]
fn bad_urls_are_refused_with_a_sentence() {
    for (url, says) in [
        ("mysql://db/mst", "--database must start with sqlite:// or postgres://"),
        ("sqlite://", "needs a file path"),
        ("postgres://mst@db/mst?max_connections=many", "max_connections must be 1 to 1000"),
        ("postgres://mst@db/mst?sslmode=sometimes", "--database"),
    ] {
        let err = start_fails(&["--database", url]);
        assert!(err.contains(says), "{url}: {err}");
    }
}

#[test]
fn an_unreachable_database_is_named_without_its_password() {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let url = format!("postgres://mst:hunter2secret@127.0.0.1:{port}/mst");
    let err = start_fails(&["--database", &url]);
    assert!(err.contains(&format!("cannot reach the database at postgres://mst:***@127.0.0.1:{port}/mst")), "{err}");
    assert!(!err.contains("hunter2secret"), "the password is never printed: {err}");
}

#[test]
fn a_database_migrated_by_a_newer_build_is_refused() {
    let pg = Postgres::start();
    let db = pg.new_database();
    // A server migrates it, then a newer build (simulated: one more applied migration).
    let server = mst_tests::Server::start(mst_tests::ServerOpts { database: Some(db.clone()), ..Default::default() });
    drop(server);
    pg.psql(
        &db,
        "INSERT INTO _sqlx_migrations (version, description, success, checksum, execution_time) \
         VALUES (9999, 'from a newer build', true, '\\x00'::bytea, 0)",
    );
    let before = pg.psql(&db, "SELECT COUNT(*) FROM users");
    let err = start_fails(&["--database", &db]);
    assert!(err.contains("was migrated by a newer mst-server (it has schema version 9999"), "{err}");
    assert_eq!(pg.psql(&db, "SELECT COUNT(*) FROM users"), before, "nothing written");
}
