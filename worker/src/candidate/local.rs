//! What one refinement records: every loss term over time, the weights it
//! ran with, whether OCR was really on, and the before/after checks.

use crate::geom::Intersections;
use serde::{Deserialize, Serialize};

/// The loss terms at one iteration (unweighted values; `total` is weighted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocalLossSample {
    pub iteration: u32,
    pub total: f32,
    pub guide: f32,
    pub ocr: f32,
    pub collision_self: f32,
    pub collision_inter: f32,
    pub collision_pairs: u32,
    pub arap: f32,
    #[serde(default)]
    pub reach: f32,
}

/// Where the time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocalTimings {
    pub guide_ms: f64,
    pub ocr_ms: f64,
    pub collision_ms: f64,
    pub arap_ms: f64,
    pub optimise_ms: f64,
    /// The whole iteration loop.
    pub total_ms: f64,
}

/// Weights as used (0 where a term was switched off or unavailable).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UsedWeights {
    pub ocr: f32,
    pub collision: f32,
    pub inter: f32,
    pub arap: f32,
    #[serde(default)]
    pub reach: f32,
}

/// Whether the OCR term really ran.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OcrStatus {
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

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocalReport {
    /// "fill" or "sds".
    pub guidance: String,
    pub ocr: OcrStatus,
    /// Why the OCR term is unavailable (empty when it ran).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub ocr_note: String,
    pub weights: UsedWeights,
    pub iterations: u32,
    pub resolution: u32,
    /// Hull IoU with the mask at the local resolution, before and after.
    pub hull_iou_before: f32,
    pub hull_iou_after: f32,
    pub intersections_before: Intersections,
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
    pub control_points: u32,
    pub samples: u32,
    pub faces: u32,
    pub losses: Vec<LocalLossSample>,
    pub timings: LocalTimings,
}

/// One checked state of the refinement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub iteration: u32,
    pub hull_iou: f32,
    pub intersections: Intersections,
}
