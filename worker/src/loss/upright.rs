//! `L_up = ReLU²(|θ̄| − θ₀)` per glyph: θ̄ is the glyph's mean rotation over
//! its mesh faces, θ₀ the turn it may take for free. The Jacobian term keeps
//! a glyph conformal, but a conformal map may rotate it: a word following a
//! curve keeps its letters upright (a reader tilts the head for a whole word,
//! not letter by letter).
//!
//! A face's rotation is that of its closest similarity,
//! `θ = atan2(c − b, a + d)` for `J = [[a, b], [c, d]]`, so
//! `∂θ/∂(a, b, c, d) = (−s, −t, t, −s) / (t² + s²)` with `t = a + d`,
//! `s = c − b`.

use super::FaceRest;
use glam::{Mat2, Vec2};

/// The rotation of `j`'s closest similarity, in radians (y down: positive turns
/// clockwise on screen).
#[inline]
pub fn rotation(j: Mat2) -> f32 {
    let (a, c, b, d) = (j.x_axis.x, j.x_axis.y, j.y_axis.x, j.y_axis.y);
    (c - b).atan2(a + d)
}

/// The mean rotation of a glyph's faces at `pts`, radians (0 without faces).
pub fn mean_rotation(faces: &[FaceRest], pts: &[Vec2]) -> f32 {
    if faces.is_empty() {
        return 0.0;
    }
    faces.iter().map(|f| rotation(f.jacobian(pts))).sum::<f32>() / faces.len() as f32
}

/// How far a glyph's strokes lean at `pts`, radians: the larger of its
/// faces' mean turn of the horizontal axis and mean lean of the vertical
/// axis off the page's vertical. A turn leans both by its angle; a shear
/// leans one, which [`mean_rotation`] halves (the closest similarity splits
/// it between the axes) though the eye sees its verticals slant.
pub fn mean_lean(faces: &[FaceRest], pts: &[Vec2]) -> f32 {
    if faces.is_empty() {
        return 0.0;
    }
    let (mut across, mut down) = (0.0, 0.0);
    for f in faces {
        let j = f.jacobian(pts);
        across += j.x_axis.y.atan2(j.x_axis.x);
        down += (-j.y_axis.x).atan2(j.y_axis.y);
    }
    let n = faces.len() as f32;
    (across / n).abs().max((down / n).abs())
}

/// Returns `L_up` for one glyph and adds `∂L_up/∂p` into `grad`.
pub fn upright(faces: &[FaceRest], pts: &[Vec2], free: f32, grad: &mut [Vec2]) -> f32 {
    if faces.is_empty() {
        return 0.0;
    }
    let mean = mean_rotation(faces, pts);
    let excess = mean.abs() - free;
    if excess <= 0.0 {
        return 0.0;
    }
    // ∂L/∂θ̄ = 2·excess·sign(θ̄), shared equally by the faces.
    let k = 2.0 * excess * mean.signum() / faces.len() as f32;
    for f in faces {
        let j = f.jacobian(pts);
        let (a, c, b, d) = (j.x_axis.x, j.x_axis.y, j.y_axis.x, j.y_axis.y);
        let (t, s) = (a + d, c - b);
        let r2 = (t * t + s * s).max(1e-12);
        let (ga, gb, gc, gd) = (-s / r2, -t / r2, t / r2, -s / r2);
        f.scatter(Mat2::from_cols(Vec2::new(ga, gc), Vec2::new(gb, gd)) * k, grad);
    }
    excess * excess
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::fd;

    fn square() -> (Vec<Vec2>, Vec<FaceRest>) {
        let rest = vec![Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(0.0, 3.0), Vec2::new(4.0, 3.0)];
        let faces = [[0, 1, 2], [1, 3, 2]].iter().filter_map(|&f| FaceRest::new(f, &rest)).collect();
        (rest, faces)
    }

    #[test]
    fn a_turned_glyph_measures_its_turn() {
        let (rest, faces) = square();
        let turn = Mat2::from_angle(0.6);
        let pts: Vec<Vec2> = rest.iter().map(|&p| turn * p * 1.7 + Vec2::new(3.0, -2.0)).collect();
        assert!((mean_rotation(&faces, &pts) - 0.6).abs() < 1e-5);
        let mut g = vec![Vec2::ZERO; 4];
        assert_eq!(upright(&faces, &rest, 0.2, &mut g), 0.0, "upright costs nothing");
        assert!((upright(&faces, &pts, 0.2, &mut g) - 0.16).abs() < 1e-5);
    }

    #[test]
    fn a_sheared_glyph_leans_by_its_shear() {
        let (rest, faces) = square();
        let turned = Mat2::from_angle(0.3) * Mat2::from_diagonal(Vec2::new(2.0, 0.7));
        let pts: Vec<Vec2> = rest.iter().map(|&p| turned * p).collect();
        assert!((mean_lean(&faces, &pts) - 0.3).abs() < 1e-5, "a turn leans both axes by its angle");
        // The vertical goes to (0.5, 1): 26.6° off the page's vertical, twice its rotation.
        let shear = Mat2::from_cols(Vec2::new(1.0, 0.0), Vec2::new(0.5, 1.0));
        let pts: Vec<Vec2> = rest.iter().map(|&p| shear * p).collect();
        assert!((mean_lean(&faces, &pts) - 0.5f32.atan()).abs() < 1e-5);
        assert!(mean_rotation(&faces, &pts).abs() < 0.6 * 0.5f32.atan());
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (_, faces) = square();
        // Turned about 35° and sheared, so the faces disagree on their turn.
        let def = [Vec2::new(0.2, -0.1), Vec2::new(3.4, 2.1), Vec2::new(-1.9, 2.6), Vec2::new(1.6, 4.9)];
        let x: Vec<f64> = def.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let to_pts = |x: &[f64]| x.chunks(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect::<Vec<_>>();
        let free = 0.2;
        let mut g = vec![Vec2::ZERO; 4];
        let v = upright(&faces, &def, free, &mut g);
        assert!(v > 0.0);
        let analytic: Vec<f64> = g.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
        let h = 1e-3;
        let numeric: Vec<f64> = (0..x.len())
            .map(|i| {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i] += h;
                xm[i] -= h;
                let mut scratch = vec![Vec2::ZERO; 4];
                let fp = upright(&faces, &to_pts(&xp), free, &mut scratch) as f64;
                let fm = upright(&faces, &to_pts(&xm), free, &mut scratch) as f64;
                (fp - fm) / (2.0 * h)
            })
            .collect();
        fd::assert_close(&analytic, &numeric, 2e-2, 1e-3);
    }
}
