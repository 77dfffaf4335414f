//! The worker's calls into the engine: one stage of `pipeline` a task (one global
//! candidate, or one local refinement), on the input checked as `mst run` checks it.
//! Input errors here are not retryable (the server validated the same input at submit
//! time, so they are rare); a stop request from the callback is [`Failure::Stopped`].

use std::ops::ControlFlow;
use std::time::Instant;

use std::sync::Arc;

use mst_proto::{CandidateSummary, MaskRef, TaskKind, TaskPayload, TaskProgress};

use crate::candidate::{Candidate, Progress};
use crate::global::GlobalSettings;
use crate::input::{JobInput, MaskSource, ValidInput, WordInput};
use crate::local::{LocalSettings, RefineError};
use crate::pipeline;

pub struct Outcome {
    pub summary: CandidateSummary,
    pub candidate: serde_json::Value,
    pub notes: Vec<String>,
}

pub enum Failure {
    /// The progress callback asked to stop (cancel, lease lost, shutdown).
    Stopped,
    Error {
        message: String,
        retryable: bool,
    },
}

fn input(e: impl std::fmt::Display) -> Failure {
    Failure::Error { message: format!("Bad task input: {e}."), retryable: false }
}

/// The task's input as the engine takes it: the same parser and the same
/// checks the server ran at submit time.
fn job_input(p: &TaskPayload, mask_bytes: Option<&[u8]>) -> Result<ValidInput, Failure> {
    let word = WordInput::parse(&p.word, p.script.as_deref(), p.font.as_deref()).map_err(input)?;
    let mask = match (&p.mask, mask_bytes) {
        (MaskRef::Builtin { name }, _) => MaskSource::Shape(name.clone()),
        (MaskRef::Upload { .. }, Some(bytes)) => MaskSource::Upload(Arc::from(bytes)),
        (MaskRef::Upload { .. }, None) => return Err(input("the uploaded mask is missing")),
    };
    JobInput { word, mask }.validate(p.canvas).map_err(input)
}

/// Runs one task; `on_progress` returns false to stop.
pub fn execute(
    kind: TaskKind,
    p: &TaskPayload,
    mask_bytes: Option<&[u8]>,
    on_progress: &mut dyn FnMut(TaskProgress) -> bool,
) -> Result<Outcome, Failure> {
    let t = Instant::now();
    let job = job_input(p, mask_bytes)?;
    let mut cb = |pr: Progress| {
        if on_progress(TaskProgress { iteration: pr.iteration, total: pr.total, loss: pr.loss }) {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    };
    let candidate = match kind {
        TaskKind::Global => {
            let mut settings = GlobalSettings { resolution: p.canvas, ..GlobalSettings::default() };
            if let Some(it) = p.iterations {
                settings.iterations = it;
            }
            pipeline::global_candidate(&job.word, &job.mask, &settings, p.seed, &mut cb)
                .map_err(|_| Failure::Stopped)?
        }
        TaskKind::Local => {
            let s = LocalSettings::default();
            let value = p.candidate.clone().ok_or_else(|| input("a local task needs the global candidate"))?;
            let global: Candidate = serde_json::from_value(value).map_err(input)?;
            let fine = job.mask_at(s.resolution).map_err(input)?;
            match pipeline::refined_candidate(&job.word, &job.mask, &fine, &global, &s, &mut cb) {
                Ok(r) => r,
                Err(RefineError::Cancelled) => return Err(Failure::Stopped),
                Err(e) => return Err(Failure::Error { message: format!("{e}."), retryable: false }),
            }
        }
    };
    let summary = CandidateSummary {
        seed: p.seed,
        hull_iou: candidate.report.hull_iou,
        score: candidate.report.score,
        loss: candidate.report.losses.last().map(|l| l.total),
        elapsed_ms: t.elapsed().as_millis() as u64,
    };
    let candidate = serde_json::to_value(&candidate).map_err(|e| Failure::Error {
        message: format!("The candidate could not be encoded: {e}."),
        retryable: false,
    })?;
    Ok(Outcome { summary, candidate, notes: vec![] })
}
