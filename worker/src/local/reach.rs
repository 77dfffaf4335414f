//! `L_reach`: the parts of the silhouette no glyph is near pull the nearest
//! outline towards them.
//!
//! The fill guidance's gradient lives on the glyphs' edges: a pixel of an ear
//! or a tail that no edge touches gives nothing, so the word fills the body
//! and leaves the parts. Here every uncovered mask point farther than `reach`
//! from the word pulls its nearest outline sample with a unit force,
//! `L = mean_p max(0, d(p, S) − reach)` over the mask's points, a one-sided
//! chamfer distance from the uncovered mask to the word (a mean over the
//! mask, so a large empty part pulls harder than a speck). The dead zone keeps
//! the gaps between neighbours and the inside of a counter out of it, and a
//! point whose nearest sample lies on a hole (a counter) is skipped: filling
//! an O's counter is not reaching.
//!
//! A pull on one sample alone drags a spike out of the glyph (the outer side
//! of a stroke moves, the inner side stays), so the gradient is spread over
//! the glyph's samples near the pulled one with a Gaussian of width `spread`
//! (a Sobolev-style preconditioner, like the smoothing along contours; a
//! descent direction): the stroke moves as a whole, both its sides, and the
//! glyph stretches towards the part. The value is unchanged by it. (Projecting
//! the pulls onto each glyph's affine motions instead was measured and
//! dropped: half the gain, and some refinements ended below their start.)
//!
//! The nearest sample is found in an R-tree rebuilt from the samples on each
//! evaluation (`rstar`); the mask points sit on a coarse grid.

use super::points::Ring;
use glam::Vec2;
use rstar::RTree;
use rstar::primitives::GeomWithData;

type Site = GeomWithData<[f32; 2], u32>;

pub struct Reach {
    /// Mask points (pixel centres on a `stride` grid), local pixels.
    points: Vec<Vec2>,
    /// Their pixel index in the coverage buffer.
    pixels: Vec<u32>,
    /// Per sample: it lies on an outer contour (not a counter).
    outer: Vec<bool>,
    /// Per glyph: its samples' index range (a glyph's rings are consecutive).
    glyphs: Vec<std::ops::Range<usize>>,
    /// The dead zone, local pixels.
    pub reach: f32,
    /// Width of the Gaussian the gradient is spread with, local pixels (0: raw).
    pub spread: f32,
}

/// The value and how many mask points pulled.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReachValue {
    pub value: f32,
    pub pulling: u32,
}

impl Reach {
    /// `mask` is `size`² (0/1); `rings`/`rest` are the samples at binding
    /// (orientation of each ring decides outer or hole, as in collision).
    pub fn new(mask: &[u8], size: u32, stride: u32, rings: &[Ring], rest: &[Vec2], reach: f32, spread: f32) -> Reach {
        let stride = stride.max(1);
        let (mut points, mut pixels) = (Vec::new(), Vec::new());
        let mut y = stride / 2;
        while y < size {
            let mut x = stride / 2;
            while x < size {
                let i = y * size + x;
                if mask[i as usize] != 0 {
                    points.push(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                    pixels.push(i);
                }
                x += stride;
            }
            y += stride;
        }
        let mut outer = vec![true; rest.len()];
        for r in rings {
            let ring = &rest[r.start as usize..(r.start + r.len) as usize];
            let n = ring.len();
            let is_outer = (0..n).map(|i| ring[i].perp_dot(ring[(i + 1) % n])).sum::<f32>() > 0.0;
            outer[r.start as usize..(r.start + r.len) as usize].fill(is_outer);
        }
        let mut glyphs: Vec<std::ops::Range<usize>> = Vec::new();
        for r in rings {
            let (a, b) = (r.start as usize, (r.start + r.len) as usize);
            match glyphs.get_mut(r.glyph as usize) {
                Some(g) => g.end = b,
                None => {
                    glyphs.resize(r.glyph as usize, a..a);
                    glyphs.push(a..b);
                }
            }
        }
        Reach { points, pixels, outer, glyphs, reach, spread }
    }

    /// Mask points the term looks at.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// Returns `L_reach` and adds `scale · ∂L/∂samples` into `grad`, spread
    /// by [`Reach::spread`]. `coverage` is the word's rendered union at the
    /// mask's size.
    pub fn evaluate(&self, samples: &[Vec2], coverage: &[f32], scale: f32, grad: &mut [Vec2]) -> ReachValue {
        let mut v = ReachValue::default();
        if self.points.is_empty() || samples.is_empty() {
            return v;
        }
        let tree: RTree<Site> =
            RTree::bulk_load(samples.iter().enumerate().map(|(i, p)| Site::new([p.x, p.y], i as u32)).collect());
        let n = self.points.len() as f32;
        let reach2 = self.reach * self.reach;
        let mut pulled: Vec<(usize, Vec2)> = Vec::new();
        for (p, &pix) in self.points.iter().zip(&self.pixels) {
            if coverage[pix as usize] >= 0.5 {
                continue;
            }
            let Some(site) = tree.nearest_neighbor([p.x, p.y]) else { continue };
            let j = site.data as usize;
            let d = samples[j] - *p;
            let d2 = d.length_squared();
            if d2 <= reach2 || !self.outer[j] {
                continue;
            }
            let len = d2.sqrt();
            v.value += (len - self.reach) / n;
            v.pulling += 1;
            pulled.push((j, d * (scale / (len * n))));
        }
        self.spread_into(samples, &pulled, grad);
        v
    }

    /// Adds each pull to the samples of its glyph, Gaussian-weighted by their
    /// distance to the pulled sample (only the pulled sample when `spread` is 0).
    fn spread_into(&self, samples: &[Vec2], pulled: &[(usize, Vec2)], grad: &mut [Vec2]) {
        if self.spread <= 0.0 {
            for &(j, f) in pulled {
                grad[j] += f;
            }
            return;
        }
        // Pulls on one sample add up first: a few distinct sources per glyph.
        let mut sources: Vec<(usize, Vec2)> = pulled.to_vec();
        sources.sort_by_key(|&(j, _)| j);
        sources.dedup_by(|b, a| {
            let same = a.0 == b.0;
            if same {
                a.1 += b.1;
            }
            same
        });
        let inv = 1.0 / (2.0 * self.spread * self.spread);
        let cutoff = 9.0 * self.spread * self.spread;
        for range in &self.glyphs {
            let mine: Vec<(Vec2, Vec2)> =
                sources.iter().filter(|(j, _)| range.contains(j)).map(|&(j, f)| (samples[j], f)).collect();
            if mine.is_empty() {
                continue;
            }
            for k in range.clone() {
                let p = samples[k];
                for &(q, f) in &mine {
                    let d2 = (p - q).length_squared();
                    if d2 < cutoff {
                        grad[k] += f * (-d2 * inv).exp();
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square ring of samples (counter-clockwise in y-down pixels: positive perp_dot sum).
    fn square(x: f32, y: f32, s: f32, per_side: usize) -> Vec<Vec2> {
        let corners = [Vec2::new(x, y), Vec2::new(x + s, y), Vec2::new(x + s, y + s), Vec2::new(x, y + s)];
        let mut out = Vec::new();
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            for i in 0..per_side {
                out.push(a + (b - a) * (i as f32 / per_side as f32));
            }
        }
        out
    }

    /// A 64² mask: a 20² body at the left, a 6² "ear" far to the right.
    fn body_and_ear() -> Vec<u8> {
        let mut m = vec![0u8; 64 * 64];
        for y in 20..40 {
            for x in 4..24 {
                m[y * 64 + x] = 1;
            }
            if (26..32).contains(&y) {
                for x in 50..56 {
                    m[y * 64 + x] = 1;
                }
            }
        }
        m
    }

    /// Coverage of the filled square [x, x+s)².
    fn cover(x: usize, y: usize, s: usize) -> Vec<f32> {
        let mut c = vec![0.0; 64 * 64];
        for yy in y..y + s {
            for xx in x..x + s {
                c[yy * 64 + xx] = 1.0;
            }
        }
        c
    }

    fn reach_for(samples: &[Vec2]) -> Reach {
        let rings = [Ring { start: 0, len: samples.len() as u32, glyph: 0 }];
        Reach::new(&body_and_ear(), 64, 1, &rings, samples, 4.0, 0.0)
    }

    #[test]
    fn far_parts_pull_the_nearest_outline_towards_them() {
        let s = square(4.0, 20.0, 20.0, 8);
        let r = reach_for(&s);
        let mut grad = vec![Vec2::ZERO; s.len()];
        let v = r.evaluate(&s, &cover(4, 20, 20), 1.0, &mut grad);
        assert!(v.pulling == 36 && v.value > 0.0, "{v:?}");
        // Descent moves the right side towards the ear (+x), nothing else.
        let moved: Vec<usize> = (0..s.len()).filter(|&i| grad[i] != Vec2::ZERO).collect();
        assert!(!moved.is_empty());
        for i in moved {
            assert!(s[i].x > 20.0 && -grad[i].x > 0.0, "sample {i} at {:?} gets {:?}", s[i], grad[i]);
        }
    }

    #[test]
    fn covered_or_near_mask_does_not_pull() {
        // The mask hugs the word: every uncovered point is within the dead zone.
        let s = square(48.0, 24.0, 10.0, 8);
        let mut m = vec![0u8; 64 * 64];
        for y in 24..34 {
            for x in 46..60 {
                m[y * 64 + x] = 1;
            }
        }
        let rings = [Ring { start: 0, len: s.len() as u32, glyph: 0 }];
        let r = Reach::new(&m, 64, 1, &rings, &s, 4.0, 0.0);
        let mut grad = vec![Vec2::ZERO; s.len()];
        let v = r.evaluate(&s, &cover(48, 24, 10), 1.0, &mut grad);
        assert_eq!(v, ReachValue::default());
        assert!(grad.iter().all(|g| *g == Vec2::ZERO));
    }

    #[test]
    fn counters_are_not_pulled_closed() {
        // A hole ring (clockwise) nearest to the ear gets nothing.
        let mut s = square(4.0, 20.0, 20.0, 8);
        s.reverse();
        let r = reach_for(&s);
        let mut grad = vec![Vec2::ZERO; s.len()];
        let v = r.evaluate(&s, &cover(4, 20, 20), 1.0, &mut grad);
        assert_eq!(v.pulling, 0);
    }

    /// The gradient against central differences of the value (the nearest
    /// sample stays the same under a small move).
    #[test]
    fn gradient_matches_finite_differences() {
        let s = square(4.0, 20.0, 20.0, 8);
        let r = reach_for(&s);
        let cov = cover(4, 20, 20);
        let mut grad = vec![Vec2::ZERO; s.len()];
        r.evaluate(&s, &cov, 1.0, &mut grad);
        let h = 1e-2;
        let mut checked = 0;
        for i in 0..s.len() {
            for axis in 0..2 {
                let mut a = s.clone();
                let mut b = s.clone();
                a[i][axis] += h;
                b[i][axis] -= h;
                let mut scratch = vec![Vec2::ZERO; s.len()];
                let fa = r.evaluate(&a, &cov, 1.0, &mut scratch).value;
                let fb = r.evaluate(&b, &cov, 1.0, &mut scratch).value;
                let fd = (fa - fb) / (2.0 * h);
                let an = grad[i][axis];
                assert!((fd - an).abs() < 1e-3 + 0.02 * an.abs(), "sample {i} axis {axis}: fd {fd} analytic {an}");
                checked += (an != 0.0) as u32;
            }
        }
        assert!(checked > 0, "some gradient was checked");
    }
}

#[cfg(test)]
mod spread_tests {
    use super::*;

    /// A bar (one outer ring, 40 × 6) and a mask point far beyond its right end.
    fn bar() -> (Vec<Vec2>, Vec<Ring>) {
        let mut s = Vec::new();
        for i in 0..40 {
            s.push(Vec2::new(10.0 + i as f32, 30.0));
        }
        for i in 0..6 {
            s.push(Vec2::new(50.0, 30.0 + i as f32));
        }
        for i in 0..40 {
            s.push(Vec2::new(50.0 - i as f32, 36.0));
        }
        for i in 0..6 {
            s.push(Vec2::new(10.0, 36.0 - i as f32));
        }
        let rings = vec![Ring { start: 0, len: s.len() as u32, glyph: 0 }];
        (s, rings)
    }

    #[test]
    fn the_pull_moves_both_sides_of_a_stroke() {
        let (s, rings) = bar();
        let mut mask = vec![0u8; 64 * 64];
        mask[33 * 64 + 62] = 1;
        let cov = vec![0.0; 64 * 64];
        let raw = Reach::new(&mask, 64, 1, &rings, &s, 2.0, 0.0);
        let wide = Reach::new(&mask, 64, 1, &rings, &s, 2.0, 6.0);
        let (mut g0, mut g1) = (vec![Vec2::ZERO; s.len()], vec![Vec2::ZERO; s.len()]);
        let v0 = raw.evaluate(&s, &cov, 1.0, &mut g0);
        let v1 = wide.evaluate(&s, &cov, 1.0, &mut g1);
        assert_eq!(v0, v1, "spreading changes the gradient, not the value");
        assert_eq!(g0.iter().filter(|g| **g != Vec2::ZERO).count(), 1, "raw: one sample pulled");
        // Both sides of the bar's end move right (descent: −grad), its far end not at all.
        let (top_end, bottom_end) = (39, 47); // (49, 30) and (49, 36)
        assert!(-g1[top_end].x > 0.0 && -g1[bottom_end].x > 0.0, "{:?} {:?}", g1[top_end], g1[bottom_end]);
        assert_eq!(g1[0], Vec2::ZERO);
        // A descent direction of the value.
        let dot: f32 = g0.iter().zip(&g1).map(|(a, b)| a.dot(*b)).sum();
        assert!(dot > 0.0);
    }
}
