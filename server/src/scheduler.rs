//! The scheduler's background loop. Leasing itself happens in the request (the store
//! picks the next task fairly); this loop returns expired leases to the queue (or
//! fails them past the retry bound) and sweeps for jobs ready to advance.

use std::sync::atomic::Ordering::Relaxed;
use std::time::Duration;

use crate::SharedApp;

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
