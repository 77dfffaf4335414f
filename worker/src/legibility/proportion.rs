//! How far a glyph's proportions moved from the font's: a letter flattened
//! into a slab or squeezed into a sliver reads as another shape, whatever
//! the recognizer makes of the line (a flattened N is a Z; 青 squeezed flat
//! is stripes).

use crate::geom::Outline;

/// Outline samples per glyph (about) for its aspect.
const ASPECT_SAMPLES: f32 = 400.0;

/// The log aspect `½ ln(σ_x² / σ_y²)` of `outline`'s samples, spaced by
/// length so a glyph's splitting into more segments does not move it.
fn log_aspect(outline: &Outline) -> f32 {
    let side = outline.bbox().size();
    let pts: Vec<_> =
        outline.contours.iter().flat_map(|k| k.sample_spaced((side.x + side.y) / ASPECT_SAMPLES)).collect();
    crate::loss::log_aspect(&pts)
}

/// The largest factor by which a glyph of `glyphs` grew wider or narrower
/// for its height than its font glyph in `em` (one each, in order): 1 when
/// every glyph keeps its proportions.
///
/// ```
/// use mst::geom::{Outline, Vec2};
/// use mst::legibility::widest;
/// let em = Outline::square(0.0, 0.0, 1.0);
/// let wide = Outline::square(0.0, 0.0, 10.0).map(|p| Vec2::new(3.0 * p.x, p.y));
/// assert!((widest([&em], [&em]) - 1.0).abs() < 1e-3);
/// assert!((widest([&em, &wide], [&em, &em]) - 3.0).abs() < 0.05);
/// ```
pub fn widest<'o>(glyphs: impl IntoIterator<Item = &'o Outline>, em: impl IntoIterator<Item = &'o Outline>) -> f32 {
    glyphs.into_iter().zip(em).map(|(g, e)| (log_aspect(g) - log_aspect(e)).abs()).fold(0.0, f32::max).exp()
}
