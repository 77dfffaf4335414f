//! `L_gap`: neighbouring glyphs keep a gap at the global level.
//!
//! The overlap term costs only shared ink, so the fill packs neighbours edge
//! to edge (く runs into だ and the pair reads as one kana; C, A and M of
//! CAMEL as one blob), and the local level then spends its first iterations
//! pushing them apart at a cost in shape. Here the outlines of glyphs `i` and
//! `i + 1` (reading order) are sampled at `m` fixed parameters per segment,
//! and each pair of samples closer than `τ` costs `(1 − d/τ)²`:
//! `L_gap = 1/(n − 1) Σᵢ Σ_{p ∈ i, q ∈ i+1} ReLU(1 − |p − q|/τ)² / m²`.
//! Fixed parameters (not a spacing along the current curve) keep the term
//! smooth; the global level's segments are short at binding, so `m` samples
//! per segment are about evenly spaced. A sample is `Σₖ bₖ(t) Pₖ` on its
//! cubic, so its gradient goes to the control points by the Bernstein weights.

use crate::geom::{Cubic, Outline};
use glam::Vec2;
use std::collections::HashMap;

/// One outline sample: where it is, and which control points (flat index
/// into the outline's points) and weights make it.
struct Sample {
    at: Vec2,
    first: usize,
    weights: [f32; 4],
}

fn samples(o: &Outline, m: usize) -> Vec<Sample> {
    let mut out = Vec::new();
    for (i, s) in o.contours.iter().flat_map(|c| c.segments.iter()).enumerate() {
        for k in 0..m {
            let t = k as f32 / m as f32;
            out.push(Sample { at: s.eval(t), first: 4 * i, weights: Cubic::basis(t) });
        }
    }
    out
}

/// Returns `L_gap` for `outlines` in reading order and adds `∂L/∂P` into
/// `grads[i]` (one entry per control point of glyph `i`, in
/// [`Outline::points`] order). `m` samples per segment.
pub fn gap(outlines: &[Outline], tau: f32, m: usize, grads: &mut [Vec<Vec2>]) -> f32 {
    let n = outlines.len();
    let m = m.max(1);
    if n < 2 || tau <= 0.0 {
        return 0.0;
    }
    let k = 1.0 / ((n - 1) * m * m) as f64;
    let cell = |p: Vec2| ((p.x / tau).floor() as i32, (p.y / tau).floor() as i32);
    let mut value = 0.0f64;
    let mut next = samples(&outlines[0], m);
    for i in 0..n - 1 {
        let a = std::mem::replace(&mut next, samples(&outlines[i + 1], m));
        let b = &next;
        let mut grid: HashMap<(i32, i32), Vec<u32>> = HashMap::new();
        for (j, q) in b.iter().enumerate() {
            grid.entry(cell(q.at)).or_default().push(j as u32);
        }
        for p in &a {
            let (cx, cy) = cell(p.at);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let Some(near) = grid.get(&(cx + dx, cy + dy)) else { continue };
                    for &j in near {
                        let q = &b[j as usize];
                        let v = p.at - q.at;
                        let d = v.length();
                        if d >= tau || d < 1e-6 {
                            continue;
                        }
                        let r = 1.0 - d / tau;
                        value += k * (r * r) as f64;
                        // ∂/∂p of k r² = −2k r / τ · v / d.
                        let g = v * (-2.0 * k as f32 * r / (tau * d));
                        for (c, w) in p.weights.iter().enumerate() {
                            grads[i][p.first + c] += g * *w;
                        }
                        for (c, w) in q.weights.iter().enumerate() {
                            grads[i + 1][q.first + c] -= g * *w;
                        }
                    }
                }
            }
        }
    }
    value as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Contour;
    use crate::loss::fd;

    fn blob(x: f32, y: f32, r: f32) -> Outline {
        let pts: Vec<Vec2> = (0..7)
            .map(|k| {
                let a = k as f32 / 7.0 * std::f32::consts::TAU;
                Vec2::new(x + r * a.cos() * (1.0 + 0.2 * (3.0 * a).sin()), y + r * a.sin())
            })
            .collect();
        Outline { contours: vec![Contour::from_polygon(&pts)] }
    }

    fn word() -> Vec<Outline> {
        vec![blob(20.0, 20.0, 10.0), blob(41.0, 22.0, 10.0), blob(60.0, 18.0, 9.0)]
    }

    fn flat(os: &[Outline]) -> Vec<f64> {
        os.iter().flat_map(|o| o.points().flat_map(|p| [p.x as f64, p.y as f64])).collect()
    }

    fn unflat(x: &[f64], like: &[Outline]) -> Vec<Outline> {
        let mut it = x.chunks_exact(2).map(|c| Vec2::new(c[0] as f32, c[1] as f32));
        like.iter()
            .map(|o| {
                let mut o = o.clone();
                for s in o.contours.iter_mut().flat_map(|c| c.segments.iter_mut()) {
                    for p in &mut s.0 {
                        *p = it.next().unwrap();
                    }
                }
                o
            })
            .collect()
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let os = word();
        let (tau, m) = (6.0, 6);
        let mut grads: Vec<Vec<Vec2>> = os.iter().map(|o| vec![Vec2::ZERO; o.points().count()]).collect();
        let v = gap(&os, tau, m, &mut grads);
        assert!(v > 0.0, "the blobs are within τ of each other");
        let analytic: Vec<f64> = grads.iter().flatten().flat_map(|g| [g.x as f64, g.y as f64]).collect();
        let numeric = fd::gradient(&flat(&os), 1e-2, |x| {
            let os2 = unflat(x, &os);
            let mut scratch: Vec<Vec<Vec2>> = os2.iter().map(|o| vec![Vec2::ZERO; o.points().count()]).collect();
            gap(&os2, tau, m, &mut scratch) as f64
        });
        fd::assert_close(&analytic, &numeric, 2e-2, 1e-3);
    }

    #[test]
    fn glyphs_apart_cost_nothing_and_closer_costs_more() {
        let grads = |os: &[Outline]| os.iter().map(|o| vec![Vec2::ZERO; o.points().count()]).collect::<Vec<_>>();
        let apart = vec![blob(20.0, 20.0, 10.0), blob(50.0, 20.0, 10.0)];
        assert_eq!(gap(&apart, 4.0, 8, &mut grads(&apart)), 0.0);
        let near = vec![blob(20.0, 20.0, 10.0), blob(42.0, 20.0, 10.0)];
        let nearer = vec![blob(20.0, 20.0, 10.0), blob(41.0, 20.0, 10.0)];
        let (a, b) = (gap(&near, 4.0, 8, &mut grads(&near)), gap(&nearer, 4.0, 8, &mut grads(&nearer)));
        assert!(b > a && a > 0.0, "{a} {b}");
        // The pull pushes the right glyph right and the left one left.
        let mut g = grads(&nearer);
        gap(&nearer, 4.0, 8, &mut g);
        let sum = |v: &[Vec2]| v.iter().copied().sum::<Vec2>();
        assert!(
            sum(&g[1]).x < 0.0 && sum(&g[0]).x > 0.0,
            "descent moves them apart: {:?} {:?}",
            sum(&g[0]),
            sum(&g[1])
        );
    }
}
