//! Pairwise overlap `|Aᵢ ∩ Aⱼ| / |Aᵢ ∪ Aⱼ|` of rendered glyph layers.
//!
//! With `a = Σ xᵢxⱼ` and `b = Σ xᵢ + Σ xⱼ − a`, the IoU's derivative with
//! respect to glyph i's coverage at a pixel is `c₁ xⱼ − c₀` with
//! `c₁ = 1/b + a/b²` and `c₀ = a/b²`: a field that edge sampling reads
//! along glyph i's boundary.

use crate::render::Raster;

/// One overlapping pair and its gradient field coefficients, already divided
/// by the number of pairs (the loss is the mean over all pairs).
#[derive(Clone, Copy, Debug)]
pub struct PairOverlap {
    pub i: usize,
    pub j: usize,
    pub iou: f32,
    pub c1: f32,
    pub c0: f32,
}

/// IoU of two coverage layers with `a` (intersection) and `b` (union).
pub(crate) fn pair_iou(a: f64, area_i: f64, area_j: f64) -> (f64, f64) {
    let b = (area_i + area_j - a).max(1e-9);
    (a / b, b)
}

/// Pairwise IoU summed over all pairs and divided by the number of
/// neighbouring pairs (n − 1): in a row, only neighbours can touch, and a
/// mean over all n(n−1)/2 pairs would dilute the penalty as words grow.
/// Pairs that touch are returned with their gradient coefficients.
pub fn overlap(raster: &Raster) -> (f32, Vec<PairOverlap>) {
    let n = raster.glyph_count();
    if n < 2 {
        return (0.0, Vec::new());
    }
    let areas: Vec<f64> = (0..n).map(|i| raster.glyph_area(i) as f64).collect();
    let npairs = (n - 1) as f64;
    let size = raster.size();
    let mut pairs = Vec::new();
    let mut total = 0.0;
    for i in 0..n {
        let (di, bi) = raster.layer(i);
        for j in i + 1..n {
            let (dj, bj) = raster.layer(j);
            let b = bi.intersect(bj);
            if b.is_empty() {
                continue;
            }
            let mut a = 0u64;
            for y in b.y0..b.y1 {
                let row = (y * size) as usize;
                for x in b.x0 as usize..b.x1 as usize {
                    a += di[row + x] as u64 * dj[row + x] as u64;
                }
            }
            if a == 0 {
                continue;
            }
            let a = a as f64 / (255.0 * 255.0);
            let (iou, u) = pair_iou(a, areas[i], areas[j]);
            total += iou;
            pairs.push(PairOverlap {
                i,
                j,
                iou: iou as f32,
                c1: ((1.0 / u + a / (u * u)) / npairs) as f32,
                c0: ((a / (u * u)) / npairs) as f32,
            });
        }
    }
    ((total / npairs) as f32, pairs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    /// The field `c₁ xⱼ − c₀` is the derivative of the IoU of two layers.
    #[test]
    fn field_matches_finite_differences() {
        let xi: Vec<f64> = (0..40).map(|k| ((k * 7 % 11) as f64) / 10.0).collect();
        let xj: Vec<f64> = (0..40).map(|k| ((k * 5 % 13) as f64) / 12.0).collect();
        let iou = |xi: &[f64]| {
            let a: f64 = xi.iter().zip(&xj).map(|(p, q)| p * q).sum();
            pair_iou(a, xi.iter().sum(), xj.iter().sum()).0
        };
        let a: f64 = xi.iter().zip(&xj).map(|(p, q)| p * q).sum();
        let (_, u) = pair_iou(a, xi.iter().sum(), xj.iter().sum());
        let (c1, c0) = (1.0 / u + a / (u * u), a / (u * u));
        let analytic: Vec<f64> = xj.iter().map(|&q| c1 * q - c0).collect();
        let numeric = fd::gradient(&xi, 1e-4, iou);
        fd::assert_close(&analytic, &numeric, 1e-2, 1e-4);
    }
}
