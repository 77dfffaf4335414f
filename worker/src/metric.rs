//! How well outlines fit the mask: the concave hull of their samples,
//! filled, against the mask (perception judges a silhouette by its outer
//! contour, so the hull, not the ink, is compared), and plain pixel IoU.
//! The global level reports these, culling and evaluation read them.
//!
//! A mask in several pieces is compared with the union of one hull per piece,
//! over the glyphs that lie in it: one hull over both of two discs would
//! bridge the gap between them, which no glyph fills.

use crate::candidate::Candidate;
use crate::geom::Outline;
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
}

/// The filled concave hull of `outlines` on a `size`×`size` canvas.
pub fn hull_mask_of<'a>(outlines: impl Iterator<Item = &'a Outline>, size: u32) -> Vec<u8> {
    let spacing = HULL_SPACING * size as f32;
    let pts: Vec<Point<f64>> = outlines
        .flat_map(|o| o.contours.iter().flat_map(|ct| ct.sample_spaced(spacing)))
        .map(|p| Point(Coord { x: p.x as f64, y: p.y as f64 }))
        .collect();
    let mut out = vec![0u8; (size * size) as usize];
    if pts.len() < 3 {
        return out;
    }
    let hull = MultiPoint(pts).concave_hull_with_options(ConcaveHullOptions {
        concavity: CONCAVITY,
        length_threshold: MIN_EDGE * size as f64,
    });
    let mut pb = PathBuilder::new();
    for (i, p) in hull.exterior().points().enumerate() {
        if i == 0 {
            pb.move_to(p.x() as f32, p.y() as f32);
        } else {
            pb.line_to(p.x() as f32, p.y() as f32);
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
}
