//! `L_ord = mean((1 − uᵢ·d)²) + mean((1 − uᵢ·uᵢ₊₁)²)`: consecutive glyph
//! centroids follow the reading direction `d` without sharp turns.

use glam::Vec2;

/// Returns `L_ord` and adds `∂L/∂cᵢ` for every centroid into `grad`.
pub fn order(centroids: &[Vec2], d: Vec2, grad: &mut [Vec2]) -> f32 {
    let n = centroids.len();
    if n < 2 {
        return 0.0;
    }
    let steps: Vec<(Vec2, f32)> = centroids
        .windows(2)
        .map(|w| {
            let v = w[1] - w[0];
            let len = v.length().max(1e-6);
            (v / len, len)
        })
        .collect();
    // ∂u/∂v = (I − u uᵀ)/|v|, applied to a vector a.
    let back = |a: Vec2, (u, len): (Vec2, f32)| (a - u * u.dot(a)) / len;
    let mut du = vec![Vec2::ZERO; steps.len()];
    let mut value = 0.0;
    let k1 = 1.0 / steps.len() as f32;
    for (i, &(u, _)) in steps.iter().enumerate() {
        let r = 1.0 - u.dot(d);
        value += k1 * r * r;
        du[i] += -2.0 * k1 * r * d;
    }
    if steps.len() >= 2 {
        let k2 = 1.0 / (steps.len() - 1) as f32;
        for i in 0..steps.len() - 1 {
            let (a, b) = (steps[i].0, steps[i + 1].0);
            let r = 1.0 - a.dot(b);
            value += k2 * r * r;
            du[i] += -2.0 * k2 * r * b;
            du[i + 1] += -2.0 * k2 * r * a;
        }
    }
    for (i, &s) in steps.iter().enumerate() {
        let gv = back(du[i], s);
        grad[i + 1] += gv;
        grad[i] -= gv;
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn gradient_matches_finite_differences() {
        let c = [
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 3.0),
            Vec2::new(18.0, -4.0),
            Vec2::new(31.0, 2.0),
            Vec2::new(35.0, 12.0),
        ];
        let d = Vec2::new(1.0, 0.2).normalize();
        let x: Vec<f64> = c.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let to_pts = |x: &[f64]| x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect::<Vec<_>>();
        let mut g = vec![Vec2::ZERO; c.len()];
        order(&c, d, &mut g);
        let num = fd::gradient(&x, 1e-2, |x| order(&to_pts(x), d, &mut [Vec2::ZERO; 5]) as f64);
        let g: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-3);
    }

    #[test]
    fn straight_row_costs_nothing() {
        let c: Vec<Vec2> = (0..4).map(|i| Vec2::new(i as f32 * 5.0, 0.0)).collect();
        assert!(order(&c, Vec2::X, &mut [Vec2::ZERO; 4]) < 1e-10);
    }
}
