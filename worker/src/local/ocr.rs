//! The OCR term's interface: `mean_i MSE(OCR(X_i), OCR(X_i^ref))` over the
//! glyph crops, with its gradient reaching the control points.
//!
//! The implementation lives with the models (it needs ONNX Runtime and the
//! gradient graph made by `deploy/models.sh`); the local level only sees
//! this trait, so a missing model means the term is off and says so.

use crate::geom::Outline;
use crate::render::SegmentGrad;

pub trait OcrLoss: Send {
    /// Returns `L_OCR` for `outlines` (local frame) and adds
    /// `scale · ∂L/∂control points` into `grads` (per glyph, per segment).
    fn evaluate(&mut self, outlines: &[Outline], scale: f32, grads: &mut [Vec<SegmentGrad>]) -> f32;
}
