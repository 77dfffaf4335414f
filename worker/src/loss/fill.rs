//! `L_fill = MSE(X, M) + ρ/(1 − ρ) + λ_out Σ_{M=0} X / n`, ρ the share of the
//! object not yet covered.
//!
//! The paper's two terms pull an uncovered pixel of the object about six
//! times as hard as they push ink off the background, so glyphs spill past
//! the silhouette to cover more of it; the concave-hull IoU counts the spill
//! as much as the cover. `outside` (λ_out, 0 by default) charges ink on the
//! background once more.

/// Returns `L_fill` and writes `∂L/∂X` per pixel into `grad`.
pub fn fill(x: &[f32], mask: &[u8], outside: f32, grad: &mut [f32]) -> f32 {
    let n = x.len() as f64;
    let mut mse = 0.0f64;
    let mut uncovered = 0.0f64;
    let mut inside = 0u32;
    let mut spilled = 0.0f64;
    for (&xi, &m) in x.iter().zip(mask) {
        let d = xi as f64 - m as f64;
        mse += d * d;
        if m != 0 {
            uncovered += 1.0 - xi as f64;
            inside += 1;
        } else {
            spilled += xi as f64;
        }
    }
    let (rho, drho) = if inside == 0 { (0.0, 0.0) } else { (uncovered / inside as f64, -1.0 / inside as f64) };
    let rho_c = rho.min(0.999);
    let ratio = rho_c / (1.0 - rho_c);
    let dratio = 1.0 / ((1.0 - rho_c) * (1.0 - rho_c));
    let k_in = (dratio * drho) as f32;
    let k_mse = (2.0 / n) as f32;
    let k_out = (outside as f64 / n) as f32;
    for ((g, &xi), &m) in grad.iter_mut().zip(x).zip(mask) {
        let mf = m as f32;
        *g = k_mse * (xi - mf) + if m != 0 { k_in } else { k_out };
    }
    (mse / n + ratio + outside as f64 * spilled / n) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn gradient_matches_finite_differences() {
        let n = 64;
        let mask: Vec<u8> = (0..n).map(|i| (i % 3 == 0 || i > 40) as u8).collect();
        let x: Vec<f64> = (0..n).map(|i| ((i * 37 % 17) as f64) / 17.0).collect();
        let xf: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        for outside in [0.0, 3.0] {
            let mut g = vec![0.0f32; n];
            fill(&xf, &mask, outside, &mut g);
            let num = fd::gradient(&x, 1e-3, |xs| {
                let xs: Vec<f32> = xs.iter().map(|&v| v as f32).collect();
                fill(&xs, &mask, outside, &mut vec![0.0; n]) as f64
            });
            let g: Vec<f64> = g.iter().map(|&v| v as f64).collect();
            fd::assert_close(&g, &num, 1e-2, 1e-3);
        }
    }

    #[test]
    fn perfect_cover_is_zero() {
        let mask = vec![0u8, 1, 1, 0];
        let x = vec![0.0f32, 1.0, 1.0, 0.0];
        assert!(fill(&x, &mask, 5.0, &mut [0.0; 4]).abs() < 1e-6);
    }

    #[test]
    fn spilled_ink_costs_what_the_outside_weight_says() {
        let mask = vec![0u8, 1, 1, 0];
        let x = vec![0.5f32, 1.0, 1.0, 0.0];
        let (plain, charged) = (fill(&x, &mask, 0.0, &mut [0.0; 4]), fill(&x, &mask, 2.0, &mut [0.0; 4]));
        assert!((charged - plain - 2.0 * 0.5 / 4.0).abs() < 1e-6, "{plain} {charged}");
    }
}
