//! The gradient field edge sampling integrates at the union's boundary, as
//! one value both backends evaluate: `g = ∂L/∂X · Π_{k≠i}(1 − x_k)` plus a
//! glyph's pair terms, or a constant off the canvas.

use super::{Raster, SegmentGrad, edge_gradient};
use crate::geom::Outline;

/// A term `k · (c1 · x_other − c0)` in glyph `i`'s field, `k` the field's
/// `pair_weight`: the overlap loss's derivative against one neighbour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairTerm {
    pub other: usize,
    pub c1: f32,
    pub c0: f32,
}

/// What the loss says about the union, per pixel, and about each glyph.
#[derive(Clone, Copy, Debug)]
pub struct UnionField<'a> {
    /// `∂L/∂X`, row-major, one value per pixel of the canvas.
    pub pixel_grad: &'a [f32],
    /// The field off the canvas (a wall pushes glyphs back in).
    pub outside: f32,
    /// Per glyph, its pair terms (empty, or one list per glyph).
    pub pairs: &'a [Vec<PairTerm>],
    /// The weight `k` of every pair term.
    pub pair_weight: f32,
    /// Boundary sample spacing, pixels.
    pub spacing: f32,
}

impl UnionField<'_> {
    pub(crate) fn pairs_of(&self, i: usize) -> &[PairTerm] {
        self.pairs.get(i).map_or(&[], Vec::as_slice)
    }
}

/// Adds `∮ g (∂p/∂P · n) ds` for every glyph into `grads[i]` (one entry per
/// segment), with `g` the field on the CPU `raster` the outlines were drawn on.
pub fn backward_cpu(raster: &Raster, outlines: &[Outline], field: &UnionField, grads: &mut [Vec<SegmentGrad>]) {
    let size = raster.size();
    for (i, (o, g)) in outlines.iter().zip(grads.iter_mut()).enumerate() {
        let pairs = field.pairs_of(i);
        edge_gradient(o, field.spacing, g, |x, y| {
            if x >= size || y >= size {
                return field.outside;
            }
            let mut f = field.pixel_grad[(y * size + x) as usize] * raster.exposure(i, x, y);
            for p in pairs {
                f += field.pair_weight * (p.c1 * raster.glyph_at(p.other, x, y) - p.c0);
            }
            f
        });
    }
}
