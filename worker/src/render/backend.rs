//! Which renderer a process uses: the choice a person makes (`--backend`)
//! and what it resolved to.

use serde::{Deserialize, Serialize};
use std::fmt;

/// `--backend auto|cpu|wgpu`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// A real GPU adapter (discrete or integrated) when there is one, else
    /// the CPU. A software adapter such as lavapipe is never picked here.
    Auto,
    /// tiny-skia on the CPU.
    #[default]
    Cpu,
    /// wgpu on the best adapter there is, a software one included: for
    /// testing on machines without a GPU.
    Wgpu,
}

impl Backend {
    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Cpu => "cpu",
            Backend::Wgpu => "wgpu",
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Backend {
    type Err = String;

    fn from_str(s: &str) -> Result<Backend, String> {
        match s {
            "auto" => Ok(Backend::Auto),
            "cpu" => Ok(Backend::Cpu),
            "wgpu" => Ok(Backend::Wgpu),
            other => Err(format!("unknown backend {other:?}: use auto, cpu or wgpu")),
        }
    }
}
