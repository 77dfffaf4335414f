//! The object's principal axes: the initial layout runs the word along the
//! direction in which the object is longest.

use super::morph::Bitmap;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Centre and principal axes of the object pixels, in canvas pixels (y down).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PcaFrame {
    /// Mean of the object's pixel centres.
    pub centre: Vec2,
    /// Unit principal axis (largest variance), oriented so `direction.x >= 0`:
    /// the word reads along it from left to right.
    pub direction: Vec2,
    /// `direction` turned a quarter clockwise on screen (`normal.y >= 0`).
    pub normal: Vec2,
    /// Extent of `(p − centre)·direction` over the object's pixel centres.
    pub along: (f32, f32),
    /// Extent of `(p − centre)·normal`.
    pub across: (f32, f32),
}

pub(crate) fn frame(b: &Bitmap) -> PcaFrame {
    let points = || {
        (0..b.h)
            .flat_map(move |y| (0..b.w).map(move |x| (x, y)))
            .filter(|&(x, y)| b.get(x, y))
            .map(|(x, y)| Vec2::new(x as f32 + 0.5, y as f32 + 0.5))
    };
    let (mut n, mut sum) = (0f64, [0f64; 2]);
    for p in points() {
        n += 1.0;
        sum[0] += p.x as f64;
        sum[1] += p.y as f64;
    }
    let n = n.max(1.0);
    let c = [sum[0] / n, sum[1] / n];
    let (mut xx, mut xy, mut yy) = (0f64, 0f64, 0f64);
    for p in points() {
        let (dx, dy) = (p.x as f64 - c[0], p.y as f64 - c[1]);
        xx += dx * dx;
        xy += dx * dy;
        yy += dy * dy;
    }
    // The major eigenvector of [[xx, xy], [xy, yy]] is at this angle; it lies
    // in (−π/2, π/2], so its x is never negative.
    let theta = 0.5 * (2.0 * xy).atan2(xx - yy);
    let direction = Vec2::new(theta.cos() as f32, theta.sin() as f32);
    let normal = Vec2::new(-direction.y, direction.x);
    let centre = Vec2::new(c[0] as f32, c[1] as f32);
    let (mut along, mut across) = ((f32::INFINITY, f32::NEG_INFINITY), (f32::INFINITY, f32::NEG_INFINITY));
    for p in points() {
        let (a, b) = ((p - centre).dot(direction), (p - centre).dot(normal));
        along = (along.0.min(a), along.1.max(a));
        across = (across.0.min(b), across.1.max(b));
    }
    if along.0 > along.1 {
        (along, across) = ((0.0, 0.0), (0.0, 0.0));
    }
    PcaFrame { centre, direction, normal, along, across }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilted_bar() {
        // A bar along the diagonal y = x (down-right on screen).
        let mut b = Bitmap::new(64, 64);
        for i in 8..56u32 {
            for d in 0..3u32 {
                b.data[(i * 64 + (i + d).min(63)) as usize] = 1;
            }
        }
        let f = frame(&b);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!((f.direction - Vec2::new(s, s)).length() < 0.02, "{:?}", f.direction);
        assert!(f.normal.y >= 0.0 && f.direction.dot(f.normal).abs() < 1e-6);
        assert!(f.along.1 - f.along.0 > 60.0 && f.across.1 - f.across.0 < 4.0, "{f:?}");
        assert!((f.centre - Vec2::new(33.0, 32.0)).length() < 0.1, "{:?}", f.centre);
    }
}
