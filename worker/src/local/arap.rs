//! `L_ARAP = Σ_f ‖J_f − R_f‖²_F / glyphs`: each mesh face of a glyph may rotate
//! but not stretch, so strokes keep their width and counters their shape
//! while the word bends. R is the rotation of J's polar decomposition,
//! `R = rot(atan2(c − b, a + d))` for `J = [[a, b], [c, d]]`; R minimises
//! `‖J − R‖` over rotations, so (envelope theorem) `∂L/∂J = 2 (J − R)`.

use crate::loss::FaceRest;
use glam::{Mat2, Vec2};

/// Returns `L_ARAP` and adds `∂L/∂p` for every vertex into `grad`.
///
/// The energy is summed over a glyph's faces and averaged over glyphs
/// (`glyphs`), like the collision term: a mean over the faces (thousands
/// at the local resolution) would make a stretched stroke far cheaper than
/// the pixels of mask it gains, and every glyph would bulge into a blob.
pub fn arap(faces: &[FaceRest], pts: &[Vec2], glyphs: usize, grad: &mut [Vec2]) -> f32 {
    if faces.is_empty() {
        return 0.0;
    }
    let k = 1.0 / glyphs.max(1) as f32;
    let mut value = 0.0;
    for f in faces {
        let j = f.jacobian(pts);
        // glam is column-major: x_axis = (a, c), y_axis = (b, d).
        let (a, c, b, d) = (j.x_axis.x, j.x_axis.y, j.y_axis.x, j.y_axis.y);
        let theta = (c - b).atan2(a + d);
        let r = Mat2::from_angle(theta);
        let diff = j - r;
        value += diff.x_axis.length_squared() + diff.y_axis.length_squared();
        f.scatter(diff * (2.0 * k), grad);
    }
    value * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    #[test]
    fn gradient_matches_finite_differences() {
        let rest = [Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(0.0, 3.0), Vec2::new(4.0, 3.0)];
        let faces: Vec<FaceRest> = [[0, 1, 2], [1, 3, 2]].iter().filter_map(|&f| FaceRest::new(f, &rest)).collect();
        assert_eq!(faces.len(), 2);
        // Stretched, sheared and rotated by about 40°.
        let def = [Vec2::new(0.2, -0.1), Vec2::new(3.5, 2.9), Vec2::new(-2.3, 2.0), Vec2::new(1.0, 5.4)];
        let x: Vec<f64> = def.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let to_pts = |x: &[f64]| x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect::<Vec<_>>();
        let mut g = vec![Vec2::ZERO; 4];
        let v = arap(&faces, &def, 2, &mut g);
        assert!(v > 0.01, "a stretched mesh costs something: {v}");
        let num = fd::gradient(&x, 1e-3, |x| arap(&faces, &to_pts(x), 2, &mut [Vec2::ZERO; 4]) as f64);
        let g: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-3);
    }

    #[test]
    fn rigid_motion_costs_nothing_but_scaling_does() {
        let rest = [Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(0.0, 3.0)];
        let faces = vec![FaceRest::new([0, 1, 2], &rest).unwrap()];
        let rot = Mat2::from_angle(2.5);
        let moved: Vec<Vec2> = rest.iter().map(|&p| rot * p + Vec2::new(3.0, 1.0)).collect();
        assert!(arap(&faces, &moved, 1, &mut [Vec2::ZERO; 3]) < 1e-8);
        // Uniform scale by s: both singular values are s, so the cost is 2 (s − 1)².
        let scaled: Vec<Vec2> = rest.iter().map(|&p| rot * p * 1.5).collect();
        let v = arap(&faces, &scaled, 1, &mut [Vec2::ZERO; 3]);
        assert!((v - 0.5).abs() < 1e-4, "{v}");
    }
}
