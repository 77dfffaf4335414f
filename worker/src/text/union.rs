//! Removes overlaps between the contours of one glyph.
//!
//! Fonts may draw a glyph as overlapping pieces (joined Arabic forms, some
//! CFF fonts) and rely on the non-zero rule. The mesh and collision losses
//! downstream need contours that never cross, so such glyphs are replaced by
//! their non-zero union. The union works on polylines, so it only runs when
//! needed: ordinary glyphs keep the font's own Béziers.

use crate::geom::{Contour, Cubic, Outline, Rect, Vec2};
use geo::Simplify;
use i_overlay::core::fill_rule::FillRule;
use i_overlay::float::simplify::SimplifyShape;

/// Chord error allowed when flattening curves (em).
const FLATTEN_TOLERANCE: f32 = 0.0005;
/// Douglas–Peucker tolerance applied to the union's polylines (em): removes
/// the flattening's excess points while staying well under a pixel at any
/// size a glyph is drawn.
const SIMPLIFY_TOLERANCE: f64 = 0.002;

/// The outline with overlapping contours merged, or unchanged when no two
/// contours cross and none lies inside another of the same orientation.
pub(crate) fn resolve_overlaps(outline: Outline) -> Outline {
    let rings: Vec<Vec<Vec2>> = outline.contours.iter().map(flatten).collect();
    if needs_union(&rings, &outline.contours) { union(&rings) } else { outline }
}

/// The contour as a closed polyline (last point not repeated).
pub(crate) fn flatten(c: &Contour) -> Vec<Vec2> {
    let mut out = Vec::new();
    for s in &c.segments {
        let [p0, p1, p2, p3] = s.0;
        let bend = (p0 - 2.0 * p1 + p2).length().max((p1 - 2.0 * p2 + p3).length());
        let n = ((0.75 * bend / FLATTEN_TOLERANCE).sqrt().ceil() as usize).clamp(1, 64);
        out.extend((0..n).map(|k| s.eval(k as f32 / n as f32)));
    }
    out
}

fn bbox(ring: &[Vec2]) -> Rect {
    let mut r = Rect::EMPTY;
    ring.iter().for_each(|&p| r.include(p));
    r
}

fn needs_union(rings: &[Vec<Vec2>], contours: &[Contour]) -> bool {
    let boxes: Vec<Rect> = rings.iter().map(|r| bbox(r)).collect();
    for i in 0..rings.len() {
        if self_intersects(&rings[i]) {
            return true;
        }
        for j in i + 1..rings.len() {
            if !overlaps(&boxes[i], &boxes[j]) {
                continue;
            }
            if rings_cross(&rings[i], &rings[j]) {
                return true;
            }
            let same_sign = (contours[i].area() > 0.0) == (contours[j].area() > 0.0);
            if same_sign && (winding(&rings[j], rings[i][0]) != 0 || winding(&rings[i], rings[j][0]) != 0) {
                return true;
            }
        }
    }
    false
}

/// Like `Rect::intersects`, but touching boxes count (they may share an edge).
fn overlaps(a: &Rect, b: &Rect) -> bool {
    a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y
}

fn edges(ring: &[Vec2]) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
    (0..ring.len()).map(move |i| (ring[i], ring[(i + 1) % ring.len()]))
}

fn rings_cross(a: &[Vec2], b: &[Vec2]) -> bool {
    let bb = bbox(b);
    edges(a).any(|(p, q)| {
        let mut e = Rect::EMPTY;
        e.include(p);
        e.include(q);
        overlaps(&e, &bb) && edges(b).any(|(r, s)| segments_touch(p, q, r, s))
    })
}

fn self_intersects(ring: &[Vec2]) -> bool {
    let n = ring.len();
    (0..n).any(|i| {
        let (p, q) = (ring[i], ring[(i + 1) % n]);
        (i + 2..n).any(|j| {
            // Neighbouring edges share a vertex by construction.
            if i == 0 && j == n - 1 {
                return false;
            }
            segments_touch(p, q, ring[j], ring[(j + 1) % n])
        })
    })
}

fn orient(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    (b - a).perp_dot(c - a)
}

/// Whether segments `pq` and `rs` share a point (touching counts).
pub(crate) fn segments_touch(p: Vec2, q: Vec2, r: Vec2, s: Vec2) -> bool {
    if p.max(q).cmplt(r.min(s)).any() || r.max(s).cmplt(p.min(q)).any() {
        return false;
    }
    let (d1, d2) = (orient(r, s, p), orient(r, s, q));
    let (d3, d4) = (orient(p, q, r), orient(p, q, s));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let on = |a: Vec2, b: Vec2, c: Vec2, d: f32| d == 0.0 && c.cmpge(a.min(b)).all() && c.cmple(a.max(b)).all();
    on(r, s, p, d1) || on(r, s, q, d2) || on(p, q, r, d3) || on(p, q, s, d4)
}

/// Winding number of `ring` around `p`.
pub(crate) fn winding(ring: &[Vec2], p: Vec2) -> i32 {
    let mut w = 0;
    for (a, b) in edges(ring) {
        if a.y <= p.y {
            if b.y > p.y && orient(a, b, p) > 0.0 {
                w += 1;
            }
        } else if b.y <= p.y && orient(a, b, p) < 0.0 {
            w -= 1;
        }
    }
    w
}

/// Non-zero union of the rings, simplified, edges raised to cubics; each
/// shape's outer contour positive, its holes negative.
fn union(rings: &[Vec<Vec2>]) -> Outline {
    let paths: Vec<Vec<[f64; 2]>> =
        rings.iter().map(|r| r.iter().map(|p| [p.x as f64, p.y as f64]).collect()).collect();
    let shapes = paths.simplify_shape(FillRule::NonZero);
    let mut contours = Vec::new();
    for shape in shapes {
        for (k, path) in shape.into_iter().enumerate() {
            let Some(c) = simplified(path) else { continue };
            let outer = k == 0;
            contours.push(if (c.area() > 0.0) == outer { c } else { super::outline::reversed(&c) });
        }
    }
    Outline { contours }
}

fn simplified(path: Vec<[f64; 2]>) -> Option<Contour> {
    let mut coords: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
    coords.push(*coords.first()?);
    let line = geo::LineString::from(coords).simplify(SIMPLIFY_TOLERANCE);
    let mut pts: Vec<Vec2> = line.coords().map(|c| Vec2::new(c.x as f32, c.y as f32)).collect();
    pts.pop(); // the repeated first point
    (pts.len() >= 3).then(|| Contour { segments: polygon(&pts) }).filter(|c| c.area().abs() > 1e-9)
}

fn polygon(pts: &[Vec2]) -> Vec<Cubic> {
    (0..pts.len()).map(|i| Cubic::line(pts[i], pts[(i + 1) % pts.len()])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f32, y: f32, s: f32) -> Contour {
        Contour::from_polygon(&[Vec2::new(x, y), Vec2::new(x + s, y), Vec2::new(x + s, y + s), Vec2::new(x, y + s)])
    }

    #[test]
    fn overlapping_squares_are_merged() {
        let o = Outline { contours: vec![square(0.0, 0.0, 0.5), square(0.25, 0.25, 0.5)] };
        assert!(o.contours.iter().all(|c| c.area() > 0.0));
        let u = resolve_overlaps(o);
        assert_eq!(u.contours.len(), 1);
        let want = 2.0 * 0.25 - 0.0625;
        assert!((u.area() - want).abs() < 0.02 * want, "area {}", u.area());
        assert!(u.contours[0].area() > 0.0);
    }

    #[test]
    fn nested_same_orientation_is_merged_and_holes_are_kept() {
        let nested = Outline { contours: vec![square(0.0, 0.0, 1.0), square(0.25, 0.25, 0.5)] };
        let u = resolve_overlaps(nested);
        assert_eq!(u.contours.len(), 1);
        assert!((u.area() - 1.0).abs() < 0.02);

        let holed = Outline {
            contours: vec![square(0.0, 0.0, 1.0), super::super::outline::reversed(&square(0.25, 0.25, 0.5))],
        };
        let same = resolve_overlaps(holed.clone());
        assert_eq!(same, holed, "an ordinary hole keeps the original curves");
    }
}
