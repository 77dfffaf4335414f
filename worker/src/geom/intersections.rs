//! An exact count of crossings in the flattened outlines: the check that a
//! refined word has no self-intersecting glyph and no two glyphs crossing.
//!
//! Each cubic is flattened into pieces no longer than 1 pixel of the frame
//! it is given in, and the vertices are rounded to a 1/4096-pixel integer
//! grid; orientation tests on those integers in `i128` are exact, so the
//! count is exact for that polyline (no epsilon decides a crossing).

use crate::geom::{Outline, Vec2};
use serde::{Deserialize, Serialize};

/// Crossing counts of a word's outlines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Intersections {
    /// Crossing pairs of edges inside one glyph (one contour or two).
    pub self_intersections: u32,
    /// Crossing pairs of edges of two different glyphs.
    pub glyph_crossings: u32,
}

impl Intersections {
    /// Every crossing, inside a glyph or between two.
    pub fn total(&self) -> u32 {
        self.self_intersections + self.glyph_crossings
    }
}

const GRID: f64 = 4096.0;

type P = (i64, i64);

/// Where one edge of a crossing lies: glyph, contour inside the glyph,
/// cubic segment inside the contour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeAt {
    pub glyph: u32,
    pub contour: u32,
    pub segment: u32,
}

/// One crossing pair of flattened edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    pub a: EdgeAt,
    pub b: EdgeAt,
    /// Where the edges meet (a shared point when they overlap).
    pub at: Vec2,
    /// The Bézier parameters of that point on `a`'s and `b`'s segments
    /// (to the flattening's precision).
    pub ta: f32,
    pub tb: f32,
}

struct Edge {
    a: P,
    b: P,
    glyph: u32,
    contour: u32,
    /// Contour inside the glyph and cubic segment inside the contour.
    local_contour: u32,
    segment: u32,
    /// The Bézier parameters of the edge's ends on `segment`.
    t0: f32,
    t1: f32,
    /// Position in its contour and the contour's edge count.
    pos: u32,
    len: u32,
}

/// Counts crossings of `outlines` (pixels of any frame).
pub fn count(outlines: &[Outline]) -> Intersections {
    let mut out = Intersections::default();
    for_each_crossing(outlines, |e, f| {
        if e.glyph == f.glyph {
            out.self_intersections += 1;
        } else {
            out.glyph_crossings += 1;
        }
    });
    out
}

/// Every crossing pair of `outlines`, with where its edges lie.
pub fn crossings(outlines: &[Outline]) -> Vec<Crossing> {
    let mut out = Vec::new();
    let at = |e: &Edge| EdgeAt { glyph: e.glyph, contour: e.local_contour, segment: e.segment };
    for_each_crossing(outlines, |e, f| {
        let (le, lf) = meeting(e, f);
        let p = |v: P| Vec2::new((v.0 as f64 / GRID) as f32, (v.1 as f64 / GRID) as f32);
        let at_ = p(e.a).lerp(p(e.b), le);
        let t = |e: &Edge, l: f32| e.t0 + (e.t1 - e.t0) * l;
        out.push(Crossing { a: at(e), b: at(f), at: at_, ta: t(e, le), tb: t(f, lf) });
    });
    out
}

/// Where along `e` and `f` (fractions of each edge) two meeting edges meet:
/// the lines' intersection, or for parallel edges the point of `f` nearest
/// `e`'s midpoint.
fn meeting(e: &Edge, f: &Edge) -> (f32, f32) {
    let v = |p: P| (p.0 as f64, p.1 as f64);
    let (a, b, c, d) = (v(e.a), v(e.b), v(f.a), v(f.b));
    let (r, s) = ((b.0 - a.0, b.1 - a.1), (d.0 - c.0, d.1 - c.1));
    let den = r.0 * s.1 - r.1 * s.0;
    let q = (c.0 - a.0, c.1 - a.1);
    if den.abs() > 1e-9 * (r.0.hypot(r.1) * s.0.hypot(s.1)).max(1.0) {
        let le = (q.0 * s.1 - q.1 * s.0) / den;
        let lf = (q.0 * r.1 - q.1 * r.0) / den;
        return (le.clamp(0.0, 1.0) as f32, lf.clamp(0.0, 1.0) as f32);
    }
    let m = ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5);
    let ss = (s.0 * s.0 + s.1 * s.1).max(1e-12);
    let lf = (((m.0 - c.0) * s.0 + (m.1 - c.1) * s.1) / ss).clamp(0.0, 1.0);
    let p = (c.0 + s.0 * lf, c.1 + s.1 * lf);
    let rr = (r.0 * r.0 + r.1 * r.1).max(1e-12);
    let le = (((p.0 - a.0) * r.0 + (p.1 - a.1) * r.1) / rr).clamp(0.0, 1.0);
    (le as f32, lf as f32)
}

fn for_each_crossing(outlines: &[Outline], mut found: impl FnMut(&Edge, &Edge)) {
    let mut edges = Vec::new();
    let mut contour_id = 0;
    for (g, o) in outlines.iter().enumerate() {
        for (ci, c) in o.contours.iter().enumerate() {
            // Vertices, with the segment and parameter each one starts an edge at.
            let mut ring: Vec<(P, u32, f32)> = Vec::new();
            for (si, s) in c.segments.iter().enumerate() {
                let pieces = (s.hull_length().ceil() as usize).clamp(1, 64);
                for k in 0..pieces {
                    let t = k as f32 / pieces as f32;
                    let p = s.eval(t);
                    let q = ((p.x as f64 * GRID).round() as i64, (p.y as f64 * GRID).round() as i64);
                    if ring.last().map(|r| r.0) != Some(q) {
                        ring.push((q, si as u32, t));
                    }
                }
            }
            while ring.len() > 1 && ring.first().map(|r| r.0) == ring.last().map(|r| r.0) {
                ring.pop();
            }
            let n = ring.len() as u32;
            if n < 3 {
                continue;
            }
            for i in 0..n {
                let ((a, segment, t0), (b, next_seg, t)) = (ring[i as usize], ring[((i + 1) % n) as usize]);
                let t1 = if next_seg == segment && t > t0 { t } else { 1.0 };
                edges.push(Edge {
                    a,
                    b,
                    glyph: g as u32,
                    contour: contour_id,
                    local_contour: ci as u32,
                    segment,
                    t0,
                    t1,
                    pos: i,
                    len: n,
                });
            }
            contour_id += 1;
        }
    }
    // Sweep over x: sort by the edges' left ends, test against those still open.
    let mut idx: Vec<usize> = (0..edges.len()).collect();
    idx.sort_by_key(|&i| edges[i].a.0.min(edges[i].b.0));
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
            found(e, f);
        }
        open.push(i);
    }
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

    #[test]
    fn apart_overlapping_and_bowtie() {
        assert_eq!(
            count(&[Outline::square(0.0, 0.0, 10.0), Outline::square(20.0, 0.0, 10.0)]),
            Intersections::default()
        );
        // Two squares overlapping at a corner: their boundaries cross twice.
        let c = count(&[Outline::square(0.0, 0.0, 10.0), Outline::square(5.3, 5.7, 10.0)]);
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
        let mut o = Outline::square(0.0, 0.0, 10.0);
        o.contours.push(Outline::square(3.0, 3.0, 4.0).contours.remove(0));
        assert_eq!(count(&[o]).self_intersections, 0);
    }

    #[test]
    fn crossings_say_where_on_the_segments() {
        let (a, b) = (Outline::square(0.0, 0.0, 10.0), Outline::square(5.3, 5.7, 10.0));
        let xs = crossings(&[a.clone(), b.clone()]);
        assert_eq!(xs.len(), 2);
        for x in xs {
            let seg = |e: EdgeAt, o: &Outline| o.contours[e.contour as usize].segments[e.segment as usize];
            let (oa, ob) = if x.a.glyph == 0 { (&a, &b) } else { (&b, &a) };
            // The point lies on both segments at the parameters given.
            assert!(seg(x.a, oa).eval(x.ta).distance(x.at) < 1e-3, "{x:?}");
            assert!(seg(x.b, ob).eval(x.tb).distance(x.at) < 1e-3, "{x:?}");
            // The corners' crossings: (10, 5.7) and (5.3, 10).
            let near = |p: Vec2| x.at.distance(p) < 1e-3;
            assert!(near(Vec2::new(10.0, 5.7)) || near(Vec2::new(5.3, 10.0)), "{x:?}");
        }
    }
}
