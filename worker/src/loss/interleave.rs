//! `L_cell`: neighbouring glyphs keep to their own cells along the row.
//!
//! The overlap term costs shared ink and the gap term close outlines, but
//! neither sees two glyphs slid into each other with their strokes apart: 小
//! set inside the hook of 鸟, a letter tucked under its neighbour's arm. Both
//! read as one glyph. Along the line between two neighbours' centroids,
//! `u = (c_{i+1} − c_i)/|·|`, glyph `i` should end where glyph `i + 1`
//! begins; how far it reaches past it, as a share of the pair's size `h`, is
//! its penetration
//!
//! `pen = (max_{p ∈ i} p·u − min_{q ∈ i+1} q·u) / h`,
//!
//! with soft extremes (log-sum-exp at temperature `τ·h`) so the gradient
//! spreads over the points near them. What the font itself does (A under T's
//! arm) is allowed: `L_cell = mean_i ReLU(pen_i − allow_i)²` with `allow_i` the
//! pair's penetration as typeset. The gradient reaches the points directly
//! and through `u`, `∂u/∂v = (I − u uᵀ)/|v|`, and the centroids, the mean of
//! each glyph's control points.

use glam::Vec2;

/// Soft extremes' temperature, as a share of the pair's size.
pub const CELL_TEMPERATURE: f32 = 0.01;
/// Allowed past the typeset penetration (the soft extremes read a little
/// deeper than the hard ones), share of the pair's size.
pub const CELL_MARGIN: f32 = 0.05;

/// A neighbouring pair as bound: its size and its allowed penetration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellPair {
    /// Index of the first glyph (the pair is `i`, `i + 1`).
    pub first: usize,
    /// The pair's size, pixels: `√` of the glyphs' mean area at binding.
    pub h: f32,
    /// Penetration the typeset word has between them (share of its size, ≥ 0).
    pub allow: f32,
    /// The soft extremes' temperature, pixels (`CELL_TEMPERATURE · h`).
    pub t: f32,
}

fn centroid(p: &[Vec2]) -> Vec2 {
    p.iter().copied().sum::<Vec2>() / p.len().max(1) as f32
}

/// The hard penetration of `b` by `a` along their centroids' line, as a
/// share of `h` (negative: a gap). For the typeset word, where it is exact.
pub fn penetration(a: &[Vec2], b: &[Vec2], h: f32) -> f32 {
    let u = (centroid(b) - centroid(a)).normalize_or_zero();
    let amax = a.iter().map(|p| p.dot(u)).fold(f32::MIN, f32::max);
    let bmin = b.iter().map(|q| q.dot(u)).fold(f32::MAX, f32::min);
    (amax - bmin) / h.max(1e-6)
}

/// Soft max of `s` at temperature `t`, and its softmax weights into `w`.
fn soft_max(s: &[f32], t: f32, w: &mut Vec<f32>) -> f32 {
    let m = s.iter().copied().fold(f32::MIN, f32::max);
    w.clear();
    w.extend(s.iter().map(|&x| ((x - m) / t).exp()));
    let z: f32 = w.iter().sum();
    for x in w.iter_mut() {
        *x /= z;
    }
    m + t * z.ln()
}

/// Returns `L_cell` over `pairs` and adds `∂L/∂P` into `grads` (per glyph,
/// one entry per point of `glyphs[i]`).
pub fn cells(glyphs: &[Vec<Vec2>], pairs: &[CellPair], grads: &mut [Vec<Vec2>]) -> f32 {
    if pairs.is_empty() {
        return 0.0;
    }
    let k = 1.0 / pairs.len() as f32;
    let (mut wa, mut wb, mut sa, mut sb) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut value = 0.0;
    for pair in pairs {
        let (i, j) = (pair.first, pair.first + 1);
        let (a, b) = (&glyphs[i], &glyphs[j]);
        if a.is_empty() || b.is_empty() {
            continue;
        }
        let v = centroid(b) - centroid(a);
        let len = v.length();
        if len < 1e-6 {
            continue;
        }
        let u = v / len;
        let t = pair.t.max(1e-6);
        sa.clear();
        sa.extend(a.iter().map(|p| p.dot(u)));
        sb.clear();
        sb.extend(b.iter().map(|q| -q.dot(u)));
        let amax = soft_max(&sa, t, &mut wa);
        let bmin = -soft_max(&sb, t, &mut wb);
        let pen = (amax - bmin) / pair.h;
        let over = pen - pair.allow;
        if over <= 0.0 {
            continue;
        }
        value += k * over * over;
        // ∂L/∂(amax − bmin).
        let g = 2.0 * k * over / pair.h;
        // Through the points at fixed u, and ∂/∂u = Σ wa p − Σ wb q.
        let mut du = Vec2::ZERO;
        for ((p, w), d) in a.iter().zip(&wa).zip(grads[i].iter_mut()) {
            *d += g * w * u;
            du += *w * *p;
        }
        for ((q, w), d) in b.iter().zip(&wb).zip(grads[j].iter_mut()) {
            *d -= g * w * u;
            du -= *w * *q;
        }
        let dv = (du - u * u.dot(du)) / len * g;
        // v = c_j − c_i, each centroid the mean of its glyph's points.
        let (ni, nj) = (a.len() as f32, b.len() as f32);
        for d in grads[j].iter_mut() {
            *d += dv / nj;
        }
        for d in grads[i].iter_mut() {
            *d -= dv / ni;
        }
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    fn square(c: Vec2, r: f32) -> Vec<Vec2> {
        (0..12)
            .map(|k| {
                let a = k as f32 / 12.0 * std::f32::consts::TAU;
                c + Vec2::new(a.cos(), a.sin()) * r * (1.0 + 0.1 * (3.0 * a).sin())
            })
            .collect()
    }

    #[test]
    fn gradient_matches_finite_differences() {
        // Three glyphs slid into each other along a bent row.
        let glyphs = vec![
            square(Vec2::new(0.0, 0.0), 10.0),
            square(Vec2::new(14.0, 3.0), 9.0),
            square(Vec2::new(26.0, -2.0), 8.0),
        ];
        let pairs =
            [CellPair { first: 0, h: 15.0, allow: 0.1, t: 0.15 }, CellPair { first: 1, h: 14.0, allow: 0.0, t: 0.14 }];
        let sizes: Vec<usize> = glyphs.iter().map(Vec::len).collect();
        let unflat = |x: &[f64]| {
            let mut out = Vec::new();
            let mut at = 0;
            for &n in &sizes {
                out.push((0..n).map(|k| Vec2::new(x[2 * (at + k)] as f32, x[2 * (at + k) + 1] as f32)).collect());
                at += n;
            }
            out
        };
        let zero = || sizes.iter().map(|&n| vec![Vec2::ZERO; n]).collect::<Vec<_>>();
        let mut g = zero();
        let value = cells(&glyphs, &pairs, &mut g);
        assert!(value > 0.01, "the pairs interpenetrate: {value}");
        let x: Vec<f64> = glyphs.iter().flatten().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let num = fd::gradient(&x, 1e-2, |x| cells(&unflat(x), &pairs, &mut zero()) as f64);
        let g: Vec<f64> = g.iter().flatten().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let floor = 0.01 * g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        fd::assert_close(&g, &num, 2e-2, floor);
    }

    #[test]
    fn glyphs_in_their_own_cells_cost_nothing_and_the_font_sets_the_allowance() {
        let a = square(Vec2::ZERO, 10.0);
        let apart = square(Vec2::new(25.0, 0.0), 10.0);
        let into = square(Vec2::new(12.0, 0.0), 10.0);
        let pair = CellPair { first: 0, h: 17.0, allow: 0.0, t: 0.17 };
        assert_eq!(cells(&[a.clone(), apart], &[pair], &mut [vec![Vec2::ZERO; 12], vec![Vec2::ZERO; 12]]), 0.0);
        let mut g = [vec![Vec2::ZERO; 12], vec![Vec2::ZERO; 12]];
        assert!(cells(&[a.clone(), into.clone()], &[pair], &mut g) > 0.0);
        // Descent pushes them apart along the row.
        assert!(g[0].iter().sum::<Vec2>().x > 0.0 && g[1].iter().sum::<Vec2>().x < 0.0);
        // As deep as the typeset word: free.
        let allow = penetration(&a, &into, 17.0) + 0.05;
        let typeset = CellPair { allow, ..pair };
        assert_eq!(cells(&[a, into], &[typeset], &mut [vec![Vec2::ZERO; 12], vec![Vec2::ZERO; 12]]), 0.0);
    }
}
