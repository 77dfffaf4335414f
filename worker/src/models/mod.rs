//! Installed models: where they live and what is there.
//!
//! Models are set up offline by `deploy/models.sh` into a folder the engine
//! finds through `MST_MODELS` (default `./models`). Nothing is fetched at
//! run time; a missing model is reported with the script that installs it.

mod ocr;

#[cfg(test)]
pub(crate) use ocr::tests::test_models;
pub use ocr::{HEIGHT as OCR_HEIGHT, OcrModel};

use std::path::{Path, PathBuf};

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
