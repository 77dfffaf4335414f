//! Cubics to line segments for the GPU rasteriser, by Wang's formula: the
//! fewest uniform steps that keep every chord within a tolerance of the curve.

use crate::geom::{Cubic, Outline, Vec2};

/// Largest distance, pixels, between a chord and its curve.
const TOLERANCE: f32 = 0.05;
/// Most lines a cubic is cut into.
const MAX_LINES: usize = 64;

/// Appends `outline`'s lines (each contour closed) to `out` as `[x0, y0, x1, y1]`.
pub(crate) fn flatten(outline: &Outline, out: &mut Vec<[f32; 4]>) {
    for c in &outline.contours {
        let (Some(first), Some(last)) = (c.segments.first(), c.segments.last()) else { continue };
        for s in &c.segments {
            cubic(s, out);
        }
        let (a, b) = (last.0[3], first.0[0]);
        if a != b {
            out.push([a.x, a.y, b.x, b.y]);
        }
    }
}

fn cubic(s: &Cubic, out: &mut Vec<[f32; 4]>) {
    let [p0, p1, p2, p3] = s.0;
    let dd = (p0 - 2.0 * p1 + p2).length().max((p1 - 2.0 * p2 + p3).length());
    let n = ((0.75 * dd / TOLERANCE).sqrt().ceil() as usize).clamp(1, MAX_LINES);
    let mut a: Vec2 = p0;
    for k in 1..=n {
        let b = if k == n { p3 } else { s.eval(k as f32 / n as f32) };
        out.push([a.x, a.y, b.x, b.y]);
        a = b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chords_stay_within_the_tolerance() {
        let s = Cubic([Vec2::new(0.0, 0.0), Vec2::new(40.0, 90.0), Vec2::new(80.0, -60.0), Vec2::new(120.0, 10.0)]);
        let mut lines = Vec::new();
        cubic(&s, &mut lines);
        assert!(lines.len() > 4 && lines.len() <= MAX_LINES);
        // Each chord's midpoint lies near the curve somewhere.
        let curve: Vec<Vec2> = (0..=4000).map(|k| s.eval(k as f32 / 4000.0)).collect();
        for l in &lines {
            let m = Vec2::new(l[0] + l[2], l[1] + l[3]) * 0.5;
            let d = curve.iter().map(|p| p.distance(m)).fold(f32::MAX, f32::min);
            assert!(d < TOLERANCE * 1.5, "chord midpoint {d} px from the curve");
        }
        assert_eq!([lines[0][0], lines[0][1]], [0.0, 0.0]);
        assert_eq!(lines.last().map(|l| [l[2], l[3]]), Some([120.0, 10.0]));
    }
}
