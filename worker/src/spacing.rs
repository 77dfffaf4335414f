//! How far apart neighbouring glyphs stay: letters that touch along an edge
//! read as one blob (C, A and M of CAMEL), so the report measures the gap
//! and the local level's checkpoints prefer states that keep one.

use crate::geom::{Outline, Vec2};
use crate::render::Raster;

/// The gap below which neighbours count as touching, pixels at 256².
pub const MIN_GAP_PX: f32 = 2.0;

/// Outline sample spacing for the gap, canvas pixels.
const GAP_SPACING: f32 = 0.5;

/// The smallest gap between neighbouring glyphs (in reading order) of
/// `outlines` on a `canvas`² canvas, in pixels of a 256² canvas: 0 where
/// their ink overlaps or touches; None for a single glyph.
pub fn min_gap(outlines: &[Outline], canvas: u32) -> Option<f32> {
    if outlines.len() < 2 {
        return None;
    }
    let mut raster = Raster::new(canvas, outlines.len());
    raster.draw(outlines);
    let to_256 = 256.0 / canvas as f32;
    (0..outlines.len() - 1)
        .map(|i| {
            if inks_meet(&raster, i, i + 1) {
                return 0.0;
            }
            let a = samples(&outlines[i]);
            let b = samples(&outlines[i + 1]);
            let d2 = a.iter().flat_map(|p| b.iter().map(move |q| p.distance_squared(*q))).fold(f32::INFINITY, f32::min);
            d2.sqrt() * to_256
        })
        .reduce(f32::min)
}

fn samples(o: &Outline) -> Vec<Vec2> {
    o.contours.iter().flat_map(|c| c.sample_spaced(GAP_SPACING)).collect()
}

/// Whether two glyphs' rendered ink shares a pixel (both at least half covered).
fn inks_meet(r: &Raster, i: usize, j: usize) -> bool {
    let (_, bi) = r.layer(i);
    let (_, bj) = r.layer(j);
    let b = bi.intersect(bj);
    (b.y0..b.y1).any(|y| (b.x0..b.x1).any(|x| r.glyph_at(i, x, y) >= 0.5 && r.glyph_at(j, x, y) >= 0.5))
}
