//! The scheduler's background loop. Leasing itself happens in the request (the store
//! picks the next task fairly); this loop returns expired leases to the queue (or
//! fails them past the retry bound), sweeps for jobs ready to advance, adds this
//! replica's metric counts to the store's, and purges old jobs under `--keep-days`.
//!
//! Every replica runs it; they coordinate through row locks, not a leader: expiry takes
//! its rows `FOR UPDATE SKIP LOCKED` (two replicas expire different leases, never one
//! twice), advancing a job locks the job's row (two replicas take turns), and the purge
//! deletes only finished jobs (two replicas purging at once delete each row once).

use std::sync::atomic::Ordering::Relaxed;
use std::time::Duration;

use crate::SharedApp;

const DAY_MS: i64 = 86_400_000;

pub async fn run(app: SharedApp) {
    let mut shutdown = app.shutdown.clone();
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let mut n: u64 = 0;
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = shutdown.changed() => return,
        }
        n += 1;
        match app.store.expire(app.policy()).await {
            Ok((expired, fx)) => {
                if expired > 0 {
                    tracing::info!(expired, "leases expired");
                    app.metrics.leases_expired.fetch_add(expired, Relaxed);
                    app.effects(&fx);
                }
            }
            Err(e) => tracing::warn!("lease expiry: {e}"),
        }
        if n.is_multiple_of(4)
            && let Err(e) = app.metrics.flush(&app.store).await
        {
            tracing::warn!("metrics flush: {e}");
        }
        // Every ten minutes, from a minute after start.
        if app.cfg.keep_days > 0 && n % 2400 == 240 {
            match app.store.purge_finished(app.cfg.keep_days as i64 * DAY_MS).await {
                Ok(p) if p.jobs > 0 => tracing::info!(jobs = p.jobs, tasks = p.tasks, "purged old jobs"),
                Ok(_) => {}
                Err(e) => tracing::warn!("purge: {e}"),
            }
        }
        if n % 20 == 1 {
            match app.store.reconcile().await {
                Ok(fx) => {
                    if !fx.finished.is_empty() || fx.queued {
                        app.effects(&fx);
                    }
                }
                Err(e) => tracing::warn!("reconcile: {e}"),
            }
        }
    }
}
