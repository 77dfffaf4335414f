//! Installed models: where they live and what is there.
//!
//! Models are set up offline by `deploy/models.sh` into a folder the engine
//! finds through `MST_MODELS` (default `./models`). Nothing is fetched at
//! run time; a missing model is reported with the script that installs it.

mod ocr;
mod recognizer;

pub use ocr::{HEIGHT as OCR_HEIGHT, OcrModel};
pub use recognizer::{Reading, TextRecognizer};

use ort::session::Session;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The script that installs the models.
pub const SETUP_SCRIPT: &str = "deploy/models.sh";

/// `$MST_MODELS`, or `./models`.
pub fn models_dir() -> PathBuf {
    std::env::var_os("MST_MODELS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("models"))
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
/// candidates in parallel, one per core).
fn open_session(dir: &Path, name: &str) -> Result<Session, ModelError> {
    let env = runtime(dir)?;
    let p = dir.join(name);
    if !p.exists() {
        return Err(ModelError::missing(&p));
    }
    let rt = |e: ort::Error| ModelError::Runtime(format!("{}: {e}", p.display()));
    Session::builder(env).map_err(rt)?.with_intra_threads(1).map_err(|e| rt(e.into()))?.commit_from_file(&p).map_err(rt)
}
