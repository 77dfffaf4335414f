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

    /// Why an evaluation failed, if one did (the term then added nothing).
    fn error(&self) -> Option<String> {
        None
    }

    /// Blends `share` of the font's glyphs (`font[i]` for glyph i, any frame)
    /// into the reference: each fitted to its glyph's box at the start.
    fn set_font_reference(&mut self, _font: Vec<Outline>, _share: f32) {}
}

/// An evaluation's value, or 0 with its error kept (the term then added
/// nothing this time, and says why in the report).
pub(super) fn value_or_record(run: Result<f32, ModelError>, error: &mut Option<ModelError>) -> f32 {
    run.unwrap_or_else(|e| {
        *error = Some(e);
        0.0
    })
}

use crate::geom::{Rect, Vec2};
use crate::models::{ModelError, OCR_HEIGHT, PooledOcr};
use crate::render::{Raster, edge_gradient};

/// Margin around a glyph in its crop, pixels.
const CROP_PAD: f32 = 4.0;

/// The OCR term on per-glyph crops: each glyph alone, black on white, fitted
/// into a 48-pixel crop by the box it had after the global level (the same
/// transform every iteration, so moving and bending show). The reference
/// features are the glyphs' own at the first evaluation, which is the
/// refinement's starting point: the glyphs after the global level (blended
/// with the font's glyphs, fitted to the same boxes, by
/// [`OcrLoss::set_font_reference`]).
pub struct OcrCrops {
    model: PooledOcr,
    /// Per glyph: crop = (p − centre) · scale + crop centre.
    frames: Vec<(Vec2, f32)>,
    f_ref: Vec<Vec<f32>>,
    /// The font's glyphs and their share of the reference.
    font: Vec<Outline>,
    font_share: f32,
    raster: Raster,
    x: Vec<f32>,
    seg_grad: Vec<SegmentGrad>,
    /// The last error, when a run failed (the term then contributes nothing).
    pub error: Option<ModelError>,
}

impl OcrCrops {
    pub fn new(model: PooledOcr) -> OcrCrops {
        let side = model.width.max(OCR_HEIGHT) as u32;
        OcrCrops {
            model,
            frames: Vec::new(),
            f_ref: Vec::new(),
            font: Vec::new(),
            font_share: 0.0,
            raster: Raster::new(side, 1),
            x: Vec::new(),
            seg_grad: Vec::new(),
            error: None,
        }
    }

    fn crop(&self, g: usize, o: &Outline) -> Outline {
        let (c, s) = self.frames[g];
        let mid = Vec2::new(self.model.width as f32, OCR_HEIGHT as f32) * 0.5;
        o.map(|p| (p - c) * s + mid)
    }

    /// Renders the glyphs `range` into `self.x`: the batch of the graph that
    /// runs them, blank crops after them. Returns that batch size.
    fn render(&mut self, outlines: &[Outline], range: std::ops::Range<usize>) -> usize {
        let (w, h, b) = (self.model.width, OCR_HEIGHT, self.model.batch_for(range.len()));
        self.x.clear();
        self.x.resize(b * 3 * h * w, 1.0);
        let side = self.raster.size() as usize;
        for (slot, g) in range.enumerate() {
            let crop = self.crop(g, &outlines[g]);
            self.raster.draw(std::slice::from_ref(&crop));
            let cov = self.raster.coverage();
            for c in 0..3 {
                let base = ((slot * 3 + c) * h) * w;
                for y in 0..h {
                    for x in 0..w {
                        self.x[base + y * w + x] = 1.0 - 2.0 * cov[y * side + x];
                    }
                }
            }
        }
        b
    }

    /// Each glyph's encoder features, its crop framed by its own box (for
    /// comparing glyphs from different frames; the loss's frames are kept).
    pub fn glyph_features<O: std::borrow::Borrow<Outline>>(
        &mut self,
        glyphs: &[O],
    ) -> Result<Vec<Vec<f32>>, ModelError> {
        let outlines: Vec<Outline> = glyphs.iter().map(|o| o.borrow().clone()).collect();
        let kept = std::mem::replace(&mut self.frames, frames_of(&outlines));
        let (b, len) = (self.model.max_batch(), self.model.feature_len);
        let mut out = Vec::with_capacity(outlines.len());
        let mut result = Ok(());
        for start in (0..outlines.len()).step_by(b) {
            let end = (start + b).min(outlines.len());
            self.render(&outlines, start..end);
            match self.model.features_of(&self.x) {
                Ok(f) => out.extend(f.chunks_exact(len).take(end - start).map(<[f32]>::to_vec)),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.frames = kept;
        result.map(|()| out)
    }

    fn run(&mut self, outlines: &[Outline], scale: f32, grads: &mut [Vec<SegmentGrad>]) -> Result<f32, ModelError> {
        let n = outlines.len();
        let (w, h, b) = (self.model.width, OCR_HEIGHT, self.model.max_batch());
        if self.frames.is_empty() {
            self.frames = frames_of(outlines);
            // The font's share, where each glyph has its font glyph.
            let a = if self.font.len() == n { self.font_share } else { 0.0 };
            let fitted: Vec<Outline> = if a > 0.0 {
                self.font.iter().zip(outlines).map(|(f, o)| fit_to_box(f, o.bbox())).collect()
            } else {
                Vec::new()
            };
            for start in (0..n).step_by(b) {
                self.render(outlines, start..(start + b).min(n));
                let mut f = self.model.features_of(&self.x.clone())?;
                if a > 0.0 {
                    self.render(&fitted, start..(start + b).min(n));
                    let g = self.model.features_of(&self.x.clone())?;
                    for (f, g) in f.iter_mut().zip(&g) {
                        *f += a * (g - *f);
                    }
                }
                self.f_ref.push(f);
            }
        }
        let mut total = 0.0;
        for (chunk, start) in (0..n).step_by(b).enumerate() {
            let end = (start + b).min(n);
            // L = Σ_chunks B · loss_chunk / n, the chunk's batch B (blank
            // crops match their blank reference).
            let k = self.render(outlines, start..end) as f32 / n as f32;
            let x = std::mem::take(&mut self.x);
            let (loss, adj) = self.model.loss_grad(&x, &self.f_ref[chunk], scale * k)?;
            self.x = x;
            total += k * loss;
            for (slot, g) in (start..end).enumerate() {
                let crop = self.crop(g, &outlines[g]);
                self.seg_grad.clear();
                self.seg_grad.resize(crop.segment_count(), [Vec2::ZERO; 4]);
                // x = 1 − 2·coverage on all three channels.
                let at = |c: usize, y: usize, x: usize| adj[((slot * 3 + c) * h + y) * w + x];
                edge_gradient(&crop, 0.5, &mut self.seg_grad, |x, y| {
                    let (x, y) = (x as usize, y as usize);
                    if x >= w || y >= h { 0.0 } else { -2.0 * (at(0, y, x) + at(1, y, x) + at(2, y, x)) }
                });
                // Crop points move `scale` times as far as local ones.
                let s = self.frames[g].1;
                for (dst, src) in grads[g].iter_mut().zip(&self.seg_grad) {
                    for k in 0..4 {
                        dst[k] += src[k] * s;
                    }
                }
            }
        }
        Ok(total)
    }
}

/// `o` scaled along each axis onto `to`.
fn fit_to_box(o: &Outline, to: Rect) -> Outline {
    o.map(o.bbox().onto(to))
}

/// Per glyph: its box's centre and the scale that fits the box into a crop.
fn frames_of(outlines: &[Outline]) -> Vec<(Vec2, f32)> {
    outlines
        .iter()
        .map(|o| {
            let r: Rect = o.bbox();
            let side = r.size().x.max(r.size().y).max(1e-3);
            (r.center(), (OCR_HEIGHT as f32 - 2.0 * CROP_PAD) / side)
        })
        .collect()
}

impl OcrLoss for OcrCrops {
    fn evaluate(&mut self, outlines: &[Outline], scale: f32, grads: &mut [Vec<SegmentGrad>]) -> f32 {
        let run = self.run(outlines, scale, grads);
        value_or_record(run, &mut self.error)
    }

    fn error(&self) -> Option<String> {
        self.error.as_ref().map(|e| e.to_string())
    }

    fn set_font_reference(&mut self, font: Vec<Outline>, share: f32) {
        self.font = font;
        self.font_share = share;
    }
}
