//! The processes under test: a real `mst-server` and real `mst-worker`s.

use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use serde_json::Value;

use crate::http::{Response, raw, request};

/// Where `mst-server` and `mst-worker` were built: `MST_BIN_DIR`, else the target
/// folder this test binary runs from.
pub fn bin(name: &str) -> PathBuf {
    let dir = match std::env::var_os("MST_BIN_DIR") {
        Some(d) => PathBuf::from(d),
        None => {
            let exe = std::env::current_exe().expect("current exe");
            let deps = exe.parent().expect("deps dir");
            if deps.ends_with("deps") { deps.parent().expect("profile dir").to_path_buf() } else { deps.to_path_buf() }
        }
    };
    let p = dir.join(name);
    assert!(
        p.exists(),
        "{} not found: build it first with `cargo build -p mst-server -p mst-worker` (or set MST_BIN_DIR)",
        p.display()
    );
    p
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

fn temp_dir() -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let nanos =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.subsec_nanos()).unwrap_or(0);
    let d = std::env::temp_dir().join(format!(
        "mst-e2e-{}-{}-{nanos}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[derive(Clone, Debug)]
pub struct ServerOpts {
    pub embedded_workers: u32,
    pub lease_ttl_ms: u64,
    pub max_inflight: u32,
    pub extra: Vec<String>,
    /// Environment variables for the server process only (e.g. `MST_FONT_DIRS`).
    pub env: Vec<(String, String)>,
    /// `--database URL`. None: SQLite in the data folder, or with
    /// `MST_TEST_BACKEND=postgres` a new database on the shared PostgreSQL.
    pub database: Option<String>,
}

impl Default for ServerOpts {
    fn default() -> Self {
        ServerOpts {
            embedded_workers: 0,
            lease_ttl_ms: 2_000,
            max_inflight: 32,
            extra: vec![],
            env: vec![],
            database: None,
        }
    }
}

/// The PostgreSQL of `MST_TEST_BACKEND=postgres` runs: `MST_TEST_POSTGRES`, one for the
/// whole test run (`deploy/with-postgres.sh` starts it and stops it afterwards).
pub fn shared_postgres() -> &'static crate::postgres::Postgres {
    static PG: std::sync::OnceLock<crate::postgres::Postgres> = std::sync::OnceLock::new();
    PG.get_or_init(|| {
        assert!(
            std::env::var_os("MST_TEST_POSTGRES").is_some(),
            "MST_TEST_BACKEND=postgres needs MST_TEST_POSTGRES: run the suites through deploy/with-postgres.sh"
        );
        crate::postgres::Postgres::start()
    })
}

pub struct Server {
    child: Option<Child>,
    pub addr: SocketAddr,
    pub data: PathBuf,
    pub admin_key: String,
    pub opts: ServerOpts,
}

impl Server {
    pub fn start(mut opts: ServerOpts) -> Server {
        if opts.database.is_none() && crate::postgres::backend_is_postgres() {
            opts.database = Some(shared_postgres().new_database());
        }
        let addr: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
        let mut s = Server { child: None, addr, data: temp_dir(), admin_key: String::new(), opts };
        s.spawn();
        s.admin_key = match s.opts.env.iter().find(|(k, _)| k == "MST_ADMIN_KEY") {
            Some((_, key)) => key.clone(),
            None => std::fs::read_to_string(s.data.join("admin.key"))
                .expect("admin.key written at first start")
                .trim()
                .to_string(),
        };
        s
    }

    fn spawn(&mut self) {
        let log =
            std::fs::OpenOptions::new().create(true).append(true).open(self.data.join("server.log")).expect("log");
        let child = Command::new(bin("mst-server"))
            .arg("--bind")
            .arg(self.addr.to_string())
            .arg("--data")
            .arg(&self.data)
            .arg("--embedded-workers")
            .arg(self.opts.embedded_workers.to_string())
            .arg("--lease-ttl-ms")
            .arg(self.opts.lease_ttl_ms.to_string())
            .arg("--heartbeat-ms")
            .arg("200")
            .arg("--max-inflight")
            .arg(self.opts.max_inflight.to_string())
            .args(self.opts.database.iter().flat_map(|d| ["--database", d.as_str()]))
            .args(&self.opts.extra)
            .envs(self.opts.env.iter().map(|(k, v)| (k, v)))
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("log"))
            .stderr(log)
            .spawn()
            .expect("start mst-server");
        self.child = Some(child);
        crate::wait_for(30.0, "the server to answer /healthz", || {
            (self.get("/healthz", None).map(|r| r.status) == Some(200)).then_some(())
        });
    }

    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, |c| c.id())
    }

    /// SIGKILL: no chance to clean up.
    pub fn kill9(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Starts again on the same port and data directory.
    pub fn restart(&mut self) {
        self.kill9();
        self.spawn();
    }

    /// SIGTERM and wait; returns whether it exited 0 within `secs`.
    pub fn terminate(&mut self, secs: u64) -> bool {
        let Some(mut c) = self.child.take() else { return false };
        terminate(&mut c, secs)
    }

    pub fn send(&self, bytes: &[u8]) -> Option<Response> {
        raw(self.addr, bytes, Duration::from_secs(30))
    }

    pub fn get(&self, path: &str, key: Option<&str>) -> Option<Response> {
        self.send(&request("GET", path, key, &[], b""))
    }

    pub fn call(&self, method: &str, path: &str, key: Option<&str>, headers: &[(&str, &str)], body: &[u8]) -> Response {
        self.send(&request(method, path, key, headers, body)).unwrap_or_else(|| panic!("no answer to {method} {path}"))
    }

    pub fn post_json(&self, path: &str, key: &str, body: &Value) -> Response {
        self.call("POST", path, Some(key), &[("Content-Type", "application/json")], body.to_string().as_bytes())
    }

    /// Creates a user (or worker) and returns its key.
    pub fn create_user(&self, name: &str, role: &str) -> String {
        let r = self.post_json(
            "/v1/admin/users",
            &self.admin_key.clone(),
            &serde_json::json!({ "name": name, "role": role }),
        );
        assert_eq!(r.status, 201, "create user: {}", r.text());
        r.json()["key"].as_str().unwrap().to_string()
    }

    pub fn submit(&self, key: &str, spec: &Value) -> Value {
        let r = self.post_json("/v1/jobs", key, spec);
        assert!(r.status == 201 || r.status == 200, "submit: {} {}", r.status, r.text());
        r.json()
    }

    pub fn job(&self, id: &str, key: &str) -> Value {
        let r = self.call("GET", &format!("/v1/jobs/{id}"), Some(key), &[], b"");
        assert_eq!(r.status, 200, "get job: {}", r.text());
        r.json()
    }

    /// Polls until the job is in one of `states`; panics (with the server log tail) after `secs`.
    pub fn wait_state(&self, id: &str, key: &str, states: &[&str], secs: f64) -> Value {
        let end = std::time::Instant::now() + Duration::from_secs_f64(secs);
        loop {
            if let Some(r) = self.get(&format!("/v1/jobs/{id}"), Some(key))
                && r.status == 200
            {
                let v = r.json();
                if states.iter().any(|s| v["state"] == *s) {
                    return v;
                }
                if std::time::Instant::now() > end {
                    panic!("job {id} still {} after {secs}s: {v}\n{}", v["state"], self.log_tail());
                }
            }
            if std::time::Instant::now() > end {
                panic!("job {id}: server not answering after {secs}s\n{}", self.log_tail());
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// The job's tasks (admin audit: state, attempts, completions).
    pub fn tasks(&self, id: &str) -> Vec<Value> {
        let r = self.call("GET", &format!("/v1/admin/jobs/{id}/tasks"), Some(&self.admin_key), &[], b"");
        assert_eq!(r.status, 200, "tasks: {}", r.text());
        r.json()["tasks"].as_array().cloned().unwrap_or_default()
    }

    /// Row counts of every table (to show a request changed nothing).
    pub fn stats(&self) -> Value {
        let r = self.call("GET", "/v1/admin/stats", Some(&self.admin_key), &[], b"");
        assert_eq!(r.status, 200, "stats: {}", r.text());
        r.json()
    }

    pub fn log_tail(&self) -> String {
        let log = std::fs::read_to_string(self.data.join("server.log")).unwrap_or_default();
        let lines: Vec<&str> = log.lines().collect();
        lines[lines.len().saturating_sub(40)..].join("\n")
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.kill9();
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.data);
        } else {
            eprintln!("kept data dir for inspection: {}", self.data.display());
        }
    }
}

fn terminate(c: &mut Child, secs: u64) -> bool {
    let _ = Command::new("kill").arg("-TERM").arg(c.id().to_string()).status();
    let end = std::time::Instant::now() + Duration::from_secs(secs);
    loop {
        if let Ok(Some(st)) = c.try_wait() {
            return st.success();
        }
        if std::time::Instant::now() > end {
            let _ = c.kill();
            let _ = c.wait();
            return false;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

pub struct Worker {
    child: Option<Child>,
}

impl Worker {
    pub fn start(server: &Server, key: &str, concurrency: u32, name: &str) -> Worker {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(server.data.join(format!("worker-{name}.log")))
            .expect("log");
        let child = Command::new(bin("mst-worker"))
            .arg("--server")
            .arg(server.url())
            .arg("--concurrency")
            .arg(concurrency.to_string())
            .arg("--name")
            .arg(name)
            .env("MST_KEY", key)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("log"))
            .stderr(log)
            .spawn()
            .expect("start mst-worker");
        Worker { child: Some(child) }
    }

    pub fn kill9(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// SIGTERM; returns whether it exited 0 within `secs`.
    pub fn terminate(&mut self, secs: u64) -> bool {
        let Some(mut c) = self.child.take() else { return false };
        terminate(&mut c, secs)
    }

    /// Waits up to `secs` for the worker to exit on its own; its status if it did.
    pub fn exited_within(&mut self, secs: f64) -> Option<std::process::ExitStatus> {
        let end = std::time::Instant::now() + Duration::from_secs_f64(secs);
        let c = self.child.as_mut()?;
        while std::time::Instant::now() < end {
            if let Ok(Some(status)) = c.try_wait() {
                self.child = None;
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.kill9();
    }
}
