//! The local level: the best global candidates refined at the level of their
//! outline control points,
//! `L_loc = L_guide + λ_OCR L_OCR + λ_coll L_coll + λ_ARAP L_ARAP`.
//!
//! The global level can only bend whole glyphs through a lattice; here every
//! control point moves (long segments are split first for more freedom), so
//! the structural terms must keep each character legible: collision keeps
//! strokes apart, ARAP keeps strokes their width, OCR keeps the recogniser's
//! view of each glyph.
//!
//! Scale of the terms (the λ are the paper's; what they multiply is ours):
//! `L_guide` is the fill loss, a mean over the canvas pixels; collision and
//! ARAP are sums over a glyph's pairs / faces averaged over the glyphs (a
//! mean over thousands of faces let the fill term blow glyphs into blobs);
//! OCR is the mean feature MSE over glyph crops. The control-point gradient
//! is smoothed along each contour before Adam (edge sampling is noisy from
//! one point to the next), per-point steps after it, and the result is the
//! best crossing-free checkpoint by the ranking key (see
//! [`LocalSettings::check_every`]).
//!
//! Not in the paper: a reach term pulls the parts of the silhouette no edge
//! is near, and (hull-guided) the fill and reach pull only where the word's
//! concave hull misses the mask, which is what the silhouette is judged by;
//! Korean is held to its tone as at the global level.
//!
//! Before refining, the folds the global level left (a contour crossing
//! itself in a small loop, a collapsed contour crossing its own glyph) are
//! cut off ([`untangle`]): no gradient of these terms can undo them.

mod arap;
mod collision;
mod guidance;
mod line_read;
mod ocr;
mod points;
mod problem;
mod reach;
pub mod untangle;

pub use arap::arap;
pub use collision::{Collision, CollisionValue, seg_distance};
pub use guidance::{FillGuidance, Guidance, GuidanceKind, Sds};
pub use line_read::LineRead;
pub use ocr::{OcrCrops, OcrLoss};
pub use points::{ControlPoints, Ring};
pub use problem::Problem;
pub use reach::{Reach, ReachValue};

use crate::candidate::Candidate;
use crate::candidate::Progress;
use crate::mask::Mask;
use crate::render::Backend;
use crate::text::{Script, ShapedWord};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// The weights of `L_loc`. `ocr: None` takes the per-script default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LocalWeights {
    pub ocr: Option<f32>,
    pub collision: f32,
    /// `λ_inter` inside `L_coll = L_self + λ_inter L_inter`.
    pub inter: f32,
    pub arap: f32,
    /// `L_reach` (see [`Reach`]); `None` takes the per-script default, 0 is
    /// the paper's `L_loc`.
    pub reach: Option<f32>,
    /// `L_line` (see [`LineRead`]): the word read as one text line; 0 is off.
    pub line: f32,
    /// `L_tone` (`loss::Tone`, as at the global level): each glyph's blurred
    /// ink stays where the refinement's start put it inside the glyph's box.
    /// `None` takes the per-script default ([`tone_weight`]); 0 is off.
    pub tone: Option<f32>,
    /// The tone error a glyph may reach before it costs.
    pub tone_free: f32,
}

impl Default for LocalWeights {
    fn default() -> Self {
        LocalWeights {
            ocr: None,
            collision: 1.0,
            inter: 1.0,
            arap: 0.5,
            reach: None,
            line: 0.0,
            tone: None,
            tone_free: 0.0,
        }
    }
}

/// λ_OCR by script: the paper's 0.2 for Chinese and Korean (dense strokes,
/// where feature matching would fight every deformation), 0.4 elsewhere
/// (the middle of its 0.3–0.6).
pub fn ocr_weight(script: Script) -> f32 {
    match script {
        Script::Chinese | Script::Korean => 0.2,
        _ => 0.4,
    }
}

/// λ_reach by script: 8 with the hull-guided fill and a 4 px dead zone for
/// Latin, Chinese, Japanese and Korean, where the refinement then brought in
/// the silhouette's parts (local gain +0.010 → +0.037 on the suite's Latin,
/// Chinese and Japanese entries, +0.015 → +0.039 on held-out ones) while
/// PP-OCR read every final and tesseract about as much as before; 0 for
/// Arabic, whose joined runs tesseract read less of when pulled (see
/// `docs/method.md`).
pub fn reach_weight(script: Script) -> f32 {
    match script {
        Script::Arabic => 0.0,
        _ => 8.0,
    }
}

/// Whether the fill and reach pull only where the word's hull misses the
/// mask ([`LocalSettings::hull_guided`]), by script: wherever the reach
/// term is on.
pub fn hull_guided_for(script: Script) -> bool {
    reach_weight(script) > 0.0
}

/// λ_tone of the local level by script: 30 for Korean, whose syllables the
/// reach term otherwise pulls apart (held to their tone, tesseract read as
/// much as before on the suite); 0 elsewhere, where it changed nothing
/// measurable (Latin, Chinese, Japanese) or could not hold the reads
/// (Arabic).
pub fn tone_weight(script: Script) -> f32 {
    match script {
        Script::Korean => 30.0,
        _ => 0.0,
    }
}

/// Adam's step normalisation by script: shared over the word for Latin,
/// Chinese and Japanese (smooth edges; the hull rose on the suite and on
/// held-out words), per point for Korean and Arabic, where the word's shared
/// moment left the glyphs almost where they were and tesseract read less of
/// them than after the per-point refinement (see `docs/method.md`).
pub fn step_norm_for(script: Script) -> StepNorm {
    match script {
        Script::Latin | Script::Chinese | Script::Japanese => StepNorm::Word,
        _ => StepNorm::Point,
    }
}

/// Settings of one refinement. The paper's iterations and λ, but not all its
/// defaults: fill guidance instead of SDS, terms summed per glyph, smoothed
/// gradients, crossing-free checkpoints (see `docs/method.md`, "Where this
/// project departs from the paper").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LocalSettings {
    pub iterations: u32,
    /// Side of the square canvas the refinement renders at (the global
    /// canvas ×2 by default: details the global level could not see).
    pub resolution: u32,
    pub weights: LocalWeights,
    pub guidance: GuidanceKind,
    /// Ablation switches.
    pub ocr: bool,
    pub collision: bool,
    pub arap: bool,
    /// Evaluate the OCR term every this many iterations (its gradient is
    /// reused in between).
    pub ocr_every: u32,
    /// The share of the font's glyph (fitted to the glyph's box at the
    /// start) in the OCR term's reference; 0 is the paper's (the start).
    /// Off: at 1 the pipeline's reader's feature distance fell, but
    /// tesseract read about as much as before (`docs/method.md`).
    pub ocr_font_share: f32,
    /// Evaluate the line read term every this many iterations (a text line
    /// costs about four glyph batches; its gradient is reused in between).
    pub line_every: u32,
    /// Adam step for control points, in local-resolution pixels.
    pub learning_rate: f32,
    /// Which control points share Adam's second moment (see [`StepNorm`]);
    /// `None` takes the per-script default ([`step_norm_for`]).
    pub step_norm: Option<StepNorm>,
    /// The fill and reach pull only where the word's concave hull misses
    /// the mask: inside the hull (the gaps between glyphs, the counters)
    /// the mask counts as covered, since the silhouette is judged by the
    /// hull, not the ink. Off is the paper's fill over every pixel.
    /// `None` takes the per-script default ([`hull_guided_for`]).
    pub hull_guided: Option<bool>,
    /// Recompute that hull every this many iterations.
    pub hull_every: u32,
    /// Segments longer than this (local pixels) are split before refining.
    pub max_segment_px: f32,
    /// Outline samples per segment: collision segments and mesh vertices.
    pub samples_per_segment: usize,
    /// Rounds of gradient smoothing along each contour (see
    /// [`ControlPoints::smooth`]); 0 is the raw gradient.
    pub smooth_passes: u32,
    /// Rounds of the same smoothing applied to each step after Adam, where
    /// steps are normalised per point (0: none). Adam divides each coordinate
    /// by its own second moment, so a smoothed gradient still gives a ragged
    /// step there; normalised over a glyph or the word, the step is already
    /// in proportion to the smoothed gradient.
    pub step_smooth_passes: u32,
    /// `L_reach`'s dead zone, local pixels: mask farther than this from the
    /// word pulls it.
    pub reach_px: f32,
    /// Spacing of `L_reach`'s mask points, local pixels.
    pub reach_stride: u32,
    /// Width of the Gaussian `L_reach`'s pull is spread over, local pixels.
    pub reach_spread_px: f32,
    /// Collision threshold τ, local pixels.
    pub tau_px: f32,
    /// Samples within this many steps on one contour are neighbours.
    pub exclude: u32,
    pub record_every: u32,
    /// At the start, every this many iterations and at the end the outlines
    /// are checked (hull IoU, legibility, exact crossing count, gaps) and kept
    /// as a checkpoint; the result is the checkpoint with the best ranking key
    /// less its flaws, `cull::flawed`: crossing-free first, then neighbours
    /// apart (0: the last iterate, unchecked).
    pub check_every: u32,
    /// Hull evaluations of a placement of the refined word as one, moved and
    /// scaled onto the mask's hull as the global level places its candidates
    /// (`global::place_on_hull`; 0: none). The refinement reaches into the
    /// parts and changes where the word fits best, and Korean, which the
    /// global level does not place, is placed here, after its refinement.
    pub place_evaluations: usize,
    /// The renderer this process runs on (see `GlobalSettings::backend`).
    #[serde(skip)]
    pub backend: Backend,
}

impl Default for LocalSettings {
    fn default() -> Self {
        LocalSettings {
            iterations: 500,
            resolution: 512,
            weights: LocalWeights::default(),
            guidance: GuidanceKind::Fill,
            ocr: true,
            collision: true,
            arap: true,
            ocr_every: 25,
            ocr_font_share: 0.0,
            line_every: 50,
            learning_rate: 0.05,
            step_norm: None,
            hull_guided: None,
            hull_every: 25,
            max_segment_px: 12.0,
            samples_per_segment: 3,
            smooth_passes: 4,
            step_smooth_passes: 16,
            reach_px: 4.0,
            reach_stride: 4,
            reach_spread_px: 24.0,
            tau_px: 9.0,
            exclude: 2,
            record_every: 5,
            check_every: 100,
            place_evaluations: 60,
            backend: Backend::Cpu,
        }
    }
}

/// How Adam normalises the control points' steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepNorm {
    /// Each coordinate by its own second moment: every point moves about
    /// `learning_rate` whatever its gradient's size, so points with a small,
    /// noisy gradient wander and the outlines turn ragged.
    #[default]
    Point,
    /// By the glyph's mean second moment: a glyph's points move in
    /// proportion to their gradients.
    Glyph,
    /// By the word's: edges stay smooth, and a glyph the guidance barely
    /// pulls barely moves.
    Word,
}

/// Why a refinement did not produce a result.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RefineError {
    #[error("the refinement was cancelled")]
    Cancelled,
    #[error(
        "sds guidance needs diffusion models in $MST_MODELS ({models}); none are installed (use the fill guidance)"
    )]
    SdsUnavailable { models: String },
    #[error("the local level cannot start: {0}")]
    Setup(String),
}

/// Refines candidate `c` (outlines in its canvas frame) for `mask`. The mask
/// should be loaded at `s.resolution` (the CLI reloads it); another size is
/// resampled (nearest pixel). `seed` drives the guidance's noise (SDS; the
/// fill guidance is deterministic). The result is in `c`'s canvas frame.
pub fn refine(
    word: &ShapedWord,
    mask: &Mask,
    c: &Candidate,
    s: &LocalSettings,
    seed: u64,
    on_progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Candidate, RefineError> {
    let _ = seed;
    let (mut ocr, note) = if s.ocr { load_ocr() } else { (None, String::new()) };
    if let Some(o) = ocr.as_mut().filter(|_| s.ocr_font_share > 0.0) {
        o.set_font_reference(word.glyphs.iter().map(|g| g.outline.clone()).collect(), s.ocr_font_share);
    }
    let mut problem = Problem::new(word, mask, c, s, ocr)?;
    problem.set_ocr_note(note);
    for it in 0..s.iterations {
        let loss = problem.step(it);
        if on_progress(Progress { iteration: it + 1, total: s.iterations, loss }).is_break() {
            return Err(RefineError::Cancelled);
        }
    }
    Ok(problem.finish())
}

/// The OCR term when its models are installed, else None and why.
pub fn load_ocr() -> (Option<Box<dyn OcrLoss>>, String) {
    match crate::models::OcrModel::pooled_default() {
        Ok(m) => (Some(Box::new(OcrCrops::new(m))), String::new()),
        Err(e) => (None, e.to_string()),
    }
}

/// Nearest-pixel resampling of a square 0/1 mask.
fn resample(data: &[u8], from: u32, to: u32) -> Vec<u8> {
    let mut out = vec![0u8; (to * to) as usize];
    for y in 0..to {
        let sy = (y * from / to).min(from - 1);
        for x in 0..to {
            let sx = (x * from / to).min(from - 1);
            out[(y * to + x) as usize] = data[(sy * from + sx) as usize];
        }
    }
    out
}

#[cfg(test)]
mod tests;
