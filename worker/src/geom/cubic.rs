//! One cubic Bézier segment: the only curve type in the engine (lines and
//! quadratics are raised to cubics when glyphs are loaded).

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// A cubic Bézier segment with control points `P0..P3`.
///
/// ```
/// use mst::geom::{Cubic, Vec2};
/// let c = Cubic::line(Vec2::ZERO, Vec2::new(2.0, 0.0));
/// assert_eq!(c.eval(0.5), Vec2::new(1.0, 0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cubic(pub [Vec2; 4]);

impl Cubic {
    /// A straight segment raised to a cubic (control points at thirds).
    pub fn line(a: Vec2, b: Vec2) -> Self {
        Cubic([a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b])
    }

    /// A quadratic with control point `c`, raised exactly to a cubic.
    pub fn quad(a: Vec2, c: Vec2, b: Vec2) -> Self {
        Cubic([a, a + (c - a) * (2.0 / 3.0), b + (c - b) * (2.0 / 3.0), b])
    }

    pub fn start(&self) -> Vec2 {
        self.0[0]
    }

    pub fn end(&self) -> Vec2 {
        self.0[3]
    }

    /// The Bernstein weights `B_k(t)`: how much control point `k` moves `p(t)`.
    #[inline]
    pub fn basis(t: f32) -> [f32; 4] {
        let s = 1.0 - t;
        [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t]
    }

    #[inline]
    pub fn eval(&self, t: f32) -> Vec2 {
        let b = Self::basis(t);
        self.0[0] * b[0] + self.0[1] * b[1] + self.0[2] * b[2] + self.0[3] * b[3]
    }

    /// The derivative `p'(t)`.
    #[inline]
    pub fn deriv(&self, t: f32) -> Vec2 {
        let s = 1.0 - t;
        let [p0, p1, p2, p3] = self.0;
        (p1 - p0) * (3.0 * s * s) + (p2 - p1) * (6.0 * s * t) + (p3 - p2) * (3.0 * t * t)
    }

    /// De Casteljau split at `t`.
    pub fn split(&self, t: f32) -> (Cubic, Cubic) {
        let [p0, p1, p2, p3] = self.0;
        let a = p0.lerp(p1, t);
        let b = p1.lerp(p2, t);
        let c = p2.lerp(p3, t);
        let d = a.lerp(b, t);
        let e = b.lerp(c, t);
        let f = d.lerp(e, t);
        (Cubic([p0, a, d, f]), Cubic([f, e, c, p3]))
    }

    /// Length of the control polygon: an upper bound of the arc length,
    /// cheap enough to pick sample counts every iteration.
    #[inline]
    pub fn hull_length(&self) -> f32 {
        let [p0, p1, p2, p3] = self.0;
        p0.distance(p1) + p1.distance(p2) + p2.distance(p3)
    }

    /// Signed area contribution `½∫(x dy − y dx)` of this segment; summed over
    /// a closed contour it is the enclosed area (positive when the contour
    /// turns clockwise on screen, i.e. counter-clockwise in y-up terms).
    pub fn area_term(&self) -> f32 {
        let p = &self.0;
        let mut a = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                a += AREA_K[i][j] * p[i].perp_dot(p[j]);
            }
        }
        0.5 * a
    }

    /// Gradient of [`Cubic::area_term`] with respect to the four control points.
    pub fn area_term_grad(&self) -> [Vec2; 4] {
        let p = &self.0;
        let mut g = [Vec2::ZERO; 4];
        for (k, gk) in g.iter_mut().enumerate() {
            // ∂/∂P_k of ½ Σ_ij K_ij (x_i y_j − y_i x_j), with K antisymmetric-folded.
            let mut s = Vec2::ZERO;
            for (j, pj) in p.iter().enumerate() {
                let kk = AREA_K[k][j] - AREA_K[j][k];
                s += Vec2::new(pj.y, -pj.x) * kk;
            }
            *gk = 0.5 * s;
        }
        g
    }

    pub fn map(&self, f: impl Fn(Vec2) -> Vec2) -> Cubic {
        Cubic(self.0.map(f))
    }
}

/// `K_ij = ∫₀¹ B_i(t) B_j'(t) dt` for the cubic Bernstein basis (exact rationals).
const AREA_K: [[f32; 4]; 4] =
    [[-0.5, 0.3, 0.15, 0.05], [-0.3, 0.0, 0.15, 0.15], [-0.15, -0.15, 0.0, 0.3], [-0.05, -0.15, -0.3, 0.5]];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_matrix_matches_quadrature() {
        // Gauss–Legendre with 3 nodes is exact for the degree-5 integrand.
        let nodes = [(0.5 - 0.387_298_33, 5.0 / 18.0), (0.5, 8.0 / 18.0), (0.5 + 0.387_298_33, 5.0 / 18.0)];
        for i in 0..4 {
            for j in 0..4 {
                let mut s = 0.0;
                for &(t, w) in &nodes {
                    let b = Cubic::basis(t);
                    // derivative of B_j by finite difference of the basis is avoided:
                    let d = basis_deriv(t);
                    s += w * b[i] * d[j];
                }
                assert!((s - AREA_K[i][j]).abs() < 1e-5, "K[{i}][{j}] = {s}");
            }
        }
    }

    fn basis_deriv(t: f32) -> [f32; 4] {
        let s = 1.0 - t;
        [-3.0 * s * s, 3.0 * s * s - 6.0 * s * t, 6.0 * s * t - 3.0 * t * t, 3.0 * t * t]
    }

    #[test]
    fn unit_square_area() {
        let pts = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        let a: f32 = (0..4).map(|i| Cubic::line(pts[i], pts[(i + 1) % 4]).area_term()).sum();
        assert!((a.abs() - 1.0).abs() < 1e-6);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // k and axis index three arrays at once
    fn area_gradient_matches_finite_differences() {
        let c = Cubic([Vec2::new(0.3, 1.0), Vec2::new(2.0, -1.0), Vec2::new(3.5, 2.0), Vec2::new(1.0, 4.0)]);
        let g = c.area_term_grad();
        let h = 1e-3;
        for k in 0..4 {
            for axis in 0..2 {
                let mut a = c;
                let mut b = c;
                a.0[k][axis] += h;
                b.0[k][axis] -= h;
                let fd = (a.area_term() - b.area_term()) / (2.0 * h);
                assert!(
                    (fd - g[k][axis]).abs() < 1e-2 * fd.abs().max(1.0),
                    "k={k} axis={axis}: {fd} vs {}",
                    g[k][axis]
                );
            }
        }
    }

    #[test]
    fn split_preserves_curve() {
        let c = Cubic([Vec2::new(0.0, 0.0), Vec2::new(1.0, 2.0), Vec2::new(3.0, 2.0), Vec2::new(4.0, 0.0)]);
        let (a, b) = c.split(0.3);
        assert!((a.eval(0.5) - c.eval(0.15)).length() < 1e-5);
        assert!((b.eval(0.5) - c.eval(0.65)).length() < 1e-5);
    }
}
