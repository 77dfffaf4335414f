//! `mst-server`: the MSTypography REST front end, store and scheduler.
//!
//! Layout, one concept per module:
//! - [`config`]: command-line flags and limits;
//! - [`lifecycle`]: the job state machine, pure functions over plain data;
//! - [`ranking`]: the one order candidates are culled and results ranked by;
//! - [`store`]: SQLite (WAL) through sqlx — users, jobs, tasks, leases, events;
//! - [`auth`]: bearer API keys (sha256 in the store) and roles;
//! - [`api`]: the axum router: `/v1` for clients and workers, health, metrics, OpenAPI;
//! - [`engine`]: the only place that calls the typography engine (validation at submit
//!   time, rendering downloads, the shape and font catalogue);
//! - [`masks`]: the mask as used (a shape drawn, an upload as binarised at submit);
//! - [`scheduler`]: the background loop (lease expiry, job reconciliation);
//! - [`metrics`]: Prometheus counters and histograms;
//! - [`signin`]: the studio's one-time sign-in link, printed at start on loopback;
//! - [`private_file`]: files only this OS user may read (`admin.key`, `sign-in.url`);
//! - [`embedded`]: `--embedded-workers N`, the same worker loop as `mst-worker`,
//!   talking HTTP to this server over loopback (so the lease rules are the same).

pub mod api;
pub mod auth;
pub mod config;
pub mod embedded;
pub mod engine;
pub mod lifecycle;
pub mod masks;
pub mod metrics;
pub mod private_file;
pub mod ranking;
pub mod scheduler;
pub mod signin;
pub mod store;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use tokio::sync::{Notify, watch};

/// Everything a request handler needs, shared.
pub struct App {
    pub store: store::Store,
    pub cfg: config::Config,
    pub metrics: metrics::Metrics,
    pub engine: engine::Engine,
    pub auth: auth::KeyCache,
    /// Woken when tasks are queued (long-polling lease requests wait on it).
    pub work: Notify,
    /// Woken when any job event is written (SSE streams wait on it).
    pub events: Notify,
    /// Set on shutdown: stop leasing, end streams.
    pub draining: AtomicBool,
    /// When a GPU worker last asked for work (ms): while one is around, local tasks are
    /// kept for GPU workers; CPU workers take them only where no GPU is present.
    pub gpu_seen_ms: std::sync::atomic::AtomicI64,
    pub shutdown: watch::Receiver<bool>,
}

pub type SharedApp = Arc<App>;

impl App {
    pub fn policy(&self) -> store::leases::Policy {
        store::leases::Policy {
            ttl_ms: self.cfg.lease_ttl_ms as i64,
            max_attempts: self.cfg.max_attempts as i64,
            canvas: self.cfg.canvas,
            local_canvas: mst::local::LocalSettings::default().resolution,
        }
    }

    /// Records what a store call did: metrics, and wake-ups for workers and streams.
    pub fn effects(&self, fx: &store::advance::Effects) {
        for (state, ms) in &fx.finished {
            self.metrics.job_finished(*state, *ms);
        }
        if fx.queued {
            self.work.notify_waiters();
        }
        self.events.notify_waiters();
    }
}
