//! `mst-worker`: leases tasks from an MSTypography server over HTTP, runs the engine,
//! heartbeats, reports. Stateless: kill it at any moment and its leases expire; on
//! SIGTERM/SIGINT it stops its tasks, hands back its leases and exits 0.

use clap::Parser;
use mst::render::Backend;
use mst::service::{WorkerConfig, run};
use tokio::sync::watch;

#[derive(Parser)]
#[command(
    name = "mst-worker",
    about = "MSTypography worker: runs global and local tasks for a server",
    after_help = "Environment besides the flags' own: MST_MODELS (the models folder), ORT_DYLIB_PATH (the ONNX \
                  Runtime library), MST_FONT_DIRS (more font folders), RUST_LOG (the log filter)."
)]
struct Args {
    /// Server base URL.
    #[arg(long, default_value = "http://127.0.0.1:8080", env = "MST_SERVER")]
    server: String,
    /// API key with role `worker` (MST_KEY keeps it out of `ps`).
    #[arg(long, env = "MST_KEY", hide_env_values = true)]
    key: Option<String>,
    /// Tasks at once (default: the number of cores).
    #[arg(long, env = "MST_CONCURRENCY")]
    concurrency: Option<usize>,
    /// Name shown in the server's task audit (default: host and process id).
    #[arg(long, env = "MST_WORKER_NAME")]
    name: Option<String>,
    /// Task kinds to take, comma-separated (global,local); default: both.
    #[arg(long, value_delimiter = ',', env = "MST_KINDS")]
    kinds: Option<Vec<String>>,
    /// The renderer: `auto` takes a real GPU adapter when there is one (the
    /// server then keeps local refinement for this worker), else the CPU;
    /// `wgpu` takes any adapter, a software one included.
    #[arg(long, value_enum, default_value_t = Backend::Auto, env = "MST_BACKEND")]
    backend: Backend,
    /// Expect a GPU: the same as `--backend auto`, with a warning when no
    /// GPU adapter is found (the worker then runs as a CPU worker).
    #[arg(long, env = "MST_GPU")]
    gpu: bool,
    /// Check the flags and environment and exit (deployments' tests run this).
    #[arg(long)]
    check_config: bool,
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let Some(key) = args.key else {
        anyhow::bail!("give a worker key with --key KEY or MST_KEY");
    };
    let mut cfg = WorkerConfig { server: args.server, key, ..WorkerConfig::default() };
    if let Some(n) = args.concurrency {
        cfg.concurrency = n.max(1);
    }
    if let Some(n) = args.name {
        cfg.name = n;
    }
    if let Some(kinds) = args.kinds {
        let mut want = Vec::new();
        for k in kinds {
            match mst_proto::TaskKind::parse(k.trim()) {
                Some(kind) => want.push(kind),
                None => anyhow::bail!("unknown task kind '{k}': use global and/or local"),
            }
        }
        if want.is_empty() {
            anyhow::bail!("no task kind left to take");
        }
        cfg.kinds = want;
    }
    if args.gpu && args.backend == Backend::Cpu {
        anyhow::bail!("--gpu asks for a GPU and --backend cpu for none: give one of them");
    }
    if args.check_config {
        println!(
            "mst-worker: configuration is valid; {} slot(s) for {} on {}, backend {}",
            cfg.concurrency,
            cfg.kinds.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(","),
            cfg.server,
            args.backend
        );
        return Ok(());
    }
    let rendering = cfg.with_backend(args.backend);
    tracing::info!(backend = %args.backend, gpu = cfg.gpu, "rendering on {rendering}");
    if args.gpu && !cfg.gpu {
        tracing::warn!("--gpu: no GPU adapter renders here ({rendering}); running as a CPU worker");
    }
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    rt.block_on(async move {
        let (tx, rx) = watch::channel(false);
        tokio::spawn(async move {
            let mut term =
                tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            tracing::info!("stopping: handing back leases");
            let _ = tx.send(true);
        });
        run(cfg, rx).await
    })?;
    tracing::info!("stopped");
    Ok(())
}
