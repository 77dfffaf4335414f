//! Command-line configuration. Defaults are the single-machine setup: loopback,
//! `./data`, SQLite.

use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "mst-server",
    about = "MSTypography server: REST API, store, scheduler",
    after_help = "Environment besides the flags' own: MST_ADMIN_KEY (the admin's key on every replica; without it \
                  the first start writes DATA/admin.key), MST_MODELS (the models folder), MST_FONT_DIRS (more \
                  font folders), RUST_LOG (the log filter)."
)]
pub struct Config {
    /// Address to listen on (port 0 picks a free one; the address is printed).
    #[arg(long, default_value = "127.0.0.1:8080", env = "MST_BIND")]
    pub bind: SocketAddr,
    /// Data directory: the SQLite store (unless --database says otherwise), admin.key,
    /// the studio's sign-in link.
    #[arg(long, default_value = "./data", env = "MST_DATA")]
    pub data: PathBuf,
    /// The store: `sqlite://PATH` or `postgres://USER:PASSWORD@HOST:PORT/DB?sslmode=…&max_connections=N`
    /// (PostgreSQL: the store several replicas share). Default: SQLite in DATA/mst.db.
    #[arg(long, env = "MST_DATABASE_URL", value_parser = parse_database, hide_env_values = true)]
    pub database: Option<crate::store::Database>,
    /// Delete jobs that finished more than this many days ago, with their candidates
    /// and events (0: keep everything).
    #[arg(long, default_value_t = 0, env = "MST_KEEP_DAYS")]
    pub keep_days: u32,
    /// Run this many worker slots in-process (0: external `mst-worker`s only).
    #[arg(long, default_value_t = 0)]
    pub embedded_workers: u32,
    /// A lease lapses this long after its last heartbeat.
    #[arg(long, default_value_t = 15_000)]
    pub lease_ttl_ms: u64,
    /// Workers heartbeat this often (also bounds how fast a cancel reaches them).
    #[arg(long, default_value_t = 400)]
    pub heartbeat_ms: u64,
    /// Tries per task before it fails.
    #[arg(long, default_value_t = 3)]
    pub max_attempts: u32,
    /// Jobs a user may have in flight (beyond: 429 with Retry-After).
    #[arg(long, default_value_t = 32)]
    pub max_inflight: u32,
    /// Largest JSON body, in bytes.
    #[arg(long, default_value_t = 64 * 1024)]
    pub max_json: usize,
    /// Largest uploaded mask, in bytes.
    #[arg(long, default_value_t = 8 * 1024 * 1024)]
    pub max_upload: usize,
    /// A request body must arrive in full within this long (beyond: 408).
    #[arg(long, default_value_t = 60_000)]
    pub body_timeout_ms: u64,
    /// Mask and canvas side, in pixels.
    #[arg(long, default_value_t = 256)]
    pub canvas: u32,
    /// The longest a lease request waits for work (a worker's `wait_ms` is cut to it).
    #[arg(long, default_value_t = 20_000)]
    pub max_lease_wait_ms: u64,
    /// How long a local task waits for a GPU worker before a CPU worker may
    /// take it, counted from when it was queued (while no GPU worker was seen
    /// in the last 30 s, CPU workers take it at once).
    #[arg(long, default_value_t = 60_000, env = "MST_GPU_FALLBACK_MS")]
    pub gpu_fallback_ms: u64,
    /// Check the flags and environment, print the store it would use, and exit
    /// (deployments' tests run this; nothing is opened or written).
    #[arg(long)]
    pub check_config: bool,
    /// How long the studio sign-in link printed at start stays good (it works once).
    #[arg(long, default_value_t = 600_000)]
    pub signin_ttl_ms: u64,
}

impl Config {
    /// The store this server runs on: `--database`, else SQLite under `--data`.
    pub fn database(&self) -> crate::store::Database {
        self.database.clone().unwrap_or_else(|| crate::store::Database::in_data_dir(&self.data))
    }
}

fn parse_database(url: &str) -> Result<crate::store::Database, String> {
    crate::store::Database::parse(url)
}
