//! Installed models: where they live and what is there.
//!
//! Models are set up offline by `deploy/models.sh` into a folder the engine
//! finds through `MST_MODELS` (default `./models`). Nothing is fetched at
//! run time; a missing model is reported with the script that installs it.

mod ocr;
mod pool;
mod recognizer;

pub use ocr::{FEATURE_CHANNELS as OCR_FEATURE_CHANNELS, HEIGHT as OCR_HEIGHT, OcrInput, OcrModel, PooledOcr};
pub use pool::Pool;
pub(crate) use recognizer::ctc_logit_gradient;
pub use recognizer::{Reading, TextRecognizer};

use ort::session::Session;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The script that installs the models.
pub const SETUP_SCRIPT: &str = "deploy/models.sh";

/// `$MST_MODELS`, or `./models`.
pub fn models_dir() -> PathBuf {
    std::env::var_os("MST_MODELS").map(PathBuf::from).unwrap_or_else(default_models_dir)
}

#[cfg(not(test))]
fn default_models_dir() -> PathBuf {
    PathBuf::from("models")
}

/// The unit tests run in `worker/`, where `./models` is not: they use the
/// repository's, so the ranking's reader and the OCR term run in them as they
/// do in `mst`.
#[cfg(test)]
fn default_models_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"))
}

/// Why a model cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("{path} is missing: install the models with {SETUP_SCRIPT} (set MST_MODELS to where they are)")]
    Missing { path: String },
    #[error("ONNX Runtime failed: {0}")]
    Runtime(String),
}

impl ModelError {
    fn missing(p: &Path) -> ModelError {
        ModelError::Missing { path: p.display().to_string() }
    }
}

static RUNTIME: OnceLock<Result<ort::environment::Environment, String>> = OnceLock::new();

/// Loads ONNX Runtime once per process: from `$ORT_DYLIB_PATH`, else the
/// library `deploy/models.sh` links into `dir` (ort panics on first use
/// without one, so this is checked before anything else).
fn runtime(dir: &Path) -> Result<&'static ort::environment::Environment, ModelError> {
    let lib = std::env::var_os("ORT_DYLIB_PATH").map(PathBuf::from).unwrap_or_else(|| dir.join("libonnxruntime.so"));
    if !lib.exists() {
        return Err(ModelError::missing(&lib));
    }
    RUNTIME
        .get_or_init(|| {
            ort::init_from(&lib).map_err(|e| e.to_string())?.with_name("mst").build().map_err(|e| e.to_string())
        })
        .as_ref()
        .map_err(|e| ModelError::Runtime(e.clone()))
}

/// A one-thread session for the graph `name` in `dir` (the engine runs many
/// candidates in parallel, one per core), on the execution provider
/// `MST_ORT_EP` asks for (see [`execution_provider`]).
fn open_session(dir: &Path, name: &str) -> Result<Session, ModelError> {
    let env = runtime(dir)?;
    let p = dir.join(name);
    if !p.exists() {
        return Err(ModelError::missing(&p));
    }
    let rt = |e: ort::Error| ModelError::Runtime(format!("{}: {e}", p.display()));
    let builder = || Session::builder(env).map_err(rt)?.with_intra_threads(1).map_err(|e| rt(e.into()));
    let (session, used) = match ProviderChoice::from_env().map_err(ModelError::Runtime)? {
        ProviderChoice::Cpu => (builder()?.commit_from_file(&p).map_err(rt)?, "cpu".to_owned()),
        choice => match on_cuda(builder()?, choice) {
            (mut b, used) if used == "cuda" => match b.commit_from_file(&p) {
                Ok(s) => (s, used),
                // The device refused the session: the CPU takes it.
                Err(e) => (builder()?.commit_from_file(&p).map_err(rt)?, format!("cpu (cuda: {e})")),
            },
            (mut b, used) => (b.commit_from_file(&p).map_err(rt)?, used),
        },
    };
    PROVIDER.get_or_init(|| used);
    Ok(session)
}

/// `MST_ORT_EP=auto|cuda|cpu` (default `auto`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProviderChoice {
    Auto,
    Cuda,
    Cpu,
}

impl ProviderChoice {
    fn from_env() -> Result<ProviderChoice, String> {
        match std::env::var("MST_ORT_EP").as_deref() {
            Err(_) | Ok("" | "auto") => Ok(ProviderChoice::Auto),
            Ok("cuda") => Ok(ProviderChoice::Cuda),
            Ok("cpu") => Ok(ProviderChoice::Cpu),
            Ok(other) => Err(format!("MST_ORT_EP={other:?} is not auto, cuda or cpu")),
        }
    }
}

/// The provider the first session of this process ran on.
static PROVIDER: OnceLock<String> = OnceLock::new();

/// CUDA where this ONNX Runtime has it (the GPU build, `deploy/models.sh
/// --gpu`) and a device takes it; else the CPU, saying why.
/// Under `auto`, a CPU-only ONNX Runtime is simply the CPU.
fn on_cuda(
    builder: ort::session::builder::SessionBuilder,
    choice: ProviderChoice,
) -> (ort::session::builder::SessionBuilder, String) {
    use ort::ep::ExecutionProvider;
    match ort::ep::CUDA::is_available() {
        Ok(true) => {}
        Ok(false) if choice == ProviderChoice::Auto => return (builder, "cpu".into()),
        Ok(false) => return (builder, "cpu (cuda: this ONNX Runtime is not the GPU build)".into()),
        Err(e) => return (builder, format!("cpu (cuda: {e})")),
    }
    match builder.with_execution_providers([ort::ep::CUDA::default().build().error_on_failure()]) {
        Ok(b) => (b, "cuda".into()),
        Err(e) => {
            let why = format!("cpu (cuda: {e})");
            (e.recover(), why)
        }
    }
}

/// Which execution provider the OCR sessions run on: `cuda`, `cpu`, or
/// `cpu (…)` with why CUDA was not used; None before the first session.
pub fn execution_provider() -> Option<String> {
    PROVIDER.get().cloned()
}
