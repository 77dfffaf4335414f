//! `L_guide`: what pulls the word towards the object at the local level.
//!
//! Two implementations behind one trait: [`FillGuidance`] (the mask fill
//! loss at the local resolution, the paper's ablation (k) and the default)
//! and [`Sds`] (score distillation through a diffusion model with the mask
//! as ControlNet condition), which needs models nobody can install here, so
//! asking for it fails loudly instead of quietly filling.

use super::RefineError;
use crate::geom::Outline;
use crate::loss;
use crate::render::{Backend, Renderer, SegmentGrad, UnionField};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which guidance a refinement uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GuidanceKind {
    #[default]
    Fill,
    Sds,
}

/// A guidance term over the word's outlines (local frame, pixels).
pub trait Guidance: Send {
    fn name(&self) -> &'static str;

    /// Returns `L_guide` and adds `∂L/∂control points` per glyph and segment
    /// into `grads` (`grads[i]` has one entry per segment of glyph `i`).
    fn evaluate(&mut self, outlines: &[Outline], grads: &mut [Vec<SegmentGrad>]) -> f32;

    /// The last rendered union coverage, when the guidance renders one.
    fn coverage(&self) -> Option<&[f32]> {
        None
    }
    /// Pixels (0/1, the guidance's canvas) that count as covered from now
    /// on whatever the word's ink there: no pull into them (`None`: none).
    fn count_as_covered(&mut self, pixels: Option<Vec<u8>>) {
        let _ = pixels;
    }
    /// The last coverage as the pulls see it: [`Guidance::coverage`] with
    /// the pixels that count as covered filled in.
    fn covered_coverage(&self) -> Option<&[f32]> {
        self.coverage()
    }

    /// The renderer it ran on, when it renders (see [`Renderer::label`]).
    fn backend(&self) -> Option<&str> {
        None
    }
}

/// Edge-sampling spacing in pixels.
const EDGE_SPACING: f32 = 1.0;

/// `L_fill = MSE(X, M) + ρ/(1 − ρ)` on a `size`×`size` canvas, through
/// a [`Renderer`] and edge sampling (a stretch of boundary inside another
/// glyph changes nothing, so it gets nothing).
pub struct FillGuidance {
    renderer: Renderer,
    mask: Vec<u8>,
    pixel_grad: Vec<f32>,
    /// Pixels that count as covered (see [`Guidance::count_as_covered`]),
    /// and the coverage with them filled in.
    covered: Option<Vec<u8>>,
    filled: Vec<f32>,
}

impl FillGuidance {
    pub fn new(mask: Vec<u8>, size: u32, glyphs: usize, backend: Backend) -> FillGuidance {
        assert_eq!(mask.len(), (size * size) as usize);
        FillGuidance {
            renderer: Renderer::new(backend, size, glyphs),
            pixel_grad: vec![0.0; mask.len()],
            covered: None,
            filled: Vec::new(),
            mask,
        }
    }
}

impl Guidance for FillGuidance {
    fn name(&self) -> &'static str {
        "fill"
    }

    fn evaluate(&mut self, outlines: &[Outline], grads: &mut [Vec<SegmentGrad>]) -> f32 {
        self.renderer.draw(outlines);
        let x = self.renderer.raster().coverage();
        let value = match &self.covered {
            None => loss::fill(x, &self.mask, 0.0, &mut self.pixel_grad),
            Some(c) => {
                // Covered pixels are constants at 1: no cost, no pull.
                self.filled.clear();
                self.filled.extend(x.iter().zip(c).map(|(&v, &c)| if c != 0 { 1.0 } else { v }));
                let value = loss::fill(&self.filled, &self.mask, 0.0, &mut self.pixel_grad);
                for (g, &c) in self.pixel_grad.iter_mut().zip(c) {
                    if c != 0 {
                        *g = 0.0;
                    }
                }
                value
            }
        };
        let size = self.renderer.size();
        let field = UnionField {
            pixel_grad: &self.pixel_grad,
            // Off the canvas is a wall, as at the global level.
            outside: 10.0 / (size * size) as f32,
            pairs: &[],
            pair_weight: 0.0,
            spacing: EDGE_SPACING,
        };
        self.renderer.backward(outlines, &field, grads);
        value
    }

    fn coverage(&self) -> Option<&[f32]> {
        Some(self.renderer.raster().coverage())
    }
    fn count_as_covered(&mut self, pixels: Option<Vec<u8>>) {
        self.covered = pixels;
    }
    fn covered_coverage(&self) -> Option<&[f32]> {
        if self.covered.is_some() { Some(&self.filled) } else { self.coverage() }
    }

    fn backend(&self) -> Option<&str> {
        Some(self.renderer.label())
    }
}

/// Score distillation sampling. No diffusion or ControlNet weights ship in
/// any package reachable here, so this cannot be constructed yet: the
/// uninhabited field makes that a compile-time fact, not a runtime hope.
pub struct Sds {
    never: std::convert::Infallible,
}

impl Sds {
    /// Loads the diffusion models from `models`; today always the clear error.
    pub fn load(models: &Path) -> Result<Sds, RefineError> {
        Err(RefineError::SdsUnavailable { models: models.display().to_string() })
    }
}

impl Guidance for Sds {
    fn name(&self) -> &'static str {
        "sds"
    }

    fn evaluate(&mut self, _: &[Outline], _: &mut [Vec<SegmentGrad>]) -> f32 {
        match self.never {}
    }
}

/// Builds the requested guidance at `size`, the mask already at that size.
pub(crate) fn build(
    kind: GuidanceKind,
    mask: &[u8],
    size: u32,
    glyphs: usize,
    backend: Backend,
) -> Result<Box<dyn Guidance>, RefineError> {
    match kind {
        GuidanceKind::Fill => Ok(Box::new(FillGuidance::new(mask.to_vec(), size, glyphs, backend))),
        GuidanceKind::Sds => Ok(Box::new(Sds::load(&crate::models::models_dir())?)),
    }
}
