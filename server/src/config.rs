//! Command-line configuration. Defaults are the single-machine setup: loopback,
//! `./data`, SQLite.

use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Parser)]
#[command(name = "mst-server", about = "MSTypography server: REST API, store, scheduler")]
pub struct Config {
    /// Address to listen on (port 0 picks a free one; the address is printed).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// Data directory: the SQLite store, uploads, admin.key.
    #[arg(long, default_value = "./data")]
    pub data: PathBuf,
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
    /// How long the studio sign-in link printed at start stays good (it works once).
    #[arg(long, default_value_t = 600_000)]
    pub signin_ttl_ms: u64,
}
