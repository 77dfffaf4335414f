//! Tone (not in the paper; Word-As-Image's tone-preserving loss): a glyph's
//! ink, seen blurred, stays where its starting outline puts it inside the
//! glyph's box.
//!
//! The fill pulls ink wherever the mask is empty, so a glyph can keep its
//! box while its strokes swell, its counters close or one part grows into an
//! ear. Blurred to about a twentieth of its size, a letter is where its ink
//! lies. With `x` the glyph's coverage in a `T × T` crop fitted to its
//! current box along each axis, `x₀` its start's coverage fitted alike, and
//! `B` a Gaussian blur (symmetric, zero outside the crop),
//!
//! `L_tone = mean_p (B x − B x₀)²`, `∂L/∂x = (2 / T²) B (B x − B x₀)`,
//!
//! and the edge sampler carries `∂L/∂x` to the crop's control points `c`.
//! The crop is `c = m + (p − b₀) ⊙ k`, `k = (T − 2m) / (b₁ − b₀)` per axis,
//! for the box `[b₀, b₁]` of the control points, so the box's extreme points
//! also carry `∂L/∂b₀ = −Σ ∂L/∂c ⊙ k ⊙ (1 − u)` and `∂L/∂b₁ = −Σ ∂L/∂c ⊙ k ⊙ u`,
//! `u = (p − b₀) / (b₁ − b₀)`: moving or stretching the whole glyph changes
//! nothing, and its gradient says so. Fitting each axis leaves the glyph's
//! place, size and stretch to the layout and the balance terms; the start
//! costs nothing.

use crate::geom::{Outline, Rect, Vec2};
use crate::render::{Raster, edge_gradient};

/// The crop's side, pixels.
const TONE_SIDE: u32 = 40;
/// Blank margin around the glyph's box in the crop, pixels.
const MARGIN: f32 = 3.0;
/// The blur's standard deviation, crop pixels (a twentieth of the box).
const SIGMA: f32 = 1.7;
/// Spacing of the edge samples along the outline, crop pixels.
const SPACING: f32 = 0.5;

/// The tone term of one word: each glyph's blurred start, and scratch.
pub struct Tone {
    /// Supersampling of the crop's coverage (1: the raster as the engine
    /// uses it; the tests measure exact coverage with 4).
    ss: u32,
    blur: Blur,
    raster: Raster,
    targets: Vec<Vec<f32>>,
    /// The crop's coverage, its blur (then `∂L/∂(B x)`), and `∂L/∂x`.
    cov: Vec<f32>,
    blurred: Vec<f32>,
    dx: Vec<f32>,
    seg_grad: Vec<[Vec2; 4]>,
}

impl Tone {
    /// The term for glyphs starting as `rest` (canvas frame).
    pub fn new<'o>(rest: impl IntoIterator<Item = &'o Outline>) -> Tone {
        Tone::supersampled(rest, 1)
    }

    fn supersampled<'o>(rest: impl IntoIterator<Item = &'o Outline>, ss: u32) -> Tone {
        let n = (TONE_SIDE * TONE_SIDE) as usize;
        let mut tone = Tone {
            ss,
            blur: Blur::new(),
            raster: Raster::new(TONE_SIDE * ss, 1),
            targets: Vec::new(),
            cov: vec![0.0; n],
            blurred: vec![0.0; n],
            dx: vec![0.0; n],
            seg_grad: Vec::new(),
        };
        for o in rest {
            tone.draw(&o.map(o.bbox().onto(CROP)));
            let mut t = vec![0.0; n];
            tone.blur.apply(&tone.cov, &mut t);
            tone.targets.push(t);
        }
        tone
    }

    /// `max(0, L_tone − free)` of glyph `i` drawn as `outline` (canvas
    /// frame), with its gradient added into `grad` (one entry per control
    /// point, segment by segment, four per segment) times `weight`.
    pub fn glyph(&mut self, i: usize, outline: &Outline, free: f32, weight: f32, grad: &mut [Vec2]) -> f32 {
        let frame = outline.bbox();
        let k = frame.scale_onto(CROP);
        let crop = outline.map(frame.onto(CROP));
        self.draw(&crop);
        self.blur.apply(&self.cov, &mut self.blurred);
        let n = self.blurred.len() as f32;
        let mut value = 0.0;
        for (b, t) in self.blurred.iter_mut().zip(&self.targets[i]) {
            let d = *b - *t;
            value += d * d;
            *b = 2.0 * d / n;
        }
        if value / n <= free {
            return 0.0;
        }
        // ∂L/∂x = B (2/n)(Bx − Bx₀): the blur is its own transpose.
        self.blur.apply(&self.blurred, &mut self.dx);
        self.seg_grad.clear();
        self.seg_grad.resize(crop.segment_count(), [Vec2::ZERO; 4]);
        let (side, dx) = (TONE_SIDE, &self.dx);
        edge_gradient(&crop, SPACING, &mut self.seg_grad, |x, y| {
            if x >= side || y >= side { 0.0 } else { dx[(y * side + x) as usize] }
        });
        // Crop points move `k` times as far as canvas ones, along each axis;
        // the box's sides move them too.
        let size = frame.size().max(Vec2::splat(1e-3));
        let (mut d_min, mut d_max) = (Vec2::ZERO, Vec2::ZERO);
        let (mut at_min, mut at_max) = ([(0, f32::INFINITY); 2], [(0, f32::NEG_INFINITY); 2]);
        let points = outline.points();
        for (j, ((d, s), p)) in grad.iter_mut().zip(self.seg_grad.iter().flatten()).zip(points).enumerate() {
            let gc = *s * k;
            *d += gc * weight;
            let u = (p - frame.min) / size;
            d_min -= gc * (Vec2::ONE - u);
            d_max -= gc * u;
            for a in 0..2 {
                if p[a] < at_min[a].1 {
                    at_min[a] = (j, p[a]);
                }
                if p[a] > at_max[a].1 {
                    at_max[a] = (j, p[a]);
                }
            }
        }
        for a in 0..2 {
            grad[at_min[a].0][a] += d_min[a] * weight;
            grad[at_max[a].0][a] += d_max[a] * weight;
        }
        value / n - free
    }

    /// Draws `crop` (crop frame) into `self.cov`, `TONE_SIDE²` row-major.
    fn draw(&mut self, crop: &Outline) {
        let ss = self.ss;
        if ss == 1 {
            self.raster.draw(std::slice::from_ref(crop));
            self.cov.copy_from_slice(self.raster.coverage());
            return;
        }
        self.raster.draw(std::slice::from_ref(&crop.map(|p| p * ss as f32)));
        let (fine, side) = (self.raster.coverage(), TONE_SIDE * ss);
        let k = 1.0 / (ss * ss) as f32;
        for (i, c) in (0..TONE_SIDE * TONE_SIDE).zip(&mut self.cov) {
            let (x, y) = (i % TONE_SIDE * ss, i / TONE_SIDE * ss);
            let mut acc = 0.0;
            for dy in 0..ss {
                for dx in 0..ss {
                    acc += fine[((y + dy) * side + x + dx) as usize];
                }
            }
            *c = acc * k;
        }
    }
}

/// A separable Gaussian blur of `TONE_SIDE²` images, zero outside.
struct Blur {
    kernel: Vec<f32>,
    /// The pass along rows.
    rows: Vec<f32>,
}

impl Blur {
    fn new() -> Blur {
        let r = (3.0 * SIGMA).ceil() as i32;
        let w: Vec<f32> = (-r..=r).map(|d| (-(d * d) as f32 / (2.0 * SIGMA * SIGMA)).exp()).collect();
        let sum: f32 = w.iter().sum();
        Blur { kernel: w.iter().map(|v| v / sum).collect(), rows: vec![0.0; (TONE_SIDE * TONE_SIDE) as usize] }
    }

    fn apply(&mut self, src: &[f32], out: &mut [f32]) {
        pass(&self.kernel, src, &mut self.rows, 1);
        pass(&self.kernel, &self.rows, out, TONE_SIDE as usize);
    }
}

/// One pass of `kernel` along rows (`step` 1) or columns (`step` the side).
fn pass(kernel: &[f32], src: &[f32], out: &mut [f32], step: usize) {
    let s = TONE_SIDE as usize;
    let r = kernel.len() / 2;
    for (i, o) in out.iter_mut().enumerate() {
        // The pixel's place along the pass's axis.
        let at = if step == 1 { i % s } else { i / s };
        let lo = r.saturating_sub(at);
        let hi = kernel.len().min(s + r - at);
        *o = (lo..hi).map(|j| kernel[j] * src[i + j * step - r * step]).sum();
    }
}

/// The crop's box for the glyph: inside the margin.
const CROP: Rect = Rect { min: Vec2::splat(MARGIN), max: Vec2::splat(TONE_SIDE as f32 - MARGIN) };

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Contour;
    use crate::loss::fd;

    /// An "O": a square ring with a square counter, in canvas pixels.
    fn ring(c: Vec2, outer: f32, inner: f32) -> Outline {
        let sq = |h: f32| [c + Vec2::new(-h, -h), c + Vec2::new(h, -h), c + Vec2::new(h, h), c + Vec2::new(-h, h)];
        let (mut out, mut hole) = (sq(outer), sq(inner));
        if Contour::from_polygon(&out).area() < 0.0 {
            out.reverse();
        } else {
            hole.reverse();
        }
        Outline { contours: vec![Contour::from_polygon(&out), Contour::from_polygon(&hole)] }
    }

    /// A flat gradient (four entries per segment) on `o`'s variables.
    fn folded(o: &Outline, g: &[Vec2]) -> Vec<f64> {
        let per_segment: Vec<[Vec2; 4]> = g.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        fd::fold(o, &per_segment)
    }

    #[test]
    fn the_start_costs_nothing_and_a_closing_counter_does() {
        let start = ring(Vec2::new(50.0, 60.0), 20.0, 9.0);
        let mut tone = Tone::new([&start]);
        let mut g = vec![Vec2::ZERO; 4 * start.segment_count()];
        assert!(tone.glyph(0, &start, 0.0, 1.0, &mut g) < 1e-9);
        // The same glyph stretched and moved: its box is its frame, still free.
        let stretched = start.map(|p| Vec2::new(p.x * 1.8 + 7.0, p.y * 0.7 - 3.0));
        assert!(tone.glyph(0, &stretched, 0.0, 1.0, &mut g) < 1e-6);
        // Strokes swollen, the counter half shut: it costs, and descent opens it.
        let swollen = ring(Vec2::new(50.0, 60.0), 20.0, 4.5);
        let mut g = vec![Vec2::ZERO; 4 * swollen.segment_count()];
        let v = tone.glyph(0, &swollen, 0.0, 1.0, &mut g);
        assert!(v > 1e-3);
        // Within its free band it costs nothing and pulls nothing.
        let mut free = vec![Vec2::ZERO; g.len()];
        assert_eq!(tone.glyph(0, &swollen, v + 1e-4, 1.0, &mut free), 0.0);
        assert!(free.iter().all(|p| *p == Vec2::ZERO));
        assert!((tone.glyph(0, &swollen, v / 2.0, 1.0, &mut free) - v / 2.0).abs() < 1e-6);
        // The counter is the second contour (segments 4..8): descent, −g,
        // moves its points away from the centre.
        let c = Vec2::new(50.0, 60.0);
        let hole = swollen.contours[1].segments.iter().flat_map(|s| s.0);
        let outward: f32 = hole.zip(&g[16..]).map(|(p, g)| -g.dot(p - c)).sum();
        assert!(outward > 0.0, "descent widens the counter: {outward}");
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let start = ring(Vec2::new(50.0, 60.0), 20.0, 9.0);
        let mut tone = Tone::new([&start]);
        // A lopsided glyph: the counter moved and one corner pulled out.
        // A lopsided glyph, turned so that no two control points share an
        // extreme of the box: the counter moved, one corner pulled out.
        let c = Vec2::new(50.0, 60.0);
        let mut glyph = ring(c, 20.0, 7.0);
        for s in &mut glyph.contours[1].segments {
            for p in &mut s.0 {
                *p += Vec2::new(4.0, 3.0);
            }
        }
        glyph.contours[0].segments[1].0[0] += Vec2::new(3.0, -4.0);
        glyph.contours[0].segments[0].0[3] += Vec2::new(3.0, -4.0);
        let turn = glam::Mat2::from_angle(0.2);
        let glyph = glyph.map(|p| c + turn * (p - c));
        let mut g = vec![Vec2::ZERO; 4 * glyph.segment_count()];
        let v = tone.glyph(0, &glyph, 0.0, 1.0, &mut g);
        assert!(v > 1e-3);
        // Moving the glyph moves its box: no net pull.
        let net: Vec2 = g.iter().sum();
        let total: f32 = g.iter().map(|v| v.length()).sum();
        assert!(net.length() < 1e-4 * total, "net pull {net} of {total}");
        let x = fd::params(std::slice::from_ref(&glyph));
        // Against exact-area coverage (4×4 supersampled): the math itself.
        let mut exact = Tone::supersampled([&start], 4);
        let num = fd::gradient(&x, 1.0, |x| {
            exact.glyph(
                0,
                &fd::with_params(std::slice::from_ref(&glyph), x)[0],
                0.0,
                0.0,
                &mut vec![Vec2::ZERO; g.len()],
            ) as f64
        });
        let mut ge = vec![Vec2::ZERO; g.len()];
        exact.glyph(0, &glyph, 0.0, 1.0, &mut ge);
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let rel = |a: &[f64]| norm(&a.iter().zip(&num).map(|(a, b)| a - b).collect::<Vec<_>>()) / norm(&num);
        let e = rel(&folded(&glyph, &ge));
        assert!(e < 0.05, "relative error against exact coverage {e:.3e}");
        // The engine's own raster (quantised anti-aliasing) is noisier.
        let e = rel(&folded(&glyph, &g));
        assert!(e < 0.1, "relative error of the engine's raster {e:.3e}");
    }
}
