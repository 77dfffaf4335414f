//! `--embedded-workers N`: the `mst-worker` loop, in-process, talking HTTP to this server
//! over loopback with an internal worker key (rotated at every start). Going through
//! HTTP keeps one set of lease rules for embedded and external workers alike.

use std::net::SocketAddr;

use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::SharedApp;
use crate::store::Dialect;
use crate::store::users::Role;

pub async fn start(
    app: &SharedApp,
    addr: SocketAddr,
    slots: u32,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<JoinHandle<()>> {
    // SQLite: one server, so its key is replaced at each start. On a shared store other
    // replicas' embedded workers use the same user: each start adds a key of its own.
    let key = match app.store.dialect() {
        Dialect::Sqlite => app.store.rotate_key("embedded-workers", Role::Worker).await?,
        Dialect::Postgres => {
            let key = crate::store::users::new_key();
            app.store.ensure_key("embedded-workers", Role::Worker, &key).await?;
            key
        }
    };
    let cfg = mst::service::WorkerConfig {
        server: format!("http://{addr}"),
        key,
        concurrency: slots as usize,
        name: format!("embedded-{}", std::process::id()),
        nice: Some(10),
        ..mst::service::WorkerConfig::default()
    };
    Ok(tokio::spawn(async move {
        if let Err(e) = mst::service::run(cfg, stop).await {
            tracing::error!("embedded workers stopped: {e}");
        }
    }))
}
