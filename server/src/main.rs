//! `mst-server`: see the crate docs in lib.rs for the layout.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::Parser;
use tokio::sync::{Notify, watch};

use mst_server::config::Config;
use mst_server::store::{Store, users::Role};
use mst_server::{App, api, auth, embedded, engine, metrics, private_file, scheduler, signin, wakeups};

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .with_writer(std::io::stderr)
        .init();
    let cfg = Config::parse();
    tokio::runtime::Builder::new_multi_thread().enable_all().build()?.block_on(serve(cfg))
}

async fn serve(cfg: Config) -> anyhow::Result<()> {
    if cfg.check_config {
        println!("mst-server: configuration is valid; the store would be {}", cfg.database().redacted());
        return Ok(());
    }
    let store = Store::connect(&cfg.database()).await?;
    tracing::info!("store: {}", store.database.redacted());
    bootstrap_admin(&store, &cfg).await?;

    let listener = tokio::net::TcpListener::bind(cfg.bind).await?;
    let addr = listener.local_addr()?;
    let (stop_tx, stop_rx) = watch::channel(false);
    let app = Arc::new(App {
        store: store.clone(),
        metrics: metrics::Metrics::default(),
        engine: engine::Engine::new(),
        auth: auth::KeyCache::default(),
        work: Notify::new(),
        events: Notify::new(),
        draining: AtomicBool::new(false),
        shutdown: stop_rx.clone(),
        cfg: cfg.clone(),
    });
    let sched = tokio::spawn(scheduler::run(app.clone()));
    let listener_task = tokio::spawn(wakeups::listen(app.clone()));

    // Workers stop before the HTTP server does: they need it to hand back their leases.
    let (workers_stop_tx, workers_stop_rx) = watch::channel(false);
    let workers = if cfg.embedded_workers > 0 {
        Some(embedded::start(&app, addr, cfg.embedded_workers, workers_stop_rx).await?)
    } else {
        None
    };
    println!("mst-server listening on http://{addr}");
    if let Some(url) = signin::issue(&store, &cfg, addr).await? {
        println!(
            "mst-server: open the studio signed in (this link works once, within {}; also in {}): {url}",
            signin::lifetime(cfg.signin_ttl_ms),
            signin::url_file(&cfg).display()
        );
    }

    let app2 = app.clone();
    let shutdown = async move {
        wait_for_signal().await;
        tracing::info!("shutting down: no new leases; handing back embedded leases");
        app2.draining.store(true, Ordering::Relaxed);
        let _ = workers_stop_tx.send(true);
        if let Some(w) = workers {
            let _ = tokio::time::timeout(Duration::from_secs(10), w).await;
        }
        let _ = stop_tx.send(true);
        app2.work.notify_waiters();
    };
    axum::serve(listener, api::router(app.clone())).with_graceful_shutdown(shutdown).await?;
    let _ = sched.await;
    listener_task.abort();
    let _ = app.metrics.flush(&store).await;
    store.close().await;
    tracing::info!("stopped");
    Ok(())
}

async fn wait_for_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
        tokio::select! {
            _ = ctrl_c => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    let _ = ctrl_c.await;
}

/// The admin. With `MST_ADMIN_KEY` set (a deployment's secret), that key is the admin's
/// on every replica, and nothing is written to disk. Otherwise, on the first start on
/// an empty store: create the local admin, print its key once and write it to
/// DATA_DIR/admin.key (mode 0600).
async fn bootstrap_admin(store: &Store, cfg: &Config) -> anyhow::Result<()> {
    if let Ok(key) = std::env::var("MST_ADMIN_KEY") {
        let key = key.trim();
        anyhow::ensure!(
            (24..=128).contains(&key.len()) && key.bytes().all(|b| b.is_ascii_graphic()),
            "MST_ADMIN_KEY must be 24 to 128 printable characters without spaces"
        );
        store.ensure_key(signin::LOCAL_ADMIN, Role::Admin, key).await?;
        return Ok(());
    }
    if store.user_count().await? > 0 {
        return Ok(());
    }
    let Some((_, key)) = store.create_user(signin::LOCAL_ADMIN, Role::Admin).await? else { return Ok(()) };
    let path = cfg.data.join("admin.key");
    std::fs::create_dir_all(&cfg.data)?;
    private_file::write(&path, &key)?;
    println!("mst-server: first start; local admin key (also in {}): {key}", path.display());
    Ok(())
}
