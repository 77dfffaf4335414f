//! Keeping a finished word on its canvas.
//!
//! The fill sees only the canvas, and the edge gradient's wall off it is a
//! constant field: it shrinks ink that is off the canvas but does not bring
//! it back. So a glyph that does not fit, or the end of a joined Arabic run,
//! can be left past the edge, where the picture a user gets cuts it (held-out
//! Arabic words on silhouettes that fill the canvas lost up to 14% of their
//! ink so). A penalty on control points off the canvas kept them on, but
//! under Adam's per-parameter steps it bent the letters near the edge and
//! tesseract read less; instead the finished word (of each level) is scaled
//! and moved as a whole, which changes no glyph's shape. (Doing so at every
//! global checkpoint, so the fill went on inside the canvas, read about the
//! same but changed the runs of words that never left the canvas.)

use super::{Outline, Rect, Vec2};

/// Samples per segment for the ink's box: a cubic's control points can lie
/// well outside its curve, the ink's box is what a reader sees cut.
const BOX_SAMPLES: usize = 16;

/// The uniform scale (at most 1) and move that bring a word's ink box `bbox`
/// inside a `side`² canvas: the box keeps its centre where it fits, else
/// moves the least it must.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CanvasFit {
    centre: Vec2,
    to: Vec2,
    scale: f32,
}

impl CanvasFit {
    /// None when the box is inside the canvas grown by `slack` on each side
    /// (or empty): ink past the edge by less is not worth moving the word.
    fn of(bbox: Rect, side: f32, slack: f32) -> Option<CanvasFit> {
        let inside = bbox.min.cmpge(Vec2::splat(-slack)).all() && bbox.max.cmple(Vec2::splat(side + slack)).all();
        if bbox.is_empty() || inside {
            return None;
        }
        let size = bbox.size();
        let scale = (side / size.x.max(1e-6)).min(side / size.y.max(1e-6)).min(1.0);
        let half = size * (0.5 * scale);
        let centre = bbox.center();
        Some(CanvasFit { centre, to: centre.clamp(half, Vec2::splat(side) - half), scale })
    }

    fn apply(&self, p: Vec2) -> Vec2 {
        self.to + (p - self.centre) * self.scale
    }
}

/// The box of the ink the outlines draw (their curves sampled, not their
/// control points, which can lie well outside).
pub fn ink_box(outlines: &[Outline]) -> Rect {
    let mut bbox = Rect::EMPTY;
    for p in outlines.iter().flat_map(|o| &o.contours).flat_map(|c| c.sample(BOX_SAMPLES)) {
        bbox.include(p);
    }
    bbox
}

/// Scales and moves `outlines` as one, in place, so that their ink lies on
/// the `side`² canvas ([`CanvasFit`]), and returns the scale; None, and
/// nothing moved, when no ink is more than `slack` past the edge.
///
/// ```
/// use mst::geom::{Outline, onto_canvas};
/// let mut inside = [Outline::square(50.0, 10.0, 20.0)];
/// assert_eq!(onto_canvas(&mut inside, 100.0, 0.5), None);
/// // Half past the left edge: moved in whole, not shrunk.
/// let mut word = [Outline::square(-10.0, 10.0, 20.0)];
/// assert_eq!(onto_canvas(&mut word, 100.0, 0.5), Some(1.0));
/// assert!(word[0].bbox().min.x.abs() < 1e-4);
/// ```
pub fn onto_canvas(outlines: &mut [Outline], side: f32, slack: f32) -> Option<f32> {
    let fit = CanvasFit::of(ink_box(outlines), side, slack)?;
    for o in outlines.iter_mut() {
        *o = o.map(|p| fit.apply(p));
    }
    Some(fit.scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_word_wider_than_the_canvas_is_scaled_into_it_keeping_its_shapes() {
        let mut word = vec![
            Outline::square(-40.0, 100.0, 60.0),
            Outline::square(30.0, 110.0, 60.0),
            Outline::square(240.0, 90.0, 60.0),
        ];
        let before: Vec<f32> = word.iter().map(Outline::area).collect();
        let scale = onto_canvas(&mut word, 256.0, 0.5).expect("off the canvas");
        let bbox = word.iter().fold(Rect::EMPTY, |r, o| r.union(o.bbox()));
        assert!(bbox.min.x.abs() < 1e-3 && (bbox.max.x - 256.0).abs() < 1e-3, "{bbox:?}");
        assert!(bbox.min.y >= 0.0 && bbox.max.y <= 256.0);
        // One scale for every glyph: their areas keep their ratios.
        for (o, a) in word.iter().zip(&before) {
            assert!((o.area() / a - scale * scale).abs() < 1e-4);
        }
        assert!((scale - 256.0 / 340.0).abs() < 1e-4, "{scale}");
    }

    #[test]
    fn a_word_on_the_canvas_is_left_alone() {
        // The second square's edge is 0.4 px past the canvas's: within the slack.
        let mut word = vec![Outline::square(0.0, 2.0, 100.0), Outline::square(150.0, 150.0, 106.4)];
        let before = word.clone();
        assert_eq!(onto_canvas(&mut word, 256.0, 0.5), None);
        assert_eq!(word, before);
    }
}
