//! Area uniformity `mean((Sᵢ − S̄)²)`, Sᵢ glyph i's area over its initial area.

/// Returns the term and writes `∂/∂Sᵢ` into `grad`.
pub fn uniformity(ratios: &[f32], grad: &mut [f32]) -> f32 {
    let n = ratios.len() as f32;
    if ratios.is_empty() {
        return 0.0;
    }
    let mean = ratios.iter().sum::<f32>() / n;
    let mut v = 0.0;
    for (g, &s) in grad.iter_mut().zip(ratios) {
        v += (s - mean) * (s - mean) / n;
        // The S̄ term's derivative sums to zero: Σ(Sⱼ − S̄) = 0.
        *g = 2.0 * (s - mean) / n;
    }
    v
}

/// `mean(ReLU(Sᵢ − hi)² + ReLU(lo − Sᵢ)²)`: a glyph that grows or shrinks
/// far past its neighbours stops reading as part of the word, so area
/// ratios are held inside `[lo, hi]`. Writes `∂/∂Sᵢ` into `grad` (added).
pub fn area_bounds(ratios: &[f32], lo: f32, hi: f32, grad: &mut [f32]) -> f32 {
    let n = ratios.len().max(1) as f32;
    let mut v = 0.0;
    for (g, &s) in grad.iter_mut().zip(ratios) {
        let over = (s - hi).max(0.0);
        let under = (lo - s).max(0.0);
        v += (over * over + under * under) / n;
        *g += 2.0 * (over - under) / n;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn gradient_matches_finite_differences() {
        let s = [0.8f64, 1.3, 1.0, 2.1, 0.6];
        let sf: Vec<f32> = s.iter().map(|&v| v as f32).collect();
        let mut g = vec![0.0f32; 5];
        uniformity(&sf, &mut g);
        let num = fd::gradient(&s, 1e-3, |x| {
            let xf: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            uniformity(&xf, &mut [0.0; 5]) as f64
        });
        let g: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-4);
    }

    #[test]
    fn bounds_gradient_matches_finite_differences() {
        let s = [0.2f64, 1.3, 3.4, 2.1, 0.45];
        let sf: Vec<f32> = s.iter().map(|&v| v as f32).collect();
        let mut g = vec![0.0f32; 5];
        let v = area_bounds(&sf, 0.4, 3.0, &mut g);
        assert!(v > 0.0);
        let num = fd::gradient(&s, 1e-3, |x| {
            let xf: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            area_bounds(&xf, 0.4, 3.0, &mut [0.0; 5]) as f64
        });
        let g: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-4);
    }
}
