//! Wake-ups across replicas. Lease requests wait on [`App::work`](crate::App) and event
//! streams on [`App::events`](crate::App); what a replica's own requests do wakes them
//! directly. On PostgreSQL each replica also announces with `NOTIFY` and listens with
//! `LISTEN`, so a worker long-polling replica B wakes when a job submitted to replica A
//! queues work, and a client following a job's events on B sees A's report at once.
//! The waiters re-check the store on a timer as well, so a lost notification only
//! delays (LISTEN/NOTIFY is not durable); nothing depends on it for correctness.

use std::time::Duration;

use sqlx::postgres::PgListener;

use crate::store::{Database, Dialect};
use crate::{App, SharedApp};

/// The channel for "tasks were queued".
const WORK: &str = "mst_work";
/// The channel for "a job's events were written".
const EVENTS: &str = "mst_events";

/// Tells the other replicas (PostgreSQL only; SQLite has one server). Fire and forget:
/// a failed NOTIFY costs a waiter at most its re-check interval.
pub fn announce(app: &App, work: bool) {
    if app.store.dialect() != Dialect::Postgres {
        return;
    }
    let pool = app.store.write.clone();
    tokio::spawn(async move {
        let sql = if work {
            "SELECT pg_notify('mst_work', ''), pg_notify('mst_events', '')"
        } else {
            "SELECT pg_notify('mst_events', '')"
        };
        if let Err(e) = sqlx::query(sql).execute(&pool).await {
            tracing::debug!("notify: {e}");
        }
    });
}

/// Listens for the other replicas' announcements until shutdown (PostgreSQL only).
/// A lost connection is re-established; meanwhile waiters fall back to their timers.
pub async fn listen(app: SharedApp) {
    let Database::Postgres { url, .. } = &app.store.database else { return };
    let mut shutdown = app.shutdown.clone();
    loop {
        let mut listener = match PgListener::connect(url).await {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!("LISTEN connection: {e}; retrying in 2 s");
                tokio::select! {
                    _ = tokio::time::sleep(Duration::from_secs(2)) => continue,
                    _ = shutdown.changed() => return,
                }
            }
        };
        if let Err(e) = listener.listen_all([WORK, EVENTS]).await {
            tracing::warn!("LISTEN: {e}; retrying in 2 s");
            tokio::time::sleep(Duration::from_secs(2)).await;
            continue;
        }
        loop {
            tokio::select! {
                n = listener.recv() => match n {
                    Ok(n) if n.channel() == WORK => {
                        app.work.notify_waiters();
                        app.events.notify_waiters();
                    }
                    Ok(_) => app.events.notify_waiters(),
                    Err(e) => {
                        tracing::warn!("LISTEN connection lost: {e}; reconnecting");
                        // Whatever was announced meanwhile is lost: wake everyone to re-check.
                        app.work.notify_waiters();
                        app.events.notify_waiters();
                        break;
                    }
                },
                _ = shutdown.changed() => return,
            }
        }
    }
}
