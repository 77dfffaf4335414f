//! The worker's calls into the engine: one global candidate, or one local refinement.
//!
//! TEMPORARY STUB until `mst::global` lands on main: simulates iterations.

use mst_proto::{CandidateSummary, TaskKind, TaskPayload, TaskProgress};

/// Whether this build's engine has a local level (`mst::local::refine`).
// TODO(local level): set true and fill `local()` when `mst::local` lands on main.
pub const LOCAL_AVAILABLE: bool = false;

pub struct Outcome {
    pub summary: CandidateSummary,
    pub candidate: serde_json::Value,
    pub notes: Vec<String>,
}

pub enum Failure {
    /// The progress callback asked to stop (cancel, lease lost, shutdown).
    Stopped,
    Error { message: String, retryable: bool },
}

/// Runs one task; `on_progress` returns false to stop.
pub fn execute(
    kind: TaskKind,
    p: &TaskPayload,
    _mask: Option<&[u8]>,
    on_progress: &mut dyn FnMut(TaskProgress) -> bool,
) -> Result<Outcome, Failure> {
    let _ = kind;
    let total = p.iterations.unwrap_or(500);
    let t = std::time::Instant::now();
    for i in 0..total {
        std::thread::sleep(std::time::Duration::from_millis(5));
        if !on_progress(TaskProgress { iteration: i + 1, total, loss: 1.0 / (i + 1) as f32 }) {
            return Err(Failure::Stopped);
        }
    }
    let iou = 0.5 + (p.seed % 7) as f32 / 20.0;
    Ok(Outcome {
        summary: CandidateSummary { seed: p.seed, hull_iou: iou, score: iou, loss: Some(0.1), elapsed_ms: t.elapsed().as_millis() as u64 },
        candidate: serde_json::json!({ "seed": p.seed, "stub": true }),
        notes: vec![],
    })
}
