//! `--embedded-workers N`: the `mst-worker` loop, in-process, talking HTTP to this server
//! over loopback with an internal worker key (rotated at every start). Going through
//! HTTP keeps one set of lease rules for embedded and external workers alike.

use std::net::SocketAddr;

use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::SharedApp;
use crate::store::users::Role;

pub async fn start(
    app: &SharedApp,
    addr: SocketAddr,
    slots: u32,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<JoinHandle<()>> {
    let key = app.store.rotate_key("embedded-workers", Role::Worker).await?;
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
