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
}
