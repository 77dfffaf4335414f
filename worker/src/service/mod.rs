//! The worker process loop: lease a task, run the engine on a blocking thread while
//! heartbeating its progress, report the result; repeat, `concurrency` slots at once.
//!
//! - [`client`]: a small JSON-over-HTTP client with retries and backoff;
//! - [`slot`]: one lease at a time: heartbeats, cancellation, hand-back on shutdown;
//! - [`engine`]: the only place the worker calls the engine (global and local tasks);
//! - [`codes`]: the API's error code for each reason an input is refused.
//!
//! Stateless by design: kill a worker at any moment and its lease simply expires.

pub mod client;
pub mod codes;
pub mod engine;
pub mod slot;

use std::sync::Arc;

use crate::render::Backend;
use crate::render::gpu::Gpu;
use mst_proto::{Capabilities, TaskKind};
use tokio::sync::watch;

/// How a worker process connects and what it takes on.
#[derive(Debug, Clone)]
pub struct WorkerConfig {
    /// Base URL of the server, e.g. `http://127.0.0.1:8080`.
    pub server: String,
    /// A key with role `worker`.
    pub key: String,
    /// Tasks run at once (each on its own blocking thread).
    pub concurrency: usize,
    /// A name for the server's logs; slot numbers are appended.
    pub name: String,
    /// Task kinds to lease.
    pub kinds: Vec<TaskKind>,
    /// The renderer its tasks run on.
    pub backend: Backend,
    /// Whether it renders on a real GPU adapter (the server keeps local
    /// refinement for GPU workers then): set from `backend` at start-up
    /// ([`WorkerConfig::with_backend`]), and dropped once the device fails.
    pub gpu: bool,
    /// Models it has installed, by name.
    pub models: Vec<String>,
    /// Long-poll wait per lease request (also bounds how long a shutdown waits for one).
    pub wait_ms: u64,
    /// Run the engine at this nice value (Linux; `None`: unchanged). Embedded workers
    /// use it so that, on one machine, API requests win the CPU over background work.
    pub nice: Option<i32>,
}

impl Default for WorkerConfig {
    fn default() -> Self {
        WorkerConfig {
            server: "http://127.0.0.1:8080".into(),
            key: String::new(),
            concurrency: std::thread::available_parallelism().map_or(1, |n| n.get()),
            name: format!("worker-{}", std::process::id()),
            kinds: vec![TaskKind::Global, TaskKind::Local],
            backend: Backend::Cpu,
            gpu: false,
            models: vec![],
            wait_ms: 5_000,
            nice: None,
        }
    }
}

impl WorkerConfig {
    /// Renders on `backend`, and says `gpu` only where that is a real GPU
    /// adapter; returns what it resolved to, for the log.
    pub fn with_backend(&mut self, backend: Backend) -> String {
        self.backend = backend;
        self.gpu = false;
        match backend {
            Backend::Cpu => "cpu".into(),
            Backend::Auto | Backend::Wgpu => match Gpu::shared(backend) {
                Ok(gpu) => {
                    self.gpu = gpu.is_hardware();
                    gpu.label()
                }
                Err(e) => format!("cpu ({e})"),
            },
        }
    }

    /// What it declares in each lease request: a GPU only while its device works.
    pub fn capabilities(&self) -> Capabilities {
        let gpu = self.gpu && Gpu::shared(self.backend).is_ok();
        Capabilities { kinds: self.kinds.clone(), gpu, models: self.models.clone() }
    }
}

/// Runs `concurrency` slots until `stop` turns true; each slot hands back its lease
/// (if any) before returning. Fails when the server refuses to lease to this worker
/// (see [`slot::LeaseRefused`]), once the other slots have finished their tasks.
pub async fn run(cfg: WorkerConfig, stop: watch::Receiver<bool>) -> anyhow::Result<()> {
    let api = Arc::new(client::Api::new(&cfg.server, &cfg.key)?);
    let mut set = tokio::task::JoinSet::new();
    for i in 0..cfg.concurrency.max(1) {
        set.spawn(slot::run(api.clone(), cfg.clone(), format!("{}:{i}", cfg.name), stop.clone()));
    }
    let mut first_error: Option<anyhow::Error> = None;
    while let Some(done) = set.join_next().await {
        let error = match done {
            Ok(Ok(())) => continue,
            Ok(Err(refused)) => anyhow::Error::new(refused),
            Err(panicked) => anyhow::anyhow!("a worker slot panicked: {panicked}"),
        };
        first_error.get_or_insert(error);
    }
    first_error.map_or(Ok(()), Err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `gpu` in a lease request means a real GPU adapter renders the tasks:
    /// never for the CPU backend, never for a software adapter such as lavapipe.
    #[test]
    fn a_worker_says_gpu_only_when_a_gpu_adapter_renders() {
        let mut cfg = WorkerConfig::default();
        assert_eq!(cfg.with_backend(Backend::Cpu), "cpu");
        assert!(!cfg.capabilities().gpu);
        let Some(gpu) = crate::testing::wgpu_device() else { return };
        let rendering = cfg.with_backend(Backend::Wgpu);
        assert_eq!(rendering, gpu.label());
        assert_eq!(cfg.capabilities().gpu, gpu.is_hardware(), "{rendering}");
        cfg.with_backend(Backend::Auto);
        assert_eq!(cfg.capabilities().gpu, gpu.is_hardware(), "auto on {}", gpu.label());
    }
}
