//! The worker's calls into the engine: one global candidate, or one local refinement.
//! Input errors here are not retryable (the server validated the same input at submit
//! time, so they are rare); a stop request from the callback is [`Failure::Stopped`].

use std::ops::ControlFlow;
use std::time::Instant;

use mst_proto::{CandidateSummary, MaskRef, TaskKind, TaskPayload, TaskProgress};

use crate::candidate::Candidate;
use crate::global::GlobalSettings;
use crate::local::{LocalSettings, RefineError};
use crate::mask::Mask;
use crate::text::{FontRequest, Script, ShapedWord};

/// Whether this build's engine has a local level: the scheduler creates N local tasks
/// after culling only when it does.
pub const LOCAL_AVAILABLE: bool = true;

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

/// Runs one task; `on_progress` returns false to stop.
pub fn execute(
    kind: TaskKind,
    p: &TaskPayload,
    mask_bytes: Option<&[u8]>,
    on_progress: &mut dyn FnMut(TaskProgress) -> bool,
) -> Result<Outcome, Failure> {
    let script = match &p.script {
        Some(s) => Some(
            Script::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| input(format!("unknown script '{s}'")))?,
        ),
        None => None,
    };
    let font = p.font.clone().map(FontRequest::Named).unwrap_or_default();
    let word = crate::text::shape_word(&p.word, script, &font).map_err(input)?;
    let mut settings = GlobalSettings { resolution: p.canvas, ..GlobalSettings::default() };
    if let Some(it) = p.iterations {
        settings.iterations = it;
    }
    let mask = match (&p.mask, mask_bytes) {
        (MaskRef::Builtin { name }, _) => Mask::builtin(name, settings.resolution),
        (MaskRef::Upload { .. }, Some(bytes)) => Mask::from_bytes(bytes, settings.resolution),
        (MaskRef::Upload { .. }, None) => return Err(input("the uploaded mask is missing")),
    }
    .map_err(input)?;
    match kind {
        TaskKind::Global => global(&word, &mask, &settings, p.seed, on_progress),
        TaskKind::Local => {
            // The local level renders finer than the canvas: reload the mask at its
            // resolution (a clean edge, not an upscaled one).
            let s = LocalSettings::default();
            let fine = match (&p.mask, mask_bytes) {
                (MaskRef::Builtin { name }, _) => Mask::builtin(name, s.resolution),
                (_, Some(bytes)) => Mask::from_bytes(bytes, s.resolution),
                (_, None) => return Err(input("the uploaded mask is missing")),
            }
            .map_err(input)?;
            local(&word, &mask, &fine, &s, p, on_progress)
        }
    }
}

fn global(
    word: &ShapedWord,
    mask: &Mask,
    settings: &GlobalSettings,
    seed: u64,
    on_progress: &mut dyn FnMut(TaskProgress) -> bool,
) -> Result<Outcome, Failure> {
    let t = Instant::now();
    let mut cb = |pr: crate::global::Progress| {
        if on_progress(TaskProgress { iteration: pr.iteration, total: pr.total, loss: pr.loss }) {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    };
    let cand = crate::global::run(word, mask, settings, seed, &mut cb).map_err(|_| Failure::Stopped)?;
    // `global::run` scores its candidate already; recompute only if it did not.
    let hull_iou = if cand.report.hull_iou > 0.0 { cand.report.hull_iou } else { crate::cull::hull_iou(&cand, mask) };
    let loss = cand.report.losses.last().map(|l| l.total);
    let candidate = serde_json::to_value(&cand).map_err(|e| Failure::Error {
        message: format!("The candidate could not be encoded: {e}."),
        retryable: false,
    })?;
    Ok(Outcome {
        summary: CandidateSummary { seed, hull_iou, score: hull_iou, loss, elapsed_ms: t.elapsed().as_millis() as u64 },
        candidate,
        notes: vec![],
    })
}

/// Local refinement of `p.candidate` (the global candidate as JSON). The result is
/// scored on the canvas, like the global candidates it is ranked with; what the local
/// level did (OCR on or unavailable, crossings before and after) travels in its report.
fn local(
    word: &ShapedWord,
    mask: &Mask,
    fine: &Mask,
    s: &LocalSettings,
    p: &TaskPayload,
    on_progress: &mut dyn FnMut(TaskProgress) -> bool,
) -> Result<Outcome, Failure> {
    let t = Instant::now();
    let value = p.candidate.clone().ok_or_else(|| input("a local task needs the global candidate"))?;
    let cand: Candidate = serde_json::from_value(value).map_err(input)?;
    let mut cb = |pr: crate::global::Progress| {
        if on_progress(TaskProgress { iteration: pr.iteration, total: pr.total, loss: pr.loss }) {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    };
    let mut refined = match crate::local::refine(word, fine, &cand, s, p.seed, &mut cb) {
        Ok(r) => r,
        Err(RefineError::Cancelled) => return Err(Failure::Stopped),
        Err(e) => return Err(Failure::Error { message: format!("{e}."), retryable: false }),
    };
    refined.report.hull_iou = crate::cull::hull_iou(&refined, mask);
    let hull_iou = refined.report.hull_iou;
    let loss = refined.report.losses.last().map(|l| l.total);
    let candidate = serde_json::to_value(&refined).map_err(|e| Failure::Error {
        message: format!("The refined candidate could not be encoded: {e}."),
        retryable: false,
    })?;
    Ok(Outcome {
        summary: CandidateSummary {
            seed: p.seed,
            hull_iou,
            score: hull_iou,
            loss,
            elapsed_ms: t.elapsed().as_millis() as u64,
        },
        candidate,
        notes: vec![],
    })
}
