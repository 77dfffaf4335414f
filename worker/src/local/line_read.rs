//! The line read term: `−log p(word | line) / |word|`, the word read as one
//! text line by the recognizer, with its gradient reaching the control
//! points.
//!
//! The glyph crops of [`super::OcrCrops`] see each glyph alone, each in its
//! own box: a glyph that shrinks, leaves the row or drifts from its
//! neighbours still reads there, while the word's line (what the ranking
//! reads, `legibility::line_image`) reads less and less. This term reads
//! that line, laid out as the ranking lays it out.

use super::ocr::{OcrLoss, value_or_record};
use crate::geom::{Outline, Vec2};
use crate::legibility::line_layout;
use crate::models::{ModelError, OCR_FEATURE_CHANNELS, OCR_HEIGHT, PooledOcr, ctc_logit_gradient};
use crate::render::{Raster, SegmentGrad, edge_gradient};

/// Per glyph: line pixel = (p − origin) · scale + offset.
#[derive(Clone, Copy, Debug)]
struct Frame {
    origin: Vec2,
    scale: f32,
    offset: Vec2,
}

pub struct LineRead {
    model: PooledOcr,
    /// The word's characters as the recognizer's classes.
    labels: Vec<usize>,
    rtl: bool,
    frames: Vec<Frame>,
    /// Columns the line covers; the rest of the graph's width is padding
    /// (0, as the recognizer pads a line).
    used: usize,
    raster: Option<Raster>,
    x: Vec<f32>,
    seg_grad: Vec<SegmentGrad>,
    error: Option<ModelError>,
    /// Keeps the first evaluation's layout (for checking the gradient,
    /// which holds the layout fixed).
    fixed_layout: bool,
}

impl LineRead {
    pub fn new(model: PooledOcr, labels: Vec<usize>, rtl: bool) -> LineRead {
        LineRead {
            model,
            labels,
            rtl,
            frames: Vec::new(),
            used: 0,
            raster: None,
            x: Vec::new(),
            seg_grad: Vec::new(),
            error: None,
            fixed_layout: false,
        }
    }

    /// The ranking's layout of `outlines`, fitted into the graph's line: the
    /// height to the recognizer's, or the width where the word is longer.
    fn lay_out(&mut self, outlines: &[Outline]) {
        let boxes: Vec<_> = outlines.iter().map(Outline::bbox).collect();
        let l = line_layout(&boxes, self.rtl);
        let (w, h) = (self.model.width as f32, OCR_HEIGHT as f32);
        let r = (h / l.size.y).min(w / l.size.x);
        let dy = (h - l.size.y * r) / 2.0;
        self.frames = (0..outlines.len())
            .map(|i| Frame { origin: l.origin[i], scale: l.scale * r, offset: l.offset[i] * r + Vec2::new(0.0, dy) })
            .collect();
        self.used = ((l.size.x * r).ceil() as usize).min(self.model.width);
    }

    fn mapped(&self, outlines: &[Outline]) -> Vec<Outline> {
        outlines.iter().zip(&self.frames).map(|(o, f)| o.map(|p| (p - f.origin) * f.scale + f.offset)).collect()
    }

    fn run(&mut self, outlines: &[Outline], scale: f32, grads: &mut [Vec<SegmentGrad>]) -> Result<f32, ModelError> {
        if self.labels.is_empty() || outlines.is_empty() {
            return Ok(0.0);
        }
        // Laid out afresh, as the ranking lays out what it reads (the layout
        // itself is held fixed in the gradient).
        if !self.fixed_layout || self.frames.len() != outlines.len() {
            self.lay_out(outlines);
        }
        let (w, h) = (self.model.width, OCR_HEIGHT);
        let mapped = self.mapped(outlines);
        let raster = self.raster.get_or_insert_with(|| Raster::new(w.max(h) as u32, mapped.len()));
        raster.draw(&mapped);
        let side = raster.size() as usize;
        let cov = raster.coverage();
        self.x.clear();
        self.x.resize(3 * h * w, 0.0);
        for c in 0..3 {
            for y in 0..h {
                for x in 0..self.used {
                    self.x[(c * h + y) * w + x] = 1.0 - 2.0 * cov[y * side + x];
                }
            }
        }
        let (feat, probs) = self.model.features_and_probs(&self.x)?;
        let classes = probs.len() / (feat.len() / OCR_FEATURE_CHANNELS).max(1);
        let Some((nll, grad)) = ctc_logit_gradient(&probs, classes, &self.labels) else {
            // The line's steps cannot hold the word: nothing to pull towards.
            return Ok(0.0);
        };
        let n = self.labels.len() as f32;
        let adj_logits: Vec<f32> = grad.iter().map(|g| g * scale / n).collect();
        let adj_feat = self.model.head_adjoint(&adj_logits, classes)?;
        let adj = self.model.backprop(&self.x, &feat, &adj_feat)?;
        let used = self.used;
        let raster = self.raster.as_ref().expect("drawn above");
        for (g, crop) in mapped.iter().enumerate() {
            self.seg_grad.clear();
            self.seg_grad.resize(crop.segment_count(), [Vec2::ZERO; 4]);
            // x = 1 − 2·coverage on all three channels, inside the line; a
            // glyph's edge reaches the coverage where no other glyph covers.
            let at = |c: usize, y: usize, x: usize| adj[(c * h + y) * w + x];
            edge_gradient(crop, 0.5, &mut self.seg_grad, |x, y| {
                let (xu, yu) = (x as usize, y as usize);
                if xu >= used || yu >= h {
                    0.0
                } else {
                    -2.0 * (at(0, yu, xu) + at(1, yu, xu) + at(2, yu, xu)) * raster.exposure(g, x, y)
                }
            });
            let s = self.frames[g].scale;
            for (dst, src) in grads[g].iter_mut().zip(&self.seg_grad) {
                for k in 0..4 {
                    dst[k] += src[k] * s;
                }
            }
        }
        Ok(nll as f32 / n)
    }
}

impl OcrLoss for LineRead {
    fn evaluate(&mut self, outlines: &[Outline], scale: f32, grads: &mut [Vec<SegmentGrad>]) -> f32 {
        let run = self.run(outlines, scale, grads);
        value_or_record(run, &mut self.error)
    }

    fn error(&self) -> Option<String> {
        self.error.as_ref().map(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{OcrInput, OcrModel};
    use crate::text::{FontRequest, shape_word};

    /// The term's gradient against central differences, along one glyph
    /// moving sideways. Coverage is anti-aliased in steps, so the loss is
    /// averaged over the word shifted to 16 sub-pixel offsets (the gradient
    /// too), with the layout held where the first evaluation put it, as it
    /// is within one evaluation.
    #[test]
    fn line_read_gradient_matches_finite_differences() {
        let Some(dir) = crate::testing::models() else { return };
        let word = shape_word("CAT", None, &FontRequest::Default).unwrap();
        let labels =
            crate::models::TextRecognizer::load(&dir).unwrap().labels("CAT").expect("the recognizer reads Latin");
        // The A small: read, but not for certain.
        let outlines: Vec<Outline> = word
            .glyphs
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let squeeze = if i == 1 { Vec2::new(0.4, 0.3) } else { Vec2::ONE };
                g.outline.map(|p| p * 120.0 * squeeze + Vec2::new(20.0, 150.0))
            })
            .collect();
        let mut term = LineRead::new(OcrModel::pooled_input(&dir, OcrInput::Line).unwrap(), labels, false);
        let zero = |o: &[Outline]| -> Vec<Vec<SegmentGrad>> {
            o.iter().map(|o| vec![[Vec2::ZERO; 4]; o.segment_count()]).collect()
        };
        term.evaluate(&outlines, 1.0, &mut zero(&outlines));
        term.fixed_layout = true;
        let shifts: Vec<Vec2> = (0..16).map(|j| Vec2::new((j % 4) as f32, (j / 4) as f32) * 0.7).collect();
        let placed = |t: f32, d: Vec2| -> Vec<Outline> {
            let mut o: Vec<Outline> = outlines.iter().map(|o| o.map(|p| p + d)).collect();
            o[1] = o[1].map(|p| p + Vec2::new(t, 0.0));
            o
        };
        let (mut loss, mut an) = (0.0f64, 0.0f64);
        for &d in &shifts {
            let o = placed(0.0, d);
            let mut grads = zero(&o);
            loss += term.evaluate(&o, 1.0, &mut grads) as f64 / 16.0;
            an += grads[1].iter().flatten().map(|g| g.x as f64).sum::<f64>() / 16.0;
        }
        assert!(term.error().is_none(), "{:?}", term.error());
        assert!(loss > 0.05 && loss < 5.0, "a loss with room to move: {loss}");
        let mut at = |t: f32| {
            shifts
                .iter()
                .map(|&d| {
                    let o = placed(t, d);
                    term.evaluate(&o, 1.0, &mut zero(&o)) as f64 / 16.0
                })
                .sum::<f64>()
        };
        let central = |at: &mut dyn FnMut(f32) -> f64, h: f32| (at(h) - at(-h)) / (2.0 * h as f64);
        // The loss curves within a pixel (h = 2: −2.6e−3, 1: −5.8e−3, 0.5:
        // −9.9e−3, 0.25: −1.07e−2, 0.125: −1.00e−2 when this was written).
        let (d1, d2) = (central(&mut at, 0.5), central(&mut at, 0.25));
        let fd = (4.0 * d2 - d1) / 3.0;
        println!(
            "line term {loss:.4}: finite differences {fd:.5e} (h=0.5: {d1:.5e}, h=0.25: {d2:.5e}), analytic {an:.5e}"
        );
        assert!((fd - an).abs() < 0.1 * fd.abs().max(an.abs()), "finite differences {fd} vs analytic {an}");
    }
}
