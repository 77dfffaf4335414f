//! `mst-server`: the MSTypography REST front end, store and scheduler.
//!
//! Layout, one concept per module:
//! - [`config`]: command-line flags and limits;
//! - [`lifecycle`]: the job state machine, pure functions over plain data;
//! - [`ranking`]: the one order candidates are culled and results ranked by;
//! - [`store`]: SQLite (WAL) or PostgreSQL through sqlx — users, jobs, tasks, leases,
//!   events, worker presence, counters;
//! - [`auth`]: bearer API keys (sha256 in the store) and roles;
//! - [`api`]: the axum router: `/v1` for clients and workers, health, metrics, OpenAPI;
//! - [`engine`]: the only place that calls the typography engine (validation at submit
//!   time, rendering downloads, the shape and font catalogue);
//! - [`masks`]: the mask as used (a shape drawn, an upload as binarised at submit);
//! - [`scheduler`]: the background loop (lease expiry, job reconciliation);
//! - [`metrics`]: Prometheus counters and histograms, summed over replicas in the store;
//! - [`wakeups`]: waking waiting lease requests and event streams, on every replica;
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
pub mod wakeups;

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
    /// Woken when tasks are queued, here or on another replica (long-polling lease
    /// requests wait on it; see [`wakeups`]).
    pub work: Notify,
    /// Woken when any job event is written, here or on another replica (SSE streams).
    pub events: Notify,
    /// Set on shutdown: stop leasing, end streams.
    pub draining: AtomicBool,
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
        self.wake(fx.queued);
    }

    /// Wakes this replica's and every other replica's waiting event streams, and their
    /// lease requests too when `work` was queued.
    pub fn wake(&self, work: bool) {
        if work {
            self.work.notify_waiters();
        }
        self.events.notify_waiters();
        wakeups::announce(self, work);
    }
}
