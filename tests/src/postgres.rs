//! A real PostgreSQL for the tests: `MST_TEST_POSTGRES` (a server URL without a
//! database name, e.g. `postgres://mst@127.0.0.1:5433`, as `deploy/with-postgres.sh`
//! sets it) or, without it, a throwaway cluster this process starts itself (`initdb`
//! and `pg_ctl` of Debian's `postgresql` in a temporary folder, on a free port, as the
//! unprivileged `postgres` user when run as root) and stops when dropped.
//!
//! Every server a test starts gets a database of its own ([`Postgres::new_database`]).
//! With `MST_TEST_BACKEND=postgres`, [`crate::Server::start`] does that by itself, so
//! the same suites run on both backends.

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};

pub struct Postgres {
    /// `postgres://USER@HOST:PORT`, no database.
    pub base: String,
    owned: Option<Cluster>,
}

struct Cluster {
    bin: PathBuf,
    dir: PathBuf,
    as_user: Option<&'static str>,
    port: u16,
}

/// Whether the suites should run their servers on PostgreSQL.
pub fn backend_is_postgres() -> bool {
    std::env::var("MST_TEST_BACKEND").is_ok_and(|b| b == "postgres")
}

/// The newest installed server binaries (`/usr/lib/postgresql/N/bin`).
fn server_bin() -> PathBuf {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path().join("bin")).filter(|p| p.join("initdb").exists()).collect())
        .unwrap_or_default();
    dirs.sort_by_key(|p| p.parent().and_then(|v| v.file_name()).and_then(|v| v.to_str()?.parse::<u32>().ok()));
    dirs.pop().expect("PostgreSQL is not installed: deploy/setup.sh installs Debian's postgresql")
}

impl Postgres {
    /// `MST_TEST_POSTGRES`, or a cluster of this process's own.
    pub fn start() -> Postgres {
        if let Ok(base) = std::env::var("MST_TEST_POSTGRES") {
            return Postgres { base: base.trim_end_matches('/').to_string(), owned: None };
        }
        Postgres::own()
    }

    /// A cluster of this process's own (one a test may stop and start).
    pub fn own() -> Postgres {
        let bin = server_bin();
        let root = running_as_root();
        static N: AtomicU32 = AtomicU32::new(0);
        let dir =
            std::env::temp_dir().join(format!("mst-pg-{}-{}", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(&dir).expect("cluster dir");
        let as_user = root.then_some("postgres");
        if root {
            run(Command::new("chown").arg("postgres:").arg(&dir), "chown the cluster folder");
        }
        let port = std::net::TcpListener::bind("127.0.0.1:0").expect("port").local_addr().expect("addr").port();
        let data = dir.join("data");
        let cluster = Cluster { bin: bin.clone(), dir: dir.clone(), as_user, port };
        run(
            cluster.cmd("initdb").args(["-U", "mst", "--auth=trust", "-E", "UTF8", "--locale=C", "-D"]).arg(&data),
            "initdb",
        );
        cluster.start();
        Postgres { base: format!("postgres://mst@127.0.0.1:{port}"), owned: Some(cluster) }
    }

    /// Stops the cluster (fast shutdown: connections are cut), as a database that goes
    /// away; [`Postgres::resume`] brings it back on the same port. Only for a cluster
    /// this process started.
    pub fn pause(&self) {
        let c = self.owned.as_ref().expect("pause needs a cluster of this process's own");
        run(c.cmd("pg_ctl").arg("-D").arg(c.data()).args(["-m", "fast", "-w", "stop"]), "pg_ctl stop");
    }

    pub fn resume(&self) {
        self.owned.as_ref().expect("resume needs a cluster of this process's own").start();
    }

    /// A new empty database; its URL.
    pub fn new_database(&self) -> String {
        static N: AtomicU32 = AtomicU32::new(0);
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
        let name = format!("mst_{}_{}_{nanos}", std::process::id(), N.fetch_add(1, Ordering::Relaxed));
        let (host, port) = self.host_port();
        run(Command::new("createdb").args(["-h", &host, "-p", &port, "-U", "mst", &name]), "createdb");
        format!("{}/{name}", self.base)
    }

    /// `psql -c SQL` on database `url`: what the query printed (unaligned, no headers).
    pub fn psql(&self, url: &str, sql: &str) -> String {
        let out = Command::new("psql").args(["-At", "-v", "ON_ERROR_STOP=1", url, "-c", sql]).output().expect("psql");
        assert!(out.status.success(), "psql {sql}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }

    fn host_port(&self) -> (String, String) {
        let rest = self.base.rsplit('@').next().unwrap_or("127.0.0.1:5432");
        let (h, p) = rest.rsplit_once(':').unwrap_or((rest, "5432"));
        (h.to_string(), p.to_string())
    }
}

/// Root cannot run PostgreSQL; whoever else runs the tests runs it as themselves.
fn running_as_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

impl Cluster {
    fn cmd(&self, tool: &str) -> Command {
        let exe = self.bin.join(tool);
        match self.as_user {
            Some(user) => {
                let mut c = Command::new("runuser");
                c.args(["-u", user, "--"]).arg(exe);
                c
            }
            None => Command::new(exe),
        }
    }

    fn start(&self) {
        let opts = format!(
            "-p {} -k {} -c listen_addresses=127.0.0.1 -c max_connections=300 -c fsync=off \
             -c synchronous_commit=off -c full_page_writes=off",
            self.port,
            self.dir.display()
        );
        let log = self.dir.join("log");
        run(
            self.cmd("pg_ctl").arg("-D").arg(self.data()).arg("-l").arg(log).args(["-w", "-o", &opts, "start"]),
            "pg_ctl start",
        );
    }

    fn data(&self) -> PathBuf {
        self.dir.join("data")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let data = self.data();
        let _ = self.cmd("pg_ctl").arg("-D").arg(&data).args(["-m", "immediate", "stop"]).output();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
