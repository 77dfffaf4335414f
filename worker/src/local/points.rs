//! The local level's parameters: every distinct control point of the word's
//! (subdivided) outlines, and the outline samples bound to them.
//!
//! A segment's end is the next segment's start, so each segment owns three
//! points (`P0, P1, P2`) and borrows its `P3`: moving a parameter can never
//! open a contour. Samples sit at fixed Bézier parameters, so each is a fixed
//! Bernstein combination of four parameters: the collision loss and the ARAP
//! mesh (whose vertices are these samples) reach the control points linearly.

use crate::geom::{Cubic, Outline, Vec2};
use crate::render::SegmentGrad;

/// One closed ring of samples (one contour).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ring {
    /// First sample index and sample count.
    pub start: u32,
    pub len: u32,
    pub glyph: u32,
}

/// A sample: the segment it lies on and its Bernstein weights.
#[derive(Clone, Copy, Debug)]
struct Sample {
    seg: u32,
    basis: [f32; 4],
}

/// The parameter layout of a word's outlines.
#[derive(Clone, Debug)]
pub struct ControlPoints {
    /// The distinct control points, segment by segment (`P0, P1, P2` each).
    pub params: Vec<Vec2>,
    /// Per global segment: indices of its four control points in `params`.
    seg_points: Vec<[u32; 4]>,
    /// Per glyph: first global segment, segment count.
    glyph_segs: Vec<(u32, u32)>,
    samples: Vec<Sample>,
    pub rings: Vec<Ring>,
    /// Per contour: first parameter and parameter count (a closed chain).
    contours: Vec<(u32, u32)>,
}

impl ControlPoints {
    /// Binds `outlines` (already subdivided), with `per_segment` samples per cubic.
    pub fn new(outlines: &[Outline], per_segment: usize) -> ControlPoints {
        let mut params = Vec::new();
        let mut seg_points = Vec::new();
        let mut glyph_segs = Vec::new();
        let mut samples = Vec::new();
        let mut rings = Vec::new();
        let mut contours = Vec::new();
        for (g, o) in outlines.iter().enumerate() {
            glyph_segs.push((seg_points.len() as u32, o.segment_count() as u32));
            for c in &o.contours {
                let n = c.segments.len() as u32;
                let base = params.len() as u32;
                let start = samples.len() as u32;
                for (i, s) in c.segments.iter().enumerate() {
                    params.extend_from_slice(&s.0[..3]);
                    let i = i as u32;
                    let next = base + 3 * ((i + 1) % n);
                    let me = base + 3 * i;
                    let seg = seg_points.len() as u32;
                    seg_points.push([me, me + 1, me + 2, next]);
                    for k in 0..per_segment {
                        samples.push(Sample { seg, basis: Cubic::basis(k as f32 / per_segment as f32) });
                    }
                }
                contours.push((base, 3 * n));
                let len = samples.len() as u32 - start;
                if len > 0 {
                    rings.push(Ring { start, len, glyph: g as u32 });
                }
            }
        }
        ControlPoints { params, seg_points, glyph_segs, samples, rings, contours }
    }

    /// Glyph `g`'s parameters, as a range of `params` (a glyph's segments
    /// are consecutive and each owns three points).
    pub fn glyph_params(&self, g: usize) -> std::ops::Range<usize> {
        let (first, n) = self.glyph_segs[g];
        3 * first as usize..3 * (first + n) as usize
    }

    pub fn glyph_count(&self) -> usize {
        self.glyph_segs.len()
    }

    pub fn sample_count(&self) -> usize {
        self.samples.len()
    }

    /// Writes the current parameters into `outlines` (same topology as at binding).
    pub fn write(&self, outlines: &mut [Outline]) {
        let mut seg = 0;
        for o in outlines {
            for c in &mut o.contours {
                for s in &mut c.segments {
                    s.0 = self.seg_points[seg].map(|i| self.params[i as usize]);
                    seg += 1;
                }
            }
        }
    }

    /// Sample positions for the current parameters.
    pub fn sample_positions(&self, out: &mut Vec<Vec2>) {
        out.clear();
        out.extend(self.samples.iter().map(|s| {
            let p = self.seg_points[s.seg as usize];
            (0..4).fold(Vec2::ZERO, |acc, k| acc + self.params[p[k] as usize] * s.basis[k])
        }));
    }

    /// Adds per-sample gradients into per-parameter gradients (Bernstein weights).
    pub fn add_sample_grad(&self, sample_grad: &[Vec2], param_grad: &mut [Vec2]) {
        for (s, g) in self.samples.iter().zip(sample_grad) {
            if *g == Vec2::ZERO {
                continue;
            }
            let p = self.seg_points[s.seg as usize];
            for k in 0..4 {
                param_grad[p[k] as usize] += *g * s.basis[k];
            }
        }
    }

    /// Adds glyph `g`'s per-segment gradients (as [`crate::render::edge_gradient`]
    /// writes them) into per-parameter gradients.
    pub fn add_segment_grad(&self, g: usize, seg_grad: &[SegmentGrad], param_grad: &mut [Vec2]) {
        let (first, n) = self.glyph_segs[g];
        for (i, sg) in seg_grad.iter().take(n as usize).enumerate() {
            let p = self.seg_points[first as usize + i];
            for k in 0..4 {
                param_grad[p[k] as usize] += sg[k];
            }
        }
    }
}

impl ControlPoints {
    /// Smooths `grad` along each contour with `passes` rounds of the
    /// `[¼, ½, ¼]` kernel (a Sobolev-type gradient). Edge sampling reads
    /// anti-aliased pixels, so the raw fill gradient is noisy from one
    /// control point to the next; Adam, normalising each parameter, would
    /// turn that noise into ragged outlines. The smoothed direction still
    /// descends (the kernel is positive semi-definite).
    pub fn smooth(&self, grad: &mut [Vec2], passes: u32, scratch: &mut Vec<Vec2>) {
        for &(base, n) in &self.contours {
            let (base, n) = (base as usize, n as usize);
            if n < 3 {
                continue;
            }
            let g = &mut grad[base..base + n];
            for _ in 0..passes {
                scratch.clear();
                scratch.extend_from_slice(g);
                for i in 0..n {
                    g[i] = scratch[i] * 0.5 + (scratch[(i + n - 1) % n] + scratch[(i + 1) % n]) * 0.25;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Contour;

    #[test]
    fn contours_stay_closed_and_samples_follow() {
        let sq = Contour::from_polygon(&[Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(4.0, 4.0), Vec2::new(0.0, 4.0)]);
        let o = vec![Outline { contours: vec![sq] }];
        let mut cp = ControlPoints::new(&o, 2);
        assert_eq!(cp.params.len(), 12);
        assert_eq!(cp.sample_count(), 8);
        cp.params[0] = Vec2::new(-1.0, -1.0);
        let mut out = o.clone();
        cp.write(&mut out);
        let segs = &out[0].contours[0].segments;
        assert_eq!(segs[3].end(), segs[0].start());
        let mut pts = Vec::new();
        cp.sample_positions(&mut pts);
        assert_eq!(pts[0], Vec2::new(-1.0, -1.0));
        assert_eq!(pts[1], segs[0].eval(0.5));
    }
}
