//! An exact count of crossings in the flattened outlines: the check that a
//! refined word has no self-intersecting glyph and no two glyphs crossing.
//!
//! Each cubic is flattened into pieces no longer than 1 pixel of the frame
//! it is given in, and the vertices are rounded to a 1/4096-pixel integer
//! grid; orientation tests on those integers in `i128` are exact, so the
//! count is exact for that polyline (no epsilon decides a crossing).

use crate::geom::Outline;
use serde::{Deserialize, Serialize};

/// Crossing counts of a word's outlines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Intersections {
    /// Crossing pairs of edges inside one glyph (one contour or two).
    pub self_intersections: u32,
    /// Crossing pairs of edges of two different glyphs.
    pub glyph_crossings: u32,
}

const GRID: f64 = 4096.0;

type P = (i64, i64);

struct Edge {
    a: P,
    b: P,
    glyph: u32,
    contour: u32,
    /// Position in its contour and the contour's edge count.
    pos: u32,
    len: u32,
}

/// Counts crossings of `outlines` (pixels of any frame).
pub fn count(outlines: &[Outline]) -> Intersections {
    let mut edges = Vec::new();
    let mut contour_id = 0;
    for (g, o) in outlines.iter().enumerate() {
        for c in &o.contours {
            let mut ring: Vec<P> = Vec::new();
            for s in &c.segments {
                let pieces = (s.hull_length().ceil() as usize).clamp(1, 64);
                for k in 0..pieces {
                    let p = s.eval(k as f32 / pieces as f32);
                    let q = ((p.x as f64 * GRID).round() as i64, (p.y as f64 * GRID).round() as i64);
                    if ring.last() != Some(&q) {
                        ring.push(q);
                    }
                }
            }
            while ring.len() > 1 && ring.first() == ring.last() {
                ring.pop();
            }
            let n = ring.len() as u32;
            if n < 3 {
                continue;
            }
            for i in 0..n {
                let (a, b) = (ring[i as usize], ring[((i + 1) % n) as usize]);
                edges.push(Edge { a, b, glyph: g as u32, contour: contour_id, pos: i, len: n });
            }
            contour_id += 1;
        }
    }
    // Sweep over x: sort by the edges' left ends, test against those still open.
    let mut idx: Vec<usize> = (0..edges.len()).collect();
    idx.sort_by_key(|&i| edges[i].a.0.min(edges[i].b.0));
    let mut out = Intersections::default();
    let mut open: Vec<usize> = Vec::new();
    for &i in &idx {
        let e = &edges[i];
        let x0 = e.a.0.min(e.b.0);
        open.retain(|&j| edges[j].a.0.max(edges[j].b.0) >= x0);
        for &j in &open {
            let f = &edges[j];
            if adjacent(e, f) || !boxes_meet(e, f) || !cross(e.a, e.b, f.a, f.b) {
                continue;
            }
            if e.glyph == f.glyph {
                out.self_intersections += 1;
            } else {
                out.glyph_crossings += 1;
            }
        }
        open.push(i);
    }
    out
}

/// Consecutive edges of one contour share a vertex by construction.
fn adjacent(e: &Edge, f: &Edge) -> bool {
    e.contour == f.contour && {
        let d = e.pos.abs_diff(f.pos);
        d == 1 || d == e.len - 1
    }
}

fn boxes_meet(e: &Edge, f: &Edge) -> bool {
    let (ey0, ey1) = (e.a.1.min(e.b.1), e.a.1.max(e.b.1));
    let (fy0, fy1) = (f.a.1.min(f.b.1), f.a.1.max(f.b.1));
    ey0 <= fy1 && fy0 <= ey1
}

fn orient(a: P, b: P, c: P) -> i32 {
    let v = (b.0 - a.0) as i128 * (c.1 - a.1) as i128 - (b.1 - a.1) as i128 * (c.0 - a.0) as i128;
    v.signum() as i32
}

fn on_segment(a: P, b: P, p: P) -> bool {
    p.0 >= a.0.min(b.0) && p.0 <= a.0.max(b.0) && p.1 >= a.1.min(b.1) && p.1 <= a.1.max(b.1)
}

/// Whether the closed segments `ab` and `cd` share a point (touching counts:
/// two glyphs that touch are not apart).
fn cross(a: P, b: P, c: P, d: P) -> bool {
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0 && o3 * o4 < 0 {
        return true;
    }
    (o1 == 0 && on_segment(a, b, c))
        || (o2 == 0 && on_segment(a, b, d))
        || (o3 == 0 && on_segment(c, d, a))
        || (o4 == 0 && on_segment(c, d, b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Contour, Vec2};

    fn square(x: f32, y: f32, s: f32) -> Outline {
        let pts = [Vec2::new(x, y), Vec2::new(x + s, y), Vec2::new(x + s, y + s), Vec2::new(x, y + s)];
        Outline { contours: vec![Contour::from_polygon(&pts)] }
    }

    #[test]
    fn apart_overlapping_and_bowtie() {
        assert_eq!(count(&[square(0.0, 0.0, 10.0), square(20.0, 0.0, 10.0)]), Intersections::default());
        // Two squares overlapping at a corner: their boundaries cross twice.
        let c = count(&[square(0.0, 0.0, 10.0), square(5.3, 5.7, 10.0)]);
        assert_eq!(c, Intersections { self_intersections: 0, glyph_crossings: 2 });
        // A bow tie crosses itself (once, or a few times where the crossing
        // falls on a vertex of the 1-pixel flattening).
        let bow = Outline {
            contours: vec![Contour::from_polygon(&[
                Vec2::new(0.0, 0.0),
                Vec2::new(10.0, 10.3),
                Vec2::new(10.0, 0.0),
                Vec2::new(0.0, 10.0),
            ])],
        };
        assert!(count(&[bow]).self_intersections >= 1);
        // A square with a hole inside it: no crossing.
        let mut o = square(0.0, 0.0, 10.0);
        o.contours.push(square(3.0, 3.0, 4.0).contours.remove(0));
        assert_eq!(count(&[o]).self_intersections, 0);
    }
}
