//! Installed models: where they live and what is there.
//!
//! Models are set up offline by `deploy/models.sh` into a folder the engine
//! finds through `MST_MODELS` (default `./models`). Nothing is fetched at
//! run time; a missing model is reported with the script that installs it.

use std::path::PathBuf;

/// The script that installs the models.
pub const SETUP_SCRIPT: &str = "deploy/models.sh";

/// `$MST_MODELS`, or `./models`.
pub fn models_dir() -> PathBuf {
    std::env::var_os("MST_MODELS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("models"))
}
