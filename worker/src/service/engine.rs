//! The worker's calls into the engine: one stage of `pipeline` a task (one global
//! candidate, or one local refinement), on the input checked as `mst run` checks it.
//! Input errors here are not retryable (the server validated the same input at submit
//! time, so they are rare: a worker lacking a font the server has, say) and carry the
//! API's client-error code, so the job fails at once with it; a stop request from the
//! callback is [`Failure::Stopped`].

use std::ops::ControlFlow;
use std::time::Instant;

use std::sync::Arc;

use mst_proto::{CandidateSummary, ErrorCode, MaskRef, PiecesSummary, TaskKind, TaskPayload, TaskProgress};

use super::codes::input_code;
use crate::candidate::{Candidate, Progress};
use crate::global::GlobalSettings;
use crate::input::{InputError, JobInput, MaskSource, ValidInput, WordInput};
use crate::local::{LocalSettings, RefineError};
use crate::mask::Mask;
use crate::pipeline;
use crate::render::Backend;

/// A task's result, as reported to the server.
pub struct Outcome {
    /// The figures the server ranks by.
    pub summary: CandidateSummary,
    /// The whole candidate (outlines and report), as JSON.
    pub candidate: serde_json::Value,
    /// Warnings for the task's audit (e.g. the OCR term unavailable).
    pub notes: Vec<String>,
}

/// Why a task did not produce a result.
pub enum Failure {
    /// The progress callback asked to stop (cancel, lease lost, shutdown).
    Stopped,
    /// It failed.
    Error {
        /// A sentence for the job's error.
        message: String,
        /// Whether another attempt could succeed.
        retryable: bool,
        /// The client-error code when the job's input is what cannot run.
        code: Option<ErrorCode>,
    },
}

/// A malformed task (not the client's doing): not retryable, no client code.
fn malformed(e: impl std::fmt::Display) -> Failure {
    Failure::Error { message: format!("Bad task: {e}."), retryable: false, code: None }
}

/// The job's input does not run here: the client's code, so the job fails at once.
fn refused(e: InputError) -> Failure {
    Failure::Error {
        message: format!("The job's input cannot run: {e}."),
        retryable: false,
        code: Some(input_code(&e)),
    }
}

/// The task's input as the engine takes it: the same parser and the same
/// checks the server ran at submit time. `stored` are the server's canvases of an
/// uploaded mask (`(size, PNG)`), taken as they are.
fn job_input(p: &TaskPayload, stored: &[(u32, Vec<u8>)]) -> Result<ValidInput, Failure> {
    let word = WordInput::parse(&p.word, p.script.as_deref(), p.font.as_deref()).map_err(refused)?;
    let mask = match &p.mask {
        MaskRef::Builtin { name } => MaskSource::Shape(name.clone()),
        MaskRef::Stored { .. } if stored.is_empty() => return Err(malformed("the stored mask is missing")),
        MaskRef::Stored { dropped_specks, .. } => {
            // The canvases hold only what was kept; the server counted what it dropped.
            let masks: Result<Vec<Mask>, _> = stored
                .iter()
                .map(|(size, png)| {
                    Mask::from_canvas_png(png, *size).map(|m| Mask { dropped_specks: *dropped_specks, ..m })
                })
                .collect();
            MaskSource::Binarised(Arc::from(masks.map_err(malformed)?))
        }
    };
    JobInput { word, mask }.validate(p.canvas).map_err(refused)
}

/// Runs one task; `on_progress` returns false to stop.
pub fn execute(
    kind: TaskKind,
    p: &TaskPayload,
    stored: &[(u32, Vec<u8>)],
    backend: Backend,
    on_progress: &mut dyn FnMut(TaskProgress) -> bool,
) -> Result<Outcome, Failure> {
    let t = Instant::now();
    let job = job_input(p, stored)?;
    let mut cb = |pr: Progress| {
        if on_progress(TaskProgress { iteration: pr.iteration, total: pr.total, loss: pr.loss }) {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    };
    let candidate = match kind {
        TaskKind::Global => {
            let mut settings = GlobalSettings { resolution: p.canvas, backend, ..GlobalSettings::default() };
            if let Some(it) = p.iterations {
                settings.iterations = it;
            }
            pipeline::global_candidate(&job.word, &job.mask, &settings, p.seed, &mut cb)
                .map_err(|_| Failure::Stopped)?
        }
        TaskKind::Local => {
            let s = LocalSettings { backend, ..LocalSettings::default() };
            let value = p.candidate.clone().ok_or_else(|| malformed("a local task needs the global candidate"))?;
            let global: Candidate = serde_json::from_value(value).map_err(malformed)?;
            let fine = job.mask_at(s.resolution).map_err(|e| refused(e.into()))?;
            match pipeline::refined_candidate(&job.word, &job.mask, &fine, &global, &s, &mut cb) {
                Ok(r) => r,
                Err(RefineError::Cancelled) => return Err(Failure::Stopped),
                Err(e) => return Err(Failure::Error { message: format!("{e}."), retryable: false, code: None }),
            }
        }
    };
    // A GPU asked for and not used says so in the task's audit.
    let rendered = candidate.report.local.as_ref().map_or(&candidate.report.backend, |l| &l.backend);
    let mut notes = Vec::new();
    if backend != Backend::Cpu && rendered.starts_with("cpu (") {
        notes.push(format!("rendered on the {rendered}"));
    }
    if let Some(ep) = crate::models::execution_provider().filter(|ep| ep.starts_with("cpu (")) {
        notes.push(format!("OCR on the {ep}"));
    }
    let summary = CandidateSummary {
        seed: p.seed,
        hull_iou: candidate.report.hull_iou,
        score: candidate.report.score,
        legibility: candidate.report.legibility,
        widest: candidate.report.widest,
        lean: candidate.report.most_lean(),
        loss: candidate.report.losses.last().map(|l| l.total),
        elapsed_ms: t.elapsed().as_millis() as u64,
        pieces: candidate.report.pieces.map(|p| PiecesSummary {
            used: p.used,
            left_out: p.left_out,
            dropped_specks: p.dropped_specks,
        }),
    };
    let candidate = serde_json::to_value(&candidate).map_err(|e| Failure::Error {
        message: format!("The candidate could not be encoded: {e}."),
        retryable: false,
        code: None,
    })?;
    Ok(Outcome { summary, candidate, notes })
}
