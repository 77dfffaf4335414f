//! `L_Jac = mean_f((σ₁ − σ₂)² + λ_flip ReLU²(−det J))`, with J the map from a
//! rest face to its deformed face. For `J = [[a, b], [c, d]]`,
//! `(σ₁ − σ₂)² = (a − d)² + (b + c)²` where det J > 0: a quadratic.

use glam::{Mat2, Vec2};

/// A mesh face with its rest edge matrix inverted once.
#[derive(Clone, Copy, Debug)]
pub struct FaceRest {
    pub idx: [u32; 3],
    pub inv: Mat2,
}

impl FaceRest {
    /// None for slivers: a face much thinner than long has an ill-conditioned
    /// rest matrix, so its Jacobian would amplify rounding into huge values.
    pub fn new(idx: [u32; 3], rest: &[Vec2]) -> Option<FaceRest> {
        let [a, b, c] = idx.map(|i| rest[i as usize]);
        let e = Mat2::from_cols(b - a, c - a);
        let longest = (b - a).length_squared().max((c - a).length_squared()).max((c - b).length_squared());
        (e.determinant().abs() > 0.05 * longest).then(|| FaceRest { idx, inv: e.inverse() })
    }

    /// Adds `∂L/∂p` of the face's three vertices into `grad`, given `∂L/∂J`:
    /// `J = E · inv` makes `∂L/∂E = ∂L/∂J · invᵀ`, and E's columns are
    /// `b − a` and `c − a`.
    #[inline]
    pub fn scatter(&self, gj: Mat2, grad: &mut [Vec2]) {
        let ge = gj * self.inv.transpose();
        let [ia, ib, ic] = self.idx.map(|i| i as usize);
        grad[ib] += ge.x_axis;
        grad[ic] += ge.y_axis;
        grad[ia] -= ge.x_axis + ge.y_axis;
    }

    /// The face's Jacobian at the deformed positions `pts`.
    #[inline]
    pub fn jacobian(&self, pts: &[Vec2]) -> Mat2 {
        let [a, b, c] = self.idx.map(|i| pts[i as usize]);
        Mat2::from_cols(b - a, c - a) * self.inv
    }
}

/// Returns `L_Jac` and adds `∂L/∂p` for every deformed vertex into `grad`.
pub fn jacobian(faces: &[FaceRest], pts: &[Vec2], flip: f32, grad: &mut [Vec2]) -> f32 {
    if faces.is_empty() {
        return 0.0;
    }
    let k = 1.0 / faces.len() as f32;
    let mut value = 0.0;
    for f in faces {
        let j = f.jacobian(pts);
        // glam is column-major: x_axis = (a, c), y_axis = (b, d).
        let (a, c, b, d) = (j.x_axis.x, j.x_axis.y, j.y_axis.x, j.y_axis.y);
        let det = a * d - b * c;
        let r = (-det).max(0.0);
        value += (a - d) * (a - d) + (b + c) * (b + c) + flip * r * r;
        let ddet = -2.0 * flip * r;
        let ga = 2.0 * (a - d) + ddet * d;
        let gd = -2.0 * (a - d) + ddet * a;
        let gb = 2.0 * (b + c) - ddet * c;
        let gc = 2.0 * (b + c) - ddet * b;
        f.scatter(Mat2::from_cols(Vec2::new(ga, gc), Vec2::new(gb, gd)) * k, grad);
    }
    value * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn gradient_matches_finite_differences_with_a_flip() {
        let rest = [Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(0.0, 3.0), Vec2::new(4.0, 3.0)];
        let faces: Vec<FaceRest> = [[0, 1, 2], [1, 3, 2]].iter().filter_map(|&f| FaceRest::new(f, &rest)).collect();
        // The second face is flipped: vertex 3 is pulled across the diagonal.
        let def = [Vec2::new(0.2, -0.1), Vec2::new(5.0, 0.5), Vec2::new(-0.3, 2.0), Vec2::new(1.0, 0.4)];
        let x: Vec<f64> = def.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let to_pts = |x: &[f64]| x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect::<Vec<_>>();
        let mut g = vec![Vec2::ZERO; 4];
        let v = jacobian(&faces, &def, 100.0, &mut g);
        assert!(v > 1.0, "a flipped face is penalised");
        let num = fd::gradient(&x, 1e-3, |x| jacobian(&faces, &to_pts(x), 100.0, &mut [Vec2::ZERO; 4]) as f64);
        let g: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-2);
    }

    #[test]
    fn similarity_costs_nothing() {
        let rest = [Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(0.0, 3.0)];
        let faces = vec![FaceRest::new([0, 1, 2], &rest).unwrap()];
        let rot = glam::Mat2::from_angle(0.7) * 2.5;
        let def: Vec<Vec2> = rest.iter().map(|&p| rot * p + Vec2::new(3.0, 1.0)).collect();
        assert!(jacobian(&faces, &def, 100.0, &mut [Vec2::ZERO; 3]) < 1e-8);
    }
}
