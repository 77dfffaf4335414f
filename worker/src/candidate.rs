//! A candidate: the deformed glyphs one global (or local) run produced, and
//! the figures that describe it. This is what travels from workers to the
//! server and what every exporter reads.

use crate::geom::Outline;
use serde::{Deserialize, Serialize};

/// One glyph in the canvas frame (pixels, y down), with the character(s) it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedGlyph {
    pub text: String,
    pub outline: Outline,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub seed: u64,
    /// Side of the square canvas the outlines are drawn in (the mask's).
    pub canvas: u32,
    /// Glyphs in reading order.
    pub glyphs: Vec<PlacedGlyph>,
    pub report: CandidateReport,
}

/// The loss terms at one iteration (unweighted values).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LossSample {
    pub iteration: u32,
    pub total: f32,
    pub fill: f32,
    pub order: f32,
    pub uniformity: f32,
    pub overlap: f32,
    pub jacobian: f32,
}

/// Where the time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    pub render_ms: f64,
    pub backward_ms: f64,
    pub losses_ms: f64,
    pub optimise_ms: f64,
    pub cull_ms: f64,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CandidateReport {
    /// Concave-hull IoU with the mask: the culling score.
    pub hull_iou: f32,
    /// Plain pixel IoU of the rendered word with the mask.
    pub pixel_iou: f32,
    /// Each glyph's area over its area in the initial layout.
    pub area_ratios: Vec<f32>,
    /// Each glyph's largest IoU with any other glyph.
    pub overlaps: Vec<f32>,
    /// Loss terms every few iterations.
    pub losses: Vec<LossSample>,
    pub iterations: u32,
    pub timings: Timings,
    /// What the local level did, for refined candidates only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local: Option<crate::local::LocalReport>,
}

impl Candidate {
    pub fn outlines(&self) -> impl Iterator<Item = &Outline> {
        self.glyphs.iter().map(|g| &g.outline)
    }
}
