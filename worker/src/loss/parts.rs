//! Part balance (not in the paper): no part of a glyph grows or shrinks far
//! against the rest of it.
//!
//! The Jacobian term keeps each face of a glyph's mesh a similarity, but a
//! similarity may zoom: the lattice can blow one part up (a dot into a disc,
//! a bowl into a blob, one stroke into an ear) while the rest keeps its size,
//! and a counter's faces (the mesh fills the gaps) can shrink it shut. A
//! glyph reads by the proportions of its parts, so
//!
//! `L_parts = mean_f ReLU(|ℓ_f − ℓ̄| − ln k)²`, ℓ_f = ½ ln det J_f,
//!
//! over one glyph's faces: each face's linear scale against the glyph's mean,
//! free within k×. With `∂det/∂J = det · J⁻ᵀ`, `∂ℓ_f/∂J = ½ J⁻ᵀ`.

use super::FaceRest;
use glam::{Mat2, Vec2};

/// A face folded past this determinant has no scale: it takes part at the
/// floor and gets no gradient (the Jacobian term's flip penalty unfolds it).
const DET_FLOOR: f32 = 1e-4;

/// Returns `L_parts` of one glyph's `faces` at the deformed positions `pts`,
/// free within `ln k = free`, and adds `∂L/∂p` into `grad`.
pub fn part_balance(faces: &[FaceRest], pts: &[Vec2], free: f32, grad: &mut [Vec2]) -> f32 {
    if faces.len() < 2 {
        return 0.0;
    }
    let jacobians: Vec<Mat2> = faces.iter().map(|f| f.jacobian(pts)).collect();
    let scales: Vec<f32> = jacobians.iter().map(|j| 0.5 * j.determinant().max(DET_FLOOR).ln()).collect();
    let mut d_scale = vec![0.0; faces.len()];
    let value = super::size_balance(&scales, free, &mut d_scale);
    for ((f, j), &d) in faces.iter().zip(&jacobians).zip(&d_scale) {
        let det = j.determinant();
        if d == 0.0 || det <= DET_FLOOR {
            continue;
        }
        // glam is column-major: x_axis = (a, c), y_axis = (b, d).
        let (a, c, b, dd) = (j.x_axis.x, j.x_axis.y, j.y_axis.x, j.y_axis.y);
        let k = 0.5 * d / det;
        f.scatter(Mat2::from_cols(Vec2::new(k * dd, -k * b), Vec2::new(-k * c, k * a)), grad);
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    /// A strip of four faces, 4 × 1 cells split on their diagonals.
    fn strip() -> (Vec<Vec2>, Vec<FaceRest>) {
        let rest: Vec<Vec2> =
            (0..3).flat_map(|i| [Vec2::new(i as f32 * 2.0, 0.0), Vec2::new(i as f32 * 2.0, 2.0)]).collect();
        let faces = [[0, 2, 1], [1, 2, 3], [2, 4, 3], [3, 4, 5]]
            .iter()
            .filter_map(|&f| FaceRest::new(f, &rest))
            .collect::<Vec<_>>();
        assert_eq!(faces.len(), 4);
        (rest, faces)
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (rest, faces) = strip();
        // The right end blown up, the left end squeezed.
        let def: Vec<Vec2> =
            rest.iter()
                .enumerate()
                .map(|(i, &p)| {
                    if i >= 4 { Vec2::new(p.x * 1.8 - 3.0, p.y * 2.4 - 0.7) } else { p * if i < 2 { 0.8 } else { 1.0 } }
                })
                .collect();
        let x: Vec<f64> = def.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let to_pts = |x: &[f64]| x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect::<Vec<_>>();
        let mut g = vec![Vec2::ZERO; def.len()];
        let v = part_balance(&faces, &def, 0.1, &mut g);
        assert!(v > 0.0);
        let num = fd::gradient(&x, 1e-3, |x| part_balance(&faces, &to_pts(x), 0.1, &mut [Vec2::ZERO; 6]) as f64);
        let g: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        fd::assert_close(&g, &num, 1e-2, 1e-3);
    }

    #[test]
    fn a_zoom_of_the_whole_glyph_is_free_and_a_swollen_part_is_not() {
        let (rest, faces) = strip();
        let zoom: Vec<Vec2> = rest.iter().map(|&p| glam::Mat2::from_angle(0.4) * p * 3.0).collect();
        let mut g = [Vec2::ZERO; 6];
        assert!(part_balance(&faces, &zoom, 0.1, &mut g) < 1e-10);
        // The last column moved out: the right-hand faces grow, descent pulls it back.
        let mut swollen = rest.clone();
        swollen[4].x += 3.0;
        swollen[5].x += 3.0;
        let mut g = [Vec2::ZERO; 6];
        assert!(part_balance(&faces, &swollen, 0.1, &mut g) > 0.0);
        assert!(g[4].x > 0.0 && g[5].x > 0.0, "descent moves the swollen end back: {g:?}");
    }
}
