//! `L_coll = L_self + λ_inter L_inter`: strokes must not touch.
//!
//! The outline samples of each contour, joined in order, are short segments
//! `q`. For every pair of segments closer than τ,
//! `ReLU²(1 − d_min(q_j, q_k)/τ)` is added; pairs on the same contour are
//! "self", pairs on different contours or glyphs are "inter". Segments
//! within `exclude` steps of each other on one contour are neighbours, not
//! collisions. The sums are divided by the word's glyph count (fixed, so the
//! loss does not jump when pairs come into reach): a mean per glyph. A mean
//! over all segments would make a touching pair a thousandth of the fill
//! term's pull at a 512-pixel canvas, and strokes would merge.
//!
//! `d_min` is the segment–segment distance; for crossing segments the paper
//! has 0, which gives no direction to separate them, so here a crossing pair
//! gets the negative of its smallest endpoint-to-segment distance (how far
//! one endpoint must travel to uncross): continuous at the touching point
//! and pushing the segments back apart.
//!
//! Two strokes of one glyph that the font itself puts closer than τ (the
//! crotch of a K, the strokes of a dense hanzi) keep their own distance as
//! threshold instead (`rest_d` clamped to [τ/4, τ]): the loss forbids
//! getting closer than the design, not being as close as it.
//!
//! Pairs are found on a uniform grid of cell `τ + longest segment`, with
//! each segment filed under its midpoint, so the cost is near-linear.

use super::points::Ring;
use glam::Vec2;
use std::collections::HashMap;

/// Loss values (unweighted means over the word's segments).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CollisionValue {
    pub self_: f32,
    pub inter: f32,
    /// Pairs closer than their threshold.
    pub pairs: u32,
}

pub struct Collision {
    pub tau: f32,
    pub inter_weight: f32,
    exclude: u32,
    /// Per segment (= per sample): the next sample on its ring, ring index,
    /// glyph, position in the ring and ring length.
    next: Vec<u32>,
    ring_of: Vec<u32>,
    glyph_of: Vec<u32>,
    pos: Vec<u32>,
    ring_len: Vec<u32>,
    /// Same-glyph pairs closer than τ at rest: their own threshold.
    rest: HashMap<u64, f32>,
    grid: Grid,
    mids: Vec<(Vec2, f32)>,
    glyphs: u32,
    /// Per ring: an outer contour (positive area at rest) or a hole.
    outer: Vec<bool>,
}

impl Collision {
    /// Prepares the pairs' bookkeeping from the rest positions `rest_pts`.
    pub fn new(rings: &[Ring], rest_pts: &[Vec2], tau: f32, exclude: u32, inter_weight: f32) -> Collision {
        let n = rest_pts.len();
        let (mut next, mut ring_of, mut glyph_of, mut pos, mut ring_len) =
            (vec![0; n], vec![0; n], vec![0; n], vec![0; n], vec![0; n]);
        for (r, ring) in rings.iter().enumerate() {
            for k in 0..ring.len {
                let i = (ring.start + k) as usize;
                next[i] = ring.start + (k + 1) % ring.len;
                ring_of[i] = r as u32;
                glyph_of[i] = ring.glyph;
                pos[i] = k;
                ring_len[i] = ring.len;
            }
        }
        let mut c = Collision {
            tau,
            inter_weight,
            exclude,
            next,
            ring_of,
            glyph_of,
            pos,
            ring_len,
            rest: HashMap::new(),
            grid: Grid::default(),
            mids: Vec::new(),
            outer: rings
                .iter()
                .map(|r| {
                    let ring = &rest_pts[r.start as usize..(r.start + r.len) as usize];
                    let n = ring.len();
                    (0..n).map(|i| ring[i].perp_dot(ring[(i + 1) % n])).sum::<f32>() > 0.0
                })
                .collect(),
            glyphs: rings.iter().map(|r| r.glyph + 1).max().unwrap_or(1),
        };
        let mut rest = HashMap::new();
        c.for_each_pair(rest_pts, |c, a, b| {
            if c.glyph_of[a] != c.glyph_of[b] {
                return;
            }
            let (d, _) = c.distance(rest_pts, a, b);
            if d > 0.0 && d < tau {
                rest.insert(key(a, b), d.clamp(0.25 * tau, tau));
            }
        });
        c.rest = rest;
        c
    }

    /// Returns the loss and adds `scale · ∂(L_self + λ_inter L_inter)/∂p` into `grad`.
    pub fn evaluate(&mut self, pts: &[Vec2], scale: f32, grad: &mut [Vec2]) -> CollisionValue {
        let n = self.glyphs.max(1) as f32;
        let mut v = CollisionValue::default();
        self.for_each_pair(pts, |c, a, b| {
            let tau =
                if c.glyph_of[a] == c.glyph_of[b] { c.rest.get(&key(a, b)).copied().unwrap_or(c.tau) } else { c.tau };
            let (d, dg) = c.distance(pts, a, b);
            let r = 1.0 - d / tau;
            if r <= 0.0 {
                return;
            }
            let self_pair = c.ring_of[a] == c.ring_of[b];
            if self_pair {
                v.self_ += r * r;
            } else {
                v.inter += r * r;
            }
            v.pairs += 1;
            let w = if self_pair { 1.0 } else { c.inter_weight };
            // ∂(r²)/∂d = −2r/τ.
            let k = -2.0 * r / tau * w * scale / n;
            grad[a] += dg[0] * k;
            grad[c.next[a] as usize] += dg[1] * k;
            grad[b] += dg[2] * k;
            grad[c.next[b] as usize] += dg[3] * k;
        });
        v.self_ /= n;
        v.inter /= n;
        v
    }

    /// Signed distance of segments `a` and `b` and its gradient with respect
    /// to `[a0, a1, b0, b1]`.
    fn distance(&self, pts: &[Vec2], a: usize, b: usize) -> (f32, [Vec2; 4]) {
        let (ra, rb) = (self.ring_of[a] as usize, self.ring_of[b] as usize);
        let bad_side = if ra == rb {
            None
        } else if self.glyph_of[a] != self.glyph_of[b] {
            Some(true)
        } else {
            Some(self.outer[ra] && self.outer[rb])
        };
        seg_distance(pts[a], pts[self.next[a] as usize], pts[b], pts[self.next[b] as usize], bad_side)
    }

    /// Calls `f` once for every pair of segments that may be within τ,
    /// neighbours on one ring excluded.
    fn for_each_pair(&mut self, pts: &[Vec2], mut f: impl FnMut(&Self, usize, usize)) {
        let n = pts.len();
        if n == 0 {
            return;
        }
        // Midpoints and half-lengths: two segments can only be within τ when
        // their midpoints are within τ plus both half-lengths.
        let mut mids = std::mem::take(&mut self.mids);
        mids.clear();
        mids.extend((0..n).map(|i| {
            let (p, q) = (pts[i], pts[self.next[i] as usize]);
            ((p + q) * 0.5, 0.5 * p.distance(q))
        }));
        let longest = mids.iter().fold(0.0f32, |m, x| m.max(x.1));
        let reach = self.tau + 2.0 * longest;
        let mut grid = std::mem::take(&mut self.grid);
        grid.build(mids.iter().map(|m| m.0), n, reach);
        for a in 0..n {
            let (ma, ha) = mids[a];
            let (cx, cy) = grid.cell(ma);
            for gy in cy.saturating_sub(1)..=(cy + 1).min(grid.ny - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(grid.nx - 1) {
                    let c = (gy * grid.nx + gx) as usize;
                    for &b in &grid.order[grid.start[c] as usize..grid.start[c + 1] as usize] {
                        let b = b as usize;
                        if b <= a {
                            continue;
                        }
                        let (mb, hb) = mids[b];
                        let r = self.tau + ha + hb;
                        if ma.distance_squared(mb) > r * r || self.neighbours(a, b) {
                            continue;
                        }
                        f(self, a, b);
                    }
                }
            }
        }
        self.grid = grid;
        self.mids = mids;
    }

    fn neighbours(&self, a: usize, b: usize) -> bool {
        if self.ring_of[a] != self.ring_of[b] {
            return false;
        }
        let len = self.ring_len[a];
        let d = self.pos[a].abs_diff(self.pos[b]);
        d.min(len - d) <= self.exclude
    }
}

fn key(a: usize, b: usize) -> u64 {
    ((a.min(b) as u64) << 32) | a.max(b) as u64
}

/// Distance from `p` to segment `s0 s1`, the foot's parameter and the unit
/// direction from the foot to `p`.
#[inline]
fn point_segment(p: Vec2, s0: Vec2, s1: Vec2) -> (f32, f32, Vec2) {
    let e = s1 - s0;
    let l2 = e.length_squared();
    let u = if l2 > 0.0 { ((p - s0).dot(e) / l2).clamp(0.0, 1.0) } else { 0.0 };
    let v = p - (s0 + e * u);
    let d = v.length();
    // On the segment (touching, or collinear overlap): push along its outward normal.
    let n = if d > 0.0 {
        v / d
    } else if l2 > 0.0 {
        outward(e) / l2.sqrt()
    } else {
        Vec2::ZERO
    };
    (d, u, n)
}

/// The outward normal (unnormalised) of a contour edge `e` (see [`crate::render::edge_gradient`]).
#[inline]
fn outward(e: Vec2) -> Vec2 {
    Vec2::new(e.y, -e.x)
}

#[inline]
fn orient(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    (b - a).perp_dot(c - a)
}

/// Signed segment–segment distance and its gradient with respect to
/// `[a0, a1, b0, b1]`. The nearest pair of points of two segments always
/// includes an endpoint, and at the minimiser the foot's parameter is
/// stationary, so the gradient is the point–segment one.
///
/// `ink_side`: segments of two different glyphs, oriented as contours (ink
/// on the inner side of each). The distance is negative when the nearest
/// endpoint lies on the ink side of the other segment (its foot strictly
/// inside that segment): a signed distance
/// field of the other glyph near its boundary, so a glyph pushed into
/// another is pushed out again (boundaries alone cannot say that: two
/// overlapping glyphs' boundaries cross at two points that merely slide).
/// Otherwise (one glyph's own strokes, where a hole's edge rightly lies on
/// the ink side of the outer contour) the distance is negative when the
/// segments cross.
pub fn seg_distance(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2, bad_side: Option<bool>) -> (f32, [Vec2; 4]) {
    let cands = [
        (point_segment(a0, b0, b1), 0, 2, 3),
        (point_segment(a1, b0, b1), 1, 2, 3),
        (point_segment(b0, a0, a1), 2, 0, 1),
        (point_segment(b1, a0, a1), 3, 0, 1),
    ];
    let ((d, u, n), p, s0, s1) = cands.into_iter().min_by(|x, y| x.0.0.total_cmp(&y.0.0)).expect("four candidates");
    let mut g = [Vec2::ZERO; 4];
    g[p] = n;
    g[s0] = -n * (1.0 - u);
    g[s1] = -n * u;
    let pts = [a0, a1, b0, b1];
    let negative = match bad_side {
        // Only where the foot is inside the segment: beside a corner, the
        // side of one edge's line says nothing about the glyph.
        Some(ink) => d > 0.0 && u > 0.0 && u < 1.0 && (n.dot(outward(pts[s1] - pts[s0])) < 0.0) == ink,
        None => orient(a0, a1, b0) * orient(a0, a1, b1) < 0.0 && orient(b0, b1, a0) * orient(b0, b1, a1) < 0.0,
    };
    if negative { (-d, g.map(|v| -v)) } else { (d, g) }
}

/// A uniform grid of segment midpoints, rebuilt every evaluation (counting
/// sort into reused buffers).
#[derive(Default)]
struct Grid {
    origin: Vec2,
    cell: f32,
    nx: u32,
    ny: u32,
    start: Vec<u32>,
    order: Vec<u32>,
    cell_of: Vec<u32>,
    fill: Vec<u32>,
}

impl Grid {
    fn build(&mut self, mids: impl Iterator<Item = Vec2> + Clone, n: usize, reach: f32) {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for m in mids.clone() {
            lo = lo.min(m);
            hi = hi.max(m);
        }
        let ext = (hi - lo).max(Vec2::splat(1e-3));
        // At most 512 cells a side: wider cells only cost more candidate pairs.
        self.cell = reach.max(ext.x / 512.0).max(ext.y / 512.0).max(1e-3);
        self.origin = lo;
        self.nx = (ext.x / self.cell) as u32 + 1;
        self.ny = (ext.y / self.cell) as u32 + 1;
        let cells = (self.nx * self.ny) as usize;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        self.cell_of.clear();
        for m in mids {
            let (cx, cy) = self.cell(m);
            let c = cy * self.nx + cx;
            self.cell_of.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.order.clear();
        self.order.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..cells]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.order[self.fill[c as usize] as usize] = i as u32;
            self.fill[c as usize] += 1;
        }
    }

    #[inline]
    fn cell(&self, m: Vec2) -> (u32, u32) {
        let q = (m - self.origin) / self.cell;
        ((q.x.max(0.0) as u32).min(self.nx - 1), (q.y.max(0.0) as u32).min(self.ny - 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    /// A ring of `n` points on an ellipse.
    fn ellipse(c: Vec2, r: Vec2, n: usize, phase: f32) -> Vec<Vec2> {
        (0..n)
            .map(|i| {
                let t = phase + i as f32 / n as f32 * std::f32::consts::TAU;
                c + Vec2::new(r.x * t.cos(), r.y * t.sin())
            })
            .collect()
    }

    /// Two glyphs: a ring that nearly touches a second one (inter), and a
    /// pinched ring whose two sides come close (self).
    fn scene() -> (Vec<Ring>, Vec<Vec2>) {
        let mut pts = ellipse(Vec2::new(10.0, 10.0), Vec2::new(6.0, 4.0), 24, 0.1);
        let mut pinched = ellipse(Vec2::new(22.3, 10.5), Vec2::new(6.0, 1.0), 24, 0.05);
        for p in &mut pinched {
            p.y += 0.4 * (p.x - 22.0).sin();
        }
        let rings = vec![Ring { start: 0, len: 24, glyph: 0 }, Ring { start: 24, len: 24, glyph: 1 }];
        pts.extend(pinched);
        (rings, pts)
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (rings, rest) = scene();
        // Rest far apart: no same-glyph thresholds; then the test positions.
        let far: Vec<Vec2> = rest.iter().map(|&p| p * 10.0).collect();
        let mut coll = Collision::new(&rings, &far, 1.5, 2, 0.7);
        let mut g = vec![Vec2::ZERO; rest.len()];
        let v = coll.evaluate(&rest, 1.0, &mut g);
        assert!(v.self_ > 0.0 && v.inter > 0.0 && v.pairs > 4, "{v:?}");
        let x: Vec<f64> = rest.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let num = fd::gradient(&x, 1e-3, |x| {
            let pts: Vec<Vec2> = x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect();
            let v = coll.evaluate(&pts, 1.0, &mut vec![Vec2::ZERO; pts.len()]);
            (v.self_ + 0.7 * v.inter) as f64
        });
        let g: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let scale = num.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        fd::assert_close(&g, &num, 5e-2, 1e-2 * scale);
    }

    #[test]
    fn crossing_segments_have_negative_distance_and_separating_gradient() {
        let (a0, a1, b0, b1) = (Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(1.0, -0.5), Vec2::new(1.5, 3.0));
        let (d, g) = seg_distance(a0, a1, b0, b1, None);
        assert!((d + 0.5).abs() < 1e-5, "{d}");
        let num = fd::gradient(&[b0.y as f64], 1e-3, |y| {
            seg_distance(a0, a1, Vec2::new(1.0, y[0] as f32), b1, None).0 as f64
        });
        assert!((num[0] - g[2].y as f64).abs() < 1e-3);
        // Raising b0 towards the other segment makes d larger (uncrosses).
        assert!(g[2].y > 0.0);
        // Across glyphs: an edge running +x has outward normal −y (up on
        // screen), so a point below it is on its ink side.
        let inside = Vec2::new(2.0, 1.0);
        let (d, _) = seg_distance(a0, a1, inside, inside + Vec2::new(0.0, 3.0), Some(true));
        assert!((d + 1.0).abs() < 1e-5, "{d}");
        let outside = Vec2::new(2.0, -1.0);
        let (d, _) = seg_distance(a0, a1, outside, outside - Vec2::new(0.0, 3.0), Some(true));
        assert!((d - 1.0).abs() < 1e-5, "{d}");
    }

    #[test]
    fn grid_finds_what_brute_force_finds() {
        let (rings, pts) = scene();
        let far: Vec<Vec2> = pts.iter().map(|&p| p * 10.0).collect();
        let mut coll = Collision::new(&rings, &far, 1.5, 2, 1.0);
        let v = coll.evaluate(&pts, 1.0, &mut vec![Vec2::ZERO; pts.len()]);
        let mut brute = 0.0;
        for a in 0..pts.len() {
            for b in a + 1..pts.len() {
                let reach = 1.5 + 2.0;
                let (ma, mb) =
                    ((pts[a] + pts[coll.next[a] as usize]) * 0.5, (pts[b] + pts[coll.next[b] as usize]) * 0.5);
                if coll.neighbours(a, b) || (ma.x - mb.x).abs() > reach || (ma.y - mb.y).abs() > reach {
                    continue;
                }
                let (d, _) = coll.distance(&pts, a, b);
                brute += (1.0 - d / 1.5).max(0.0).powi(2);
            }
        }
        assert!(((v.self_ + v.inter) * 2.0 - brute).abs() < 1e-4, "{v:?} vs {brute}");
    }

    #[test]
    fn design_distances_are_not_penalised() {
        let (rings, pts) = scene();
        let mut coll = Collision::new(&rings, &pts, 1.5, 2, 1.0);
        let v = coll.evaluate(&pts, 1.0, &mut vec![Vec2::ZERO; pts.len()]);
        assert!(v.self_ < 1e-3, "the pinch was there at rest: {v:?}");
        assert!(v.inter > 0.0, "other glyphs always keep τ");
    }
}
