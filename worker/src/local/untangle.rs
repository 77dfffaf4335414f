//! Cutting off the loops of self-crossing contours before refining.
//!
//! The global level bends glyphs through a lattice; where it squeezes a
//! corner or a stroke end past zero width, the contour folds over itself: a
//! swallowtail at a corner, a stroke tip twisted through itself. Gradients
//! cannot undo that. The collision term sees a fold's segments as pairs
//! closer than τ and holds them apart (they were that close at rest), and a
//! loop can only vanish by shrinking through a cusp, against that force.
//!
//! So the fold is cut, like a pen retracing the outline would: at a crossing
//! of one contour with itself the contour is two closed lobes meeting at the
//! crossing point; the smaller one (by area) is the fold and is dropped, the
//! other is kept, closed at that point (a corner). Repeated until the
//! contour is simple, or until the only crossings left would cut off more
//! than [`MAX_LOBE_SHARE`] of the contour (that is no fold but a real
//! overlap, left to the collision term).
//!
//! A contour the lattice squashed to almost nothing (a dot or a short stroke
//! pressed to a sliver, [`COLLAPSED_SHARE`] of its share of the glyph's ink
//! in the font) that still crosses its own glyph is dropped
//! ([`drop_collapsed`]): it is no longer a legible part of the glyph, and
//! its crossings, all inside a few pixels, give the collision term no
//! direction to push.

use crate::geom::intersections;
use crate::geom::{Contour, Cubic, Outline, Vec2};

/// A lobe is cut only when its area is at most this share of the lobe kept.
pub const MAX_LOBE_SHARE: f32 = 0.35;

/// A contour is collapsed when its share of the glyph's ink (|area| over the
/// sum of its contours' |area|) is below this fraction of its share in the font.
pub const COLLAPSED_SHARE: f32 = 0.2;

/// Rounds of cutting per contour (each removes one crossing or more).
const MAX_CUTS: usize = 64;

/// Cuts the folds of every contour of `o` (see the module comment); returns
/// how many lobes were cut.
pub fn untangle(o: &mut Outline) -> u32 {
    let mut cut = 0;
    for c in &mut o.contours {
        cut += untangle_contour(c);
    }
    cut
}

/// Drops the collapsed contours of `o` that cross another contour of it or
/// themselves (see the module comment); `rest` is the glyph as the font
/// draws it (any frame; contours in the same order). Returns how many were
/// dropped; none when the contours do not correspond.
pub fn drop_collapsed(o: &mut Outline, rest: &Outline) -> u32 {
    if rest.contours.len() != o.contours.len() {
        return 0;
    }
    let shares = |o: &Outline| {
        let a: Vec<f32> = o.contours.iter().map(|c| c.area().abs()).collect();
        let total = a.iter().sum::<f32>().max(1e-12);
        a.into_iter().map(move |x| x / total).collect::<Vec<f32>>()
    };
    let (now, then) = (shares(o), shares(rest));
    let mut drop = vec![false; o.contours.len()];
    for x in intersections::crossings(std::slice::from_ref(o)) {
        for k in [x.a.contour as usize, x.b.contour as usize] {
            drop[k] |= now[k] < COLLAPSED_SHARE * then[k];
        }
    }
    let mut k = 0;
    o.contours.retain(|_| {
        k += 1;
        !drop[k - 1]
    });
    drop.iter().filter(|&&d| d).count() as u32
}

fn untangle_contour(c: &mut Contour) -> u32 {
    let mut cut = 0;
    for _ in 0..MAX_CUTS {
        let one = [Outline { contours: vec![c.clone()] }];
        let crossings = intersections::crossings(&one);
        let best = crossings
            .iter()
            .filter_map(|x| {
                let (small, kept) = lobes(&c.segments, (x.a.segment, x.ta), (x.b.segment, x.tb), x.at)?;
                let (sa, ka) = (area(&small).abs(), area(&kept).abs());
                (sa <= MAX_LOBE_SHARE * ka).then_some((sa, kept))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((_, kept)) = best else { break };
        c.segments = kept;
        cut += 1;
    }
    cut
}

fn area(segs: &[Cubic]) -> f32 {
    segs.iter().map(Cubic::area_term).sum()
}

/// The two lobes of closed chain `segs` cut at the points `(segment, t)` `a`
/// and `b`, both moved onto `at`: the smaller by area first. None when a
/// lobe would be empty.
fn lobes(segs: &[Cubic], a: (u32, f32), b: (u32, f32), at: Vec2) -> Option<(Vec<Cubic>, Vec<Cubic>)> {
    let n = segs.len();
    let (mut a, mut b) = (a, b);
    if (b.0, b.1) < (a.0, a.1) {
        std::mem::swap(&mut a, &mut b);
    }
    let ((i, s), (j, t)) = ((a.0 as usize, a.1.clamp(0.0, 1.0)), (b.0 as usize, b.1.clamp(0.0, 1.0)));
    if i >= n || j >= n {
        return None;
    }
    // inner: from a to b; outer: from b round to a.
    let (mut inner, mut outer) = (Vec::new(), Vec::new());
    if i == j {
        if t <= s {
            return None;
        }
        let (head, rest) = segs[i].split(s);
        let (mid, tail) = rest.split((t - s) / (1.0 - s).max(1e-6));
        inner.push(mid);
        outer.push(tail);
        outer.extend((1..n).map(|k| segs[(i + k) % n]));
        outer.push(head);
    } else {
        let (head_i, tail_i) = segs[i].split(s);
        let (head_j, tail_j) = segs[j].split(t);
        inner.push(tail_i);
        inner.extend_from_slice(&segs[i + 1..j]);
        inner.push(head_j);
        outer.push(tail_j);
        outer.extend((j + 1..n + i).map(|k| segs[k % n]));
        outer.push(head_i);
    }
    let (inner, outer) = (close(inner, at)?, close(outer, at)?);
    Some(if area(&inner).abs() <= area(&outer).abs() { (inner, outer) } else { (outer, inner) })
}

/// Drops degenerate pieces of an open chain and moves its two ends onto
/// `at` (with their tangent handles), closing it. None when nothing is left.
fn close(chain: Vec<Cubic>, at: Vec2) -> Option<Vec<Cubic>> {
    let mut chain: Vec<Cubic> = chain.into_iter().filter(|s| s.hull_length() > 1e-4).collect();
    if chain.len() < 2 {
        return None;
    }
    let first = &mut chain[0].0;
    let d = at - first[0];
    first[0] += d;
    first[1] += d;
    let last = chain.last_mut().expect("two segments").0.as_mut_slice();
    let d = at - last[3];
    last[3] += d;
    last[2] += d;
    // Pieces between two kept ones are contiguous; re-join any gap a dropped
    // piece left.
    for k in 1..chain.len() {
        let p = chain[k - 1].0[3];
        let d = p - chain[k].0[0];
        chain[k].0[0] += d;
        chain[k].0[1] += d;
    }
    Some(chain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Intersections;

    fn poly(pts: &[(f32, f32)]) -> Contour {
        Contour::from_polygon(&pts.iter().map(|&(x, y)| Vec2::new(x, y)).collect::<Vec<_>>())
    }

    #[test]
    fn a_swallowtail_at_a_corner_is_cut_off() {
        // A 20-pixel square whose top-right corner overshoots into a small loop.
        let c = poly(&[(0.0, 0.0), (23.0, 0.0), (20.0, -3.0), (20.0, 20.0), (0.0, 20.0)]);
        let mut o = Outline { contours: vec![c] };
        assert!(intersections::count(std::slice::from_ref(&o)).self_intersections > 0);
        let before = o.area();
        assert!(untangle(&mut o) >= 1);
        assert_eq!(intersections::count(std::slice::from_ref(&o)), Intersections::default());
        // Only the loop went: the square's area is kept within a few pixels.
        assert!((o.area().abs() - 400.0).abs() < 1.0, "{} (was {before})", o.area());
    }

    #[test]
    fn collapsed_contours_that_cross_their_glyph_are_dropped() {
        let body = poly(&[(0.0, 0.0), (20.0, 0.0), (20.0, 10.0), (0.0, 10.0)]);
        let dot = |x: f32, s: f32| poly(&[(x, 12.0), (x + s, 12.0), (x + s, 12.0 + s), (x, 12.0 + s)]);
        let rest = Outline { contours: vec![body.clone(), dot(2.0, 4.0), dot(12.0, 4.0)] };
        // The first dot squashed to a sliver lying across the body's edge;
        // the second dot, full size, overlapping the body too.
        let sliver = poly(&[(2.0, 9.8), (6.0, 9.8), (6.0, 10.2), (2.0, 10.2)]);
        let overlapping = poly(&[(12.0, 8.0), (16.0, 8.0), (16.0, 12.0), (12.0, 12.0)]);
        let mut o = Outline { contours: vec![body.clone(), sliver, overlapping.clone()] };
        assert_eq!(drop_collapsed(&mut o, &rest), 1);
        assert_eq!(o.contours, vec![body.clone(), overlapping]);
        // Not the same contours: nothing is touched.
        let mut o = Outline { contours: vec![body.clone()] };
        assert_eq!(drop_collapsed(&mut o, &rest), 0);
    }

    #[test]
    fn simple_contours_and_big_overlaps_are_left_alone() {
        let sq = poly(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]);
        let mut o = Outline { contours: vec![sq.clone()] };
        assert_eq!(untangle(&mut o), 0);
        assert_eq!(o.contours[0], sq);
        // A bow tie with equal lobes: no fold to cut.
        let eight = poly(&[(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]);
        let mut o = Outline { contours: vec![eight.clone()] };
        assert!(intersections::count(std::slice::from_ref(&o)).self_intersections > 0);
        assert_eq!(untangle(&mut o), 0);
        assert_eq!(o.contours[0], eight);
    }
}
