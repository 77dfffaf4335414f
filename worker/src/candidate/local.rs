//! What one refinement records: every loss term over time, the weights it
//! ran with, whether OCR was really on, and the before/after checks.

use crate::geom::Intersections;
use serde::{Deserialize, Serialize};

/// The loss terms at one iteration (unweighted values; `total` is weighted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocalLossSample {
    /// The iteration sampled.
    pub iteration: u32,
    /// The weighted sum of the terms.
    pub total: f32,
    /// Semantic guidance (fill of the mask at the local resolution).
    pub guide: f32,
    /// OCR feature distance to the undeformed glyphs (0 where OCR is off).
    pub ocr: f32,
    /// Collision of a glyph's contours with themselves.
    pub collision_self: f32,
    /// Collision between neighbouring glyphs.
    pub collision_inter: f32,
    /// Pairs of segments closer than the collision margin.
    pub collision_pairs: u32,
    /// As-rigid-as-possible distortion of the glyph meshes.
    pub arap: f32,
    /// Pull of uncovered mask parts towards the nearest outline (`local::reach`).
    #[serde(default)]
    pub reach: f32,
    /// The word's text line read back (`local::LineRead`, per character).
    #[serde(default)]
    pub line: f32,
    /// Each glyph's blurred ink against the refinement's start (`loss::Tone`).
    #[serde(default)]
    pub tone: f32,
}

/// Where the time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocalTimings {
    /// The guidance term (render and its gradient).
    pub guide_ms: f64,
    /// The OCR term (ONNX Runtime).
    pub ocr_ms: f64,
    /// Both collision terms.
    pub collision_ms: f64,
    /// The ARAP term.
    pub arap_ms: f64,
    /// The tone term.
    #[serde(default)]
    pub tone_ms: f64,
    /// Adam steps.
    pub optimise_ms: f64,
    /// Checkpoints: hull IoU, crossings and legibility.
    #[serde(default)]
    pub check_ms: f64,
    /// The whole iteration loop.
    pub total_ms: f64,
}

/// Weights as used (0 where a term was switched off or unavailable).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UsedWeights {
    /// λ_OCR.
    pub ocr: f32,
    /// λ of a glyph's self-collision.
    pub collision: f32,
    /// λ of the collision between glyphs.
    pub inter: f32,
    /// λ_ARAP.
    pub arap: f32,
    /// λ_reach.
    #[serde(default)]
    pub reach: f32,
    /// λ_line.
    #[serde(default)]
    pub line: f32,
    /// λ_tone.
    #[serde(default)]
    pub tone: f32,
}

/// Whether the OCR term really ran.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OcrStatus {
    /// Ran with the installed models.
    On,
    /// Switched off (an ablation).
    #[default]
    Off,
    /// No models installed (see `ocr_note`).
    Unavailable,
    /// ONNX Runtime returned an error (see `ocr_note`).
    Failed,
}

impl std::fmt::Display for OcrStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            OcrStatus::On => "on",
            OcrStatus::Off => "off",
            OcrStatus::Unavailable => "unavailable",
            OcrStatus::Failed => "failed",
        })
    }
}

/// What one refinement did, and the checks before and after it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocalReport {
    /// "fill" or "sds".
    pub guidance: String,
    /// The renderer the guidance ran on (see `CandidateReport::backend`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub backend: String,
    /// Whether the OCR term ran.
    pub ocr: OcrStatus,
    /// Why the OCR term is unavailable (empty when it ran).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub ocr_note: String,
    /// The ONNX Runtime execution provider the OCR sessions ran on (see
    /// `models::execution_provider`); empty when none ran.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub ocr_provider: String,
    /// The weights it ran with.
    pub weights: UsedWeights,
    /// Whether the fill and reach pulled only where the word's hull missed
    /// the mask (`LocalSettings::hull_guided`).
    #[serde(default)]
    pub hull_guided: bool,
    /// Iterations run.
    pub iterations: u32,
    /// Side of the canvas it rendered at.
    pub resolution: u32,
    /// Hull IoU with the mask at the local resolution, before refining.
    pub hull_iou_before: f32,
    /// Hull IoU with the mask at the local resolution, of the kept outlines.
    pub hull_iou_after: f32,
    /// Crossings of the input outlines.
    pub intersections_before: Intersections,
    /// Crossings of the kept outlines.
    pub intersections_after: Intersections,
    /// Folds (self-crossing loops of a contour) cut off before refining
    /// (see `local::untangle`).
    #[serde(default)]
    pub loops_cut: u32,
    /// Collapsed contours that crossed their own glyph, dropped before refining.
    #[serde(default)]
    pub contours_dropped: u32,
    /// The iteration whose outlines were kept (see `LocalSettings::check_every`).
    pub kept_iteration: u32,
    /// Every checkpoint: iteration, hull IoU, crossings.
    pub checkpoints: Vec<Checkpoint>,
    /// Bézier control points optimised.
    pub control_points: u32,
    /// Outline samples the collision and reach terms use.
    pub samples: u32,
    /// Triangles of the ARAP meshes.
    pub faces: u32,
    /// Loss terms every few iterations.
    pub losses: Vec<LocalLossSample>,
    /// Where the time went.
    pub timings: LocalTimings,
}

/// One checked state of the refinement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The iteration checked.
    pub iteration: u32,
    /// Hull IoU at the local resolution.
    pub hull_iou: f32,
    /// The word's legibility on these outlines (see `legibility::measure`);
    /// None where the recognizer does not read the script.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legibility: Option<f32>,
    /// The largest factor by which a glyph grew wider or narrower for its
    /// height than the font's (see `legibility::widest`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub widest: Option<f32>,
    /// Crossings of the outlines (one with any is kept only where every
    /// checkpoint has some: see `cull::flawed`).
    pub intersections: Intersections,
    /// The smallest gap between neighbouring glyphs, pixels at 256² (see
    /// `spacing::min_gap`); None for a single glyph.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_gap: Option<f32>,
}
