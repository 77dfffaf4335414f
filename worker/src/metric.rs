//! How well outlines fit the mask: the concave hull of their samples,
//! filled, against the mask (perception judges a silhouette by its outer
//! contour, so the hull, not the ink, is compared), and plain pixel IoU.
//! The global level reports these, culling and evaluation read them.
//!
//! A mask in several pieces is compared with the union of one hull per piece,
//! over the glyphs that lie in it: one hull over both of two discs would
//! bridge the gap between them, which no glyph fills.

use crate::candidate::Candidate;
use crate::geom::{Outline, Vec2};
use crate::mask::Mask;
use geo::{ConcaveHull, Coord, MultiPoint, Point, concave_hull::ConcaveHullOptions};
use std::borrow::Cow;
use tiny_skia::{FillRule, PathBuilder, Transform};

/// Spacing of the outline samples the hull is built on, as a share of the
/// canvas (≈ 2.7 px at 256²). By length, not per segment: the local level
/// splits segments, and more samples on the same curve let the concave hull
/// hug it closer, which read as an IoU drop that no change of shape made.
const HULL_SPACING: f32 = 1.0 / 96.0;
/// geo's concavity: lower is more concave; 2 follows silhouettes closely
/// while bridging the gaps between glyphs.
const CONCAVITY: f64 = 2.0;
/// Hull edges shorter than this share of the canvas are not drilled further.
const MIN_EDGE: f64 = 0.04;

/// The concave hull of the candidate's outline samples as a filled coverage
/// mask (0/1) on the candidate's canvas.
pub fn hull_mask(c: &Candidate) -> Vec<u8> {
    hull_mask_of(c.outlines(), c.canvas)
}

/// The filled hull of `outlines` as scored against `mask`: one hull for a
/// one-piece mask ([`hull_mask_of`]); otherwise the union of a hull per piece
/// over the outlines that lie in it (each outline goes to the piece holding
/// most of its samples, or the nearest piece when it lies in none).
pub fn hull_mask_in<'a>(outlines: impl Iterator<Item = &'a Outline>, mask: &Mask) -> Vec<u8> {
    HullTarget::new(mask).hull_mask(outlines)
}

/// A mask with its pieces found once, for scoring many hulls against it (the
/// placement's search, a run's checkpoints): finding the pieces costs about
/// as much as a hull.
pub struct HullTarget<'m> {
    mask: Cow<'m, Mask>,
    pieces: Vec<Mask>,
}

impl<'m> HullTarget<'m> {
    pub fn new(mask: &'m Mask) -> HullTarget<'m> {
        HullTarget::of(Cow::Borrowed(mask))
    }

    /// A target that owns its mask (a refinement's, at its own resolution).
    pub fn owned(mask: Mask) -> HullTarget<'static> {
        HullTarget::of(Cow::Owned(mask))
    }

    fn of(mask: Cow<'m, Mask>) -> HullTarget<'m> {
        let pieces = mask.pieces();
        // One piece is the mask itself: no need to hold a copy.
        HullTarget { mask, pieces: if pieces.len() > 1 { pieces } else { Vec::new() } }
    }

    pub fn mask(&self) -> &Mask {
        &self.mask
    }

    /// [`hull_mask_in`] against this target.
    pub fn hull_mask<'a>(&self, outlines: impl Iterator<Item = &'a Outline>) -> Vec<u8> {
        let (mask, pieces) = (self.mask(), &self.pieces);
        if pieces.is_empty() {
            return hull_mask_of(outlines, mask.size);
        }
        let spacing = HULL_SPACING * mask.size as f32;
        let mut groups: Vec<Vec<&Outline>> = vec![Vec::new(); pieces.len()];
        for o in outlines {
            let mut inside = vec![0u32; pieces.len()];
            for p in o.contours.iter().flat_map(|ct| ct.sample_spaced(spacing)) {
                if p.x >= 0.0 && p.y >= 0.0 {
                    for (k, piece) in pieces.iter().enumerate() {
                        inside[k] += piece.get(p.x as u32, p.y as u32) as u32;
                    }
                }
            }
            let centre = o.bbox().center();
            let nearest = |a: &usize, b: &usize| {
                let d = |k: usize| pieces[k].frame.centre.distance_squared(centre);
                d(*b).total_cmp(&d(*a))
            };
            let k = if inside.iter().any(|&n| n > 0) {
                (0..pieces.len()).max_by_key(|&k| (inside[k], std::cmp::Reverse(k))).unwrap_or(0)
            } else {
                (0..pieces.len()).max_by(nearest).unwrap_or(0)
            };
            groups[k].push(o);
        }
        let mut out = vec![0u8; (mask.size * mask.size) as usize];
        for g in groups.into_iter().filter(|g| !g.is_empty()) {
            for (o, h) in out.iter_mut().zip(hull_mask_of(g.into_iter(), mask.size)) {
                *o |= h;
            }
        }
        out
    }

    /// [`hull_iou_of`] against this target.
    pub fn iou<'a>(&self, outlines: impl Iterator<Item = &'a Outline>) -> f32 {
        binary_iou(&self.hull_mask(outlines), &self.mask.data)
    }

    /// The hull polygon of `outlines` where this target is one piece; none
    /// on a mask in pieces, whose hulls depend on where each glyph lies.
    pub fn polygon<'a>(&self, outlines: impl Iterator<Item = &'a Outline>) -> Option<HullPolygon> {
        self.pieces.is_empty().then(|| HullPolygon::of(outlines, self.mask.size))
    }

    /// The IoU of `hull` moved by `shift` with this target's mask: [`HullTarget::iou`]
    /// of the outlines it was built from, moved by `shift`.
    pub fn polygon_iou(&self, hull: &HullPolygon, shift: Vec2) -> f32 {
        binary_iou(&hull.fill(shift, self.mask.size), &self.mask.data)
    }
}

/// The filled concave hull of `outlines` on a `size`×`size` canvas.
pub fn hull_mask_of<'a>(outlines: impl Iterator<Item = &'a Outline>, size: u32) -> Vec<u8> {
    HullPolygon::of(outlines, size).fill(Vec2::ZERO, size)
}

/// The concave hull of some outlines as a polygon, before it is filled.
/// Moving the outlines moves their hull (the samples are spaced along each
/// contour from its start, whatever its position), so a search over a word's
/// position builds the hull once per scale and fills it shifted.
#[derive(Clone, Debug, Default)]
pub struct HullPolygon(Vec<Vec2>);

impl HullPolygon {
    /// The hull of `outlines` as the metric builds it on a `size`² canvas
    /// (empty under three samples).
    pub fn of<'a>(outlines: impl Iterator<Item = &'a Outline>, size: u32) -> HullPolygon {
        let spacing = HULL_SPACING * size as f32;
        let pts: Vec<Point<f64>> = outlines
            .flat_map(|o| o.contours.iter().flat_map(|ct| ct.sample_spaced(spacing)))
            .map(|p| Point(Coord { x: p.x as f64, y: p.y as f64 }))
            .collect();
        if pts.len() < 3 {
            return HullPolygon::default();
        }
        let hull = MultiPoint(pts).concave_hull_with_options(ConcaveHullOptions {
            concavity: CONCAVITY,
            length_threshold: MIN_EDGE * size as f64,
        });
        HullPolygon(hull.exterior().points().map(|p| Vec2::new(p.x() as f32, p.y() as f32)).collect())
    }

    /// The polygon moved by `shift`, filled (0/1) on a `size`² canvas.
    pub fn fill(&self, shift: Vec2, size: u32) -> Vec<u8> {
        let mut out = vec![0u8; (size * size) as usize];
        let mut pb = PathBuilder::new();
        for (i, p) in self.0.iter().map(|&p| p + shift).enumerate() {
            if i == 0 {
                pb.move_to(p.x, p.y);
            } else {
                pb.line_to(p.x, p.y);
            }
        }
        pb.close();
        let (Some(path), Some(mut m)) = (pb.finish(), tiny_skia::Mask::new(size, size)) else { return out };
        m.fill_path(&path, FillRule::Winding, false, Transform::identity());
        for (o, &v) in out.iter_mut().zip(m.data()) {
            *o = (v > 127) as u8;
        }
        out
    }
}

/// IoU of the candidate's filled concave hull (per piece, see [`hull_mask_in`])
/// with the mask.
pub fn hull_iou(c: &Candidate, mask: &Mask) -> f32 {
    let hull = if c.canvas == mask.size { hull_mask_in(c.outlines(), mask) } else { hull_mask(c) };
    binary_iou(&hull, &mask.data)
}

/// [`hull_iou`] of bare outlines drawn on the mask's canvas.
pub fn hull_iou_of<'a>(outlines: impl Iterator<Item = &'a Outline>, mask: &Mask) -> f32 {
    HullTarget::new(mask).iou(outlines)
}

fn binary_iou(a: &[u8], b: &[u8]) -> f32 {
    let (mut inter, mut union) = (0u32, 0u32);
    for (&x, &y) in a.iter().zip(b) {
        inter += (x & y) as u32;
        union += (x | y) as u32;
    }
    if union == 0 { 0.0 } else { inter as f32 / union as f32 }
}

/// Soft IoU of a coverage image with a binary mask.
pub fn pixel_iou(coverage: &[f32], mask: &[u8]) -> f32 {
    let (mut inter, mut union) = (0.0f64, 0.0f64);
    for (&x, &m) in coverage.iter().zip(mask) {
        let m = m as f64;
        inter += x as f64 * m;
        union += (x as f64).max(m);
    }
    if union == 0.0 { 0.0 } else { (inter / union) as f32 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::global::{self, GlobalSettings};

    /// The samples are spaced by length, so splitting a curve moves them
    /// along it but adds none: the hull changes by sampling alone. Over
    /// SHARK's seeds 0–7 at 40 iterations, with and without the cell term,
    /// the change was at most 0.017.
    #[test]
    fn splitting_segments_leaves_the_hull_iou_alone() {
        let word = crate::text::shape_word("SHARK", None, &crate::text::FontRequest::Default).unwrap();
        let mask = Mask::builtin("shark", 256).unwrap();
        let s = GlobalSettings { iterations: 40, ..GlobalSettings::default() };
        for seed in [0, 3, 4] {
            let c = global::run(&word, &mask, &s, seed, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
            let mut split = c.clone();
            for g in &mut split.glyphs {
                g.outline = g.outline.subdivided(3.0);
            }
            assert!(
                split.outlines().map(Outline::segment_count).sum::<usize>()
                    > 2 * c.outlines().map(Outline::segment_count).sum::<usize>()
            );
            let (a, b) = (hull_iou(&c, &mask), hull_iou(&split, &mask));
            assert!((a - b).abs() < 0.02, "seed {seed}: hull IoU {a} before splitting, {b} after");
        }
    }

    /// The placement fills a hull shifted instead of building the shifted
    /// word's: the two must agree but for pixels on the edge.
    #[test]
    fn a_shifted_hull_is_the_hull_of_the_shifted_word() {
        let word = crate::text::shape_word("SHARK", None, &crate::text::FontRequest::Default).unwrap();
        let mask = Mask::builtin("shark", 256).unwrap();
        let s = GlobalSettings { iterations: 40, ..GlobalSettings::default() };
        let c = global::run(&word, &mask, &s, 1, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
        let outlines: Vec<Outline> = c.outlines().cloned().collect();
        let target = HullTarget::new(&mask);
        let hull = target.polygon(outlines.iter()).expect("the shark is one piece");
        for shift in [Vec2::new(7.3, -4.6), Vec2::new(-21.0, 12.5), Vec2::new(0.4, 0.0)] {
            let moved: Vec<Outline> = outlines.iter().map(|o| o.map(|p| p + shift)).collect();
            let rebuilt = hull_mask_of(moved.iter(), 256);
            let filled = hull.fill(shift, 256);
            let differ = rebuilt.iter().zip(&filled).filter(|(a, b)| a != b).count();
            let area = rebuilt.iter().filter(|&&v| v == 1).count();
            assert!(area > 5000 && differ * 200 < area, "shift {shift}: {differ} of {area} pixels differ");
            let (a, b) = (target.iou(moved.iter()), target.polygon_iou(&hull, shift));
            assert!((a - b).abs() < 0.005, "shift {shift}: IoU {a} rebuilt, {b} shifted");
        }
    }
}
