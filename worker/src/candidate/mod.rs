//! The engine's vocabulary: a candidate (the deformed glyphs one global or
//! local run produced), the figures that describe it, and the progress a
//! long stage reports. This is what travels from workers to the server and
//! what every exporter reads; it depends on nothing but `geom`.

mod local;

pub use local::{Checkpoint, LocalLossSample, LocalReport, LocalTimings, OcrStatus, UsedWeights};

use crate::geom::Outline;
use serde::{Deserialize, Serialize};

/// Reported by a long stage (global run, refinement) every iteration.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Iterations done so far.
    pub iteration: u32,
    /// Iterations the stage will run.
    pub total: u32,
    /// The weighted total loss at this iteration.
    pub loss: f32,
}

/// One glyph in the canvas frame (pixels, y down), with the character(s) it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedGlyph {
    /// The character cluster this glyph draws.
    pub text: String,
    /// Its deformed outline.
    pub outline: Outline,
}

/// One arrangement of the word in the mask: what a global run or a refinement
/// produced, with its figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The seed of the global run it comes from (a refinement keeps it).
    pub seed: u64,
    /// Side of the square canvas the outlines are drawn in (the mask's).
    pub canvas: u32,
    /// Glyphs in reading order.
    pub glyphs: Vec<PlacedGlyph>,
    /// How well it fits and reads, and what the run did.
    pub report: CandidateReport,
}

/// The loss terms at one iteration (unweighted values).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LossSample {
    /// The iteration sampled.
    pub iteration: u32,
    /// The weighted sum of the terms.
    pub total: f32,
    /// Mask fill (uncovered mask and ink outside it).
    pub fill: f32,
    /// Reading order of the glyphs' centres.
    pub order: f32,
    /// Evenness of the glyphs' areas.
    pub uniformity: f32,
    /// Ink shared by neighbouring glyphs.
    pub overlap: f32,
    /// Distortion of the lattice cells (the Jacobian term).
    pub jacobian: f32,
}

/// Where the time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Rasterising the glyphs (forward).
    pub render_ms: f64,
    /// Edge-sampled gradients (backward).
    pub backward_ms: f64,
    /// Evaluating the loss terms and their gradients.
    pub losses_ms: f64,
    /// Adam steps and the lattice/mesh updates.
    pub optimise_ms: f64,
    /// Scoring the result (hull IoU, legibility).
    pub cull_ms: f64,
}

/// The figures of one candidate.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CandidateReport {
    /// Concave-hull IoU with the mask (on the candidate's canvas).
    pub hull_iou: f32,
    /// The ranking key every stage sorts by (see `cull::score`): culling,
    /// the best result of `mst run` and `mst eval`, and the service's results.
    #[serde(default)]
    pub score: f32,
    /// How likely the recognizer reads the word on this candidate's text line,
    /// per character (0 to 1; see `legibility::measure`); None where it does
    /// not read the script or is not installed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legibility: Option<f32>,
    /// The largest factor by which a glyph grew wider or narrower for its
    /// height than the font's (see `legibility::widest`); None where not
    /// measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub widest: Option<f32>,
    /// Whether `legibility` was measured already (the global level reads its
    /// kept checkpoint), so the pipeline need not read it again.
    #[serde(skip)]
    pub read: bool,
    /// Plain pixel IoU of the rendered word with the mask.
    pub pixel_iou: f32,
    /// Each glyph's area over its area in the initial layout.
    pub area_ratios: Vec<f32>,
    /// Each glyph's largest IoU with any other glyph.
    pub overlaps: Vec<f32>,
    /// Each glyph's turn from upright after the global level, degrees (its
    /// mesh faces' mean rotation; positive is clockwise on screen).
    #[serde(default)]
    pub tilts: Vec<f32>,
    /// Each glyph's lean after the global level, degrees: the larger of its
    /// horizontal's turn and its vertical's slant (see `loss::mean_lean`).
    #[serde(default)]
    pub leans: Vec<f32>,
    /// Loss terms every few iterations.
    pub losses: Vec<LossSample>,
    /// Iterations the global run made.
    pub iterations: u32,
    /// The iteration whose outlines the global run kept: its best checkpoint
    /// by the ranking key (see `GlobalSettings::check_every`).
    #[serde(default)]
    pub kept_iteration: u32,
    /// Whether the run started gently (see `GlobalSettings::for_candidate`).
    #[serde(default)]
    pub gentle_start: bool,
    /// Where the global run's time went.
    pub timings: Timings,
    /// What the local level did, for refined candidates only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local: Option<LocalReport>,
    /// How the mask's pieces were used; absent when the mask is one piece and
    /// no speck was dropped (the word in one piece, as always).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pieces: Option<PiecesReport>,
    /// The renderer the global level ran on: `cpu`, `wgpu: <adapter>`, or
    /// `cpu (…)` saying why a GPU asked for was not used.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub backend: String,
}

/// How a word was laid across a mask in several pieces (see `mask::PIECE_SHARE`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PiecesReport {
    /// Pieces that hold glyphs.
    pub used: u32,
    /// Pieces that got none: the smallest, when there are more pieces than glyphs, and any
    /// under half the mean area per glyph (see `global::MIN_SHARE_OF_A_GLYPH`).
    pub left_out: u32,
    /// Specks of the source image dropped before fitting (for a service job, as the
    /// server counted them at submit: its stored canvases hold only what was kept).
    pub dropped_specks: u32,
}

impl CandidateReport {
    /// The largest of [`CandidateReport::leans`], degrees; None when not recorded.
    pub fn most_lean(&self) -> Option<f32> {
        self.leans.iter().map(|l| l.abs()).reduce(f32::max)
    }
}

impl Candidate {
    /// The glyphs' outlines, in reading order.
    pub fn outlines(&self) -> impl Iterator<Item = &Outline> {
        self.glyphs.iter().map(|g| &g.outline)
    }
}
