//! Glyph balance (not in the paper): every glyph keeps a legible share of
//! the word's size and its own proportions.
//!
//! Area uniformity compares each glyph with where the layout put it, so a
//! glyph the layout started small (a thin tail, a narrow cell) may stay
//! small, and a lattice may flatten a glyph without changing its area. A
//! word reads only while each of its glyphs does: a tiny B, a slab of an A,
//! a 马 flattened into a tail do not. Two terms:
//!
//! - **size** `L_size = mean_i ReLU(|ℓ_i − ℓ̄| − ln f)²`, ℓ_i = ½ ln(A_i / A_i^em)
//!   the glyph's linear scale (its area over its undeformed area in em²) and
//!   ℓ̄ their mean: no glyph is more than f times smaller (or larger) than the
//!   word's geometric-mean glyph. Measured against the font's glyph, not the
//!   layout's, so the layout cannot starve one.
//! - **aspect** `L_asp = ReLU(|a − a₀| − ln k)²` per glyph, a = ½ ln(σ_x² / σ_y²)
//!   the log aspect of its control points' spread on the page (glyphs stay
//!   upright, so x and y are its width and height) and a₀ the undeformed
//!   glyph's: it may be k times wider or narrower than designed for free.
//!
//! With σ_x² = mean_k (x_k − x̄)², `∂σ_x²/∂x_k = 2 (x_k − x̄) / N` (the mean's
//! own derivative sums to zero), hence
//! `∂a/∂p_k = ((x_k − x̄) / (N σ_x²), −(y_k − ȳ) / (N σ_y²))`.

use glam::Vec2;

/// A glyph's linear scale: `½ ln(area / undeformed area)`.
pub fn log_scale(area: f32, em_area: f32) -> f32 {
    0.5 * (area.max(1e-6) / em_area.max(1e-9)).ln()
}

/// Returns `L_size` of the glyphs' log scales `scales` (see [`log_scale`]),
/// free within `ln f = free`, and adds `∂L/∂ℓ_i` into `grad`.
pub fn size_balance(scales: &[f32], free: f32, grad: &mut [f32]) -> f32 {
    let n = scales.len();
    if n < 2 {
        return 0.0;
    }
    let nf = n as f32;
    let mean = scales.iter().sum::<f32>() / nf;
    let mut value = 0.0;
    // e_i = ∂L/∂ℓ_i holding ℓ̄ fixed; ℓ̄ moves with every ℓ_i by 1/n.
    let e: Vec<f32> = scales
        .iter()
        .map(|&l| {
            let d = l - mean;
            let excess = (d.abs() - free).max(0.0);
            value += excess * excess / nf;
            2.0 * excess * d.signum() / nf
        })
        .collect();
    let mean_e = e.iter().sum::<f32>() / nf;
    for (g, ei) in grad.iter_mut().zip(&e) {
        *g += ei - mean_e;
    }
    value
}

/// The log aspect `½ ln(σ_x² / σ_y²)` of `points` (0 for fewer than two).
pub fn log_aspect(points: &[Vec2]) -> f32 {
    let (vx, vy, _) = spread(points);
    0.5 * (vx / vy).ln()
}

/// Variances along x and y (floored) and the mean.
fn spread(points: &[Vec2]) -> (f32, f32, Vec2) {
    let n = points.len().max(1) as f32;
    let c = points.iter().copied().sum::<Vec2>() / n;
    let v = points.iter().map(|&p| (p - c) * (p - c)).sum::<Vec2>() / n;
    (v.x.max(1e-6), v.y.max(1e-6), c)
}

/// Returns `L_asp` of one glyph at `points` against its undeformed log aspect
/// `rest`, free within `ln k = free`, and adds `∂L/∂p_k` into `grad`.
pub fn aspect(points: &[Vec2], rest: f32, free: f32, grad: &mut [Vec2]) -> f32 {
    if points.len() < 2 {
        return 0.0;
    }
    let (vx, vy, c) = spread(points);
    let d = 0.5 * (vx / vy).ln() - rest;
    let excess = (d.abs() - free).max(0.0);
    if excess == 0.0 {
        return 0.0;
    }
    let k = 2.0 * excess * d.signum() / points.len() as f32;
    for (g, &p) in grad.iter_mut().zip(points) {
        let q = p - c;
        *g += k * Vec2::new(q.x / vx, -q.y / vy);
    }
    excess * excess
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn size_gradient_matches_finite_differences() {
        // One glyph starved, one swollen, the others within the free band.
        let l = [0.1f64, -0.9, 0.0, 0.6, 0.05];
        let free = 0.25;
        let lf: Vec<f32> = l.iter().map(|&v| v as f32).collect();
        let mut g = vec![0.0f32; 5];
        let v = size_balance(&lf, free, &mut g);
        assert!(v > 0.0);
        let num = fd::gradient(&l, 1e-3, |x| {
            let xf: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            size_balance(&xf, free, &mut [0.0; 5]) as f64
        });
        let g: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-4);
    }

    #[test]
    fn a_starved_glyph_is_pushed_up_and_balanced_glyphs_cost_nothing() {
        let mut g = vec![0.0f32; 3];
        assert_eq!(size_balance(&[0.0, 0.1, -0.1], 0.25, &mut g), 0.0);
        assert!(g.iter().all(|&x| x == 0.0));
        // The second glyph at a third of the others' linear size.
        let l = [0.0, (1.0f32 / 3.0).ln(), 0.0];
        let v = size_balance(&l, 0.25, &mut g);
        assert!(v > 0.0);
        assert!(g[1] < 0.0, "descent grows the starved glyph: {g:?}");
        assert!(g[0] > 0.0 && g[2] > 0.0, "and shrinks the others a little: {g:?}");
        assert!(g[1].abs() > g[0].abs());
        // A uniform scale of the whole word changes nothing.
        let shifted: Vec<f32> = l.iter().map(|x| x + 0.7).collect();
        assert!((size_balance(&shifted, 0.25, &mut [0.0; 3]) - v).abs() < 1e-6);
    }

    #[test]
    fn log_scale_is_the_linear_scale() {
        // A glyph of 2 em² drawn at 40 px per em covers 3200 px².
        assert!((log_scale(3200.0, 2.0) - 40f32.ln()).abs() < 1e-5);
    }

    fn glyph() -> Vec<Vec2> {
        // An irregular cloud, a little taller than wide.
        [(0.0, 0.0), (3.0, 0.5), (2.5, 4.0), (-0.5, 3.0), (1.0, 5.5), (1.5, 2.0), (-1.0, 1.0)]
            .iter()
            .map(|&(x, y)| Vec2::new(x, y))
            .collect()
    }

    #[test]
    fn aspect_measures_a_stretch() {
        let rest = glyph();
        let a0 = log_aspect(&rest);
        let wide: Vec<Vec2> = rest.iter().map(|p| Vec2::new(3.0 * p.x + 7.0, 1.5 * p.y - 2.0)).collect();
        assert!((log_aspect(&wide) - a0 - 2f32.ln()).abs() < 1e-5, "twice as wide for its height");
        let mut g = vec![Vec2::ZERO; rest.len()];
        assert_eq!(aspect(&wide, a0, 2f32.ln() + 1e-3, &mut g), 0.0, "free within the factor");
        let v = aspect(&wide, a0, 1.5f32.ln(), &mut g);
        assert!((v - (2f32.ln() - 1.5f32.ln()).powi(2)).abs() < 1e-4);
    }

    #[test]
    fn aspect_gradient_matches_finite_differences() {
        let rest = glyph();
        let a0 = log_aspect(&rest);
        // Flattened to a slab and sheared, so the points disagree.
        let def: Vec<Vec2> = rest.iter().map(|p| Vec2::new(2.6 * p.x + 0.3 * p.y, 0.6 * p.y)).collect();
        let free = 1.3f32.ln();
        let mut g = vec![Vec2::ZERO; def.len()];
        assert!(aspect(&def, a0, free, &mut g) > 0.0);
        let x: Vec<f64> = def.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let num = fd::gradient(&x, 1e-3, |x| {
            let pts: Vec<Vec2> = x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect();
            aspect(&pts, a0, free, &mut vec![Vec2::ZERO; pts.len()]) as f64
        });
        let a: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        fd::assert_close(&a, &num, 2e-2, 1e-4);
    }
}
