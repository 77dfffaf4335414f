//! The Coons-patch lattice of the global level: four cubic boundary curves,
//! blended bilinearly with the Coons correction. The map is linear in its
//! twelve control points, so any point's position is a fixed weighted sum of
//! them and gradients flow back through the same weights.

use super::{Cubic, Rect};
use glam::Vec2;

/// Number of control points of a lattice.
pub const LATTICE_POINTS: usize = 12;

/// Control points, indexed as: corners `0: (0,0)`, `1: (1,0)`, `2: (1,1)`,
/// `3: (0,1)`; then inner points of the bottom (`4, 5`), top (`6, 7`), left
/// (`8, 9`) and right (`10, 11`) boundary curves, in increasing parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice {
    pub points: [Vec2; LATTICE_POINTS],
}

impl Lattice {
    /// The lattice that maps `(u, v)` onto `rect` bilinearly (straight edges).
    ///
    /// ```
    /// use mst::geom::{Lattice, Rect, Vec2};
    /// let r = Rect { min: Vec2::new(10.0, 20.0), max: Vec2::new(30.0, 60.0) };
    /// let l = Lattice::identity(r);
    /// assert!((l.map(Vec2::new(0.25, 0.5)) - Vec2::new(15.0, 40.0)).length() < 1e-4);
    /// ```
    pub fn identity(rect: Rect) -> Lattice {
        let at = |u: f32, v: f32| rect.min + (rect.max - rect.min) * Vec2::new(u, v);
        let t = 1.0 / 3.0;
        let s = 2.0 / 3.0;
        Lattice {
            points: [
                at(0.0, 0.0),
                at(1.0, 0.0),
                at(1.0, 1.0),
                at(0.0, 1.0),
                at(t, 0.0),
                at(s, 0.0),
                at(t, 1.0),
                at(s, 1.0),
                at(0.0, t),
                at(0.0, s),
                at(1.0, t),
                at(1.0, s),
            ],
        }
    }

    /// How much each control point moves the image of `(u, v)`.
    pub fn weights(uv: Vec2) -> [f32; LATTICE_POINTS] {
        let (u, v) = (uv.x, uv.y);
        let bu = Cubic::basis(u);
        let bv = Cubic::basis(v);
        let (iu, iv) = (1.0 - u, 1.0 - v);
        [
            iv * bu[0] + iu * bv[0] - iu * iv,
            iv * bu[3] + u * bv[0] - u * iv,
            v * bu[3] + u * bv[3] - u * v,
            v * bu[0] + iu * bv[3] - iu * v,
            iv * bu[1],
            iv * bu[2],
            v * bu[1],
            v * bu[2],
            iu * bv[1],
            iu * bv[2],
            u * bv[1],
            u * bv[2],
        ]
    }

    pub fn map(&self, uv: Vec2) -> Vec2 {
        apply(&self.points, &Self::weights(uv))
    }

    /// The four boundary curves (bottom, right, top, left), for drawing.
    pub fn boundary(&self) -> [Cubic; 4] {
        let p = &self.points;
        [
            Cubic([p[0], p[4], p[5], p[1]]),
            Cubic([p[1], p[10], p[11], p[2]]),
            Cubic([p[2], p[7], p[6], p[3]]),
            Cubic([p[3], p[9], p[8], p[0]]),
        ]
    }
}

/// `Σ w_k P_k`.
#[inline]
pub fn apply(points: &[Vec2; LATTICE_POINTS], w: &[f32; LATTICE_POINTS]) -> Vec2 {
    let mut p = Vec2::ZERO;
    for k in 0..LATTICE_POINTS {
        p += points[k] * w[k];
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_partition_unity_and_reproduce_corners() {
        for &(u, v) in &[(0.0, 0.0), (0.3, 0.7), (1.0, 0.5), (0.5, 1.0)] {
            let w = Lattice::weights(Vec2::new(u, v));
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
        let r = Rect { min: Vec2::ZERO, max: Vec2::new(4.0, 2.0) };
        let l = Lattice::identity(r);
        assert!((l.map(Vec2::new(1.0, 1.0)) - Vec2::new(4.0, 2.0)).length() < 1e-5);
    }

    #[test]
    fn boundary_follows_the_curves() {
        let r = Rect { min: Vec2::ZERO, max: Vec2::ONE };
        let mut l = Lattice::identity(r);
        l.points[4] += Vec2::new(0.0, -0.3); // bend the bottom curve
        let bottom = l.boundary()[0];
        for t in [0.2f32, 0.5, 0.8] {
            assert!((l.map(Vec2::new(t, 0.0)) - bottom.eval(t)).length() < 1e-5);
        }
    }
}
