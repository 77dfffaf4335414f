//! Placing the finished word where its hull covers the silhouette best.
//!
//! The fill moves and scales each unit by the gradient of a pixel loss,
//! which sees ink, not the hull the cull scores: the space between letters
//! counts in the hull and not in the fill. A few hull evaluations over the
//! whole word's scale and position (no glyph's shape changes) find where the
//! word's hull meets the mask best.

use crate::geom::{Outline, Rect, Vec2, ink_box};
use crate::metric::{HullPolygon, HullTarget};
use crate::text::Script;
use serde::{Deserialize, Serialize};

/// How far the search may take the word.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct PlacementLimits {
    /// Largest change of the word's scale, either way (ln).
    pub scale: f32,
    /// Largest change of its width against its height (ln); 0 keeps the
    /// proportions. None takes the script's default in a global run
    /// ([`placement_aspect`]); [`place_on_hull`] itself reads it as 0.
    pub aspect: Option<f32>,
    /// Most hull evaluations. None takes the script's default in a global
    /// run ([`placement_evaluations`], see `GlobalSettings::for_candidate`);
    /// [`place_on_hull`] itself reads it as none.
    pub evaluations: Option<usize>,
}

impl Default for PlacementLimits {
    fn default() -> Self {
        PlacementLimits { scale: 0.2, aspect: None, evaluations: None }
    }
}

/// How many hull evaluations the placement takes by script: 60 (where the
/// search has converged on the suite), 80 for Arabic, which is stretched as
/// well ([`placement_aspect`]), none for Korean. Refined from a placed
/// word, 5 of 12 Korean words (suite and held out) read less by tesseract,
/// none more (five sizes 0.61 -> 0.47), and as much less with the scale held
/// (moves only), for 0.01 hull at most; the other scripts read as before or
/// better.
pub fn placement_evaluations(script: Script) -> usize {
    match script {
        Script::Korean => 0,
        Script::Arabic => 80,
        _ => 60,
    }
}

/// How far the placement may stretch the word, as one, by script (ln of
/// its width against its height): 0.3 for Arabic, none elsewhere. An Arabic
/// word is one joined run that the fill barely bends (its starts are
/// gentle), so its hull is the word's box; stretched whole, its letters
/// keep their joins and tesseract read as much as before (see
/// `docs/method.md`, "Placement on the hull"). Latin, Chinese and Japanese
/// stretched read less (PP-OCR exact 0.94 -> 0.89 over all scripts).
pub fn placement_aspect(script: Script) -> f32 {
    match script {
        Script::Arabic => 0.3,
        _ => 0.0,
    }
}

/// The similarity (and, within `aspect`, stretch) about the ink box's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
struct WordMove {
    log_sx: f32,
    log_sy: f32,
    shift: Vec2,
}

impl WordMove {
    const NONE: WordMove = WordMove { log_sx: 0.0, log_sy: 0.0, shift: Vec2::ZERO };

    fn apply(&self, centre: Vec2, p: Vec2) -> Vec2 {
        centre + self.shift + (p - centre) * Vec2::new(self.log_sx.exp(), self.log_sy.exp())
    }

    fn box_of(&self, centre: Vec2, b: Rect) -> Rect {
        let mut r = Rect::EMPTY;
        r.include(self.apply(centre, b.min));
        r.include(self.apply(centre, b.max));
        r
    }
}

/// Moves and scales `outlines` as one, in place, to the placement whose
/// concave hull has the highest IoU with the target's mask, keeping the ink
/// on the canvas (grown by `slack`); returns the IoU before and after.
pub fn place_on_hull(outlines: &mut [Outline], target: &HullTarget, slack: f32, limits: PlacementLimits) -> (f32, f32) {
    let bbox = ink_box(outlines);
    let mask = target.mask();
    let start = target.iou(outlines.iter());
    let budget = limits.evaluations.unwrap_or(0);
    let aspect = limits.aspect.unwrap_or(0.0);
    if bbox.is_empty() || budget == 0 {
        return (start, start);
    }
    let side = mask.size as f32;
    let centre = bbox.center();
    let feasible = |m: &WordMove| {
        let r = m.box_of(centre, bbox);
        let mean = 0.5 * (m.log_sx + m.log_sy);
        r.min.cmpge(Vec2::splat(-slack)).all()
            && r.max.cmple(Vec2::splat(side + slack)).all()
            && mean.abs() <= limits.scale
            && (m.log_sx - m.log_sy).abs() <= aspect
    };
    // Most tries only shift the word: its hull is built once per scale and
    // filled shifted (on a one-piece mask; see `metric::HullPolygon`).
    let mut hulls: Vec<(WordMove, HullPolygon)> = Vec::new();
    let mut moved = outlines.to_vec();
    let mut score = |m: &WordMove| {
        let same_scale = |(at, _): &&(WordMove, HullPolygon)| at.log_sx == m.log_sx && at.log_sy == m.log_sy;
        if let Some((at, hull)) = hulls.iter().find(same_scale) {
            return target.polygon_iou(hull, m.shift - at.shift);
        }
        for (to, from) in moved.iter_mut().zip(outlines.iter()) {
            *to = from.map(|p| m.apply(centre, p));
        }
        match target.polygon(moved.iter()) {
            Some(hull) => {
                let iou = target.polygon_iou(&hull, Vec2::ZERO);
                hulls.push((*m, hull));
                iou
            }
            None => target.iou(moved.iter()),
        }
    };
    let (mut best, mut best_iou) = (WordMove::NONE, start);
    let (mut step_scale, mut step_shift) = (0.04f32, 0.02 * side);
    let mut evaluations = 0;
    while evaluations < budget && step_shift > 0.002 * side {
        let mut improved = false;
        let mut tries = vec![
            WordMove { shift: best.shift + Vec2::new(step_shift, 0.0), ..best },
            WordMove { shift: best.shift - Vec2::new(step_shift, 0.0), ..best },
            WordMove { shift: best.shift + Vec2::new(0.0, step_shift), ..best },
            WordMove { shift: best.shift - Vec2::new(0.0, step_shift), ..best },
            WordMove { log_sx: best.log_sx + step_scale, log_sy: best.log_sy + step_scale, ..best },
            WordMove { log_sx: best.log_sx - step_scale, log_sy: best.log_sy - step_scale, ..best },
        ];
        if aspect > 0.0 {
            tries.push(WordMove {
                log_sx: best.log_sx + 0.5 * step_scale,
                log_sy: best.log_sy - 0.5 * step_scale,
                ..best
            });
            tries.push(WordMove {
                log_sx: best.log_sx - 0.5 * step_scale,
                log_sy: best.log_sy + 0.5 * step_scale,
                ..best
            });
        }
        let mut round_best = (best, best_iou);
        for m in tries.iter().filter(|m| feasible(m)) {
            if evaluations >= budget {
                break;
            }
            evaluations += 1;
            let iou = score(m);
            if iou > round_best.1 + 1e-4 {
                round_best = (*m, iou);
                improved = true;
            }
        }
        if improved {
            (best, best_iou) = round_best;
        } else {
            step_scale *= 0.5;
            step_shift *= 0.5;
        }
    }
    if best == WordMove::NONE {
        return (start, start);
    }
    for o in outlines.iter_mut() {
        *o = o.map(|p| best.apply(centre, p));
    }
    // A shifted hull and the hull of the shifted word differ by rounding.
    (start, target.iou(outlines.iter()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::Mask;

    #[test]
    fn a_word_beside_its_silhouette_moves_onto_it_as_one() {
        let mask = Mask::builtin("bird", 256).unwrap();
        let mut word = vec![Outline::square(20.0, 20.0, 50.0), Outline::square(80.0, 20.0, 50.0)];
        let before = word.clone();
        let limits = PlacementLimits { scale: 0.3, aspect: Some(0.0), evaluations: Some(200) };
        let (start, end) = place_on_hull(&mut word, &HullTarget::new(&mask), 0.5, limits);
        assert!(end > start + 0.05, "hull IoU {start} -> {end}");
        assert!((crate::metric::hull_iou_of(word.iter(), &mask) - end).abs() < 1e-6);
        // One similarity for the word: the squares keep their sizes' ratio and their gap's.
        let ratio = word[0].area() / before[0].area();
        assert!((word[1].area() / before[1].area() - ratio).abs() < 1e-3 * ratio);
        assert!(ratio <= 0.3f32.exp().powi(2) * 1.001 && ratio >= (-0.3f32).exp().powi(2) * 0.999, "{ratio}");
        let gap = word[1].bbox().min.x - word[0].bbox().max.x;
        assert!((gap - 10.0 * ratio.sqrt()).abs() < 1e-2, "{gap}");
    }

    /// A wide word on a tall ellipse: allowed, the search stretches it
    /// upright as one, within its bound, and fits better than held.
    #[test]
    fn a_stretch_stays_within_its_bound() {
        let mask = crate::testing::mask_where(256, 256, 256, |x, y| {
            let (dx, dy) = ((x as f32 - 128.0) / 60.0, (y as f32 - 128.0) / 110.0);
            dx * dx + dy * dy < 1.0
        });
        let word = vec![Outline::square(60.0, 100.0, 60.0), Outline::square(130.0, 100.0, 60.0)];
        let aspect_of = |w: &[Outline]| {
            let size = ink_box(w).size();
            (size.x / size.y).ln()
        };
        let place = |aspect| {
            let mut w = word.clone();
            let limits = PlacementLimits { scale: 0.3, aspect: Some(aspect), evaluations: Some(200) };
            let (_, end) = place_on_hull(&mut w, &HullTarget::new(&mask), 0.5, limits);
            (w, end)
        };
        let ((held, held_iou), (stretched, stretched_iou)) = (place(0.0), place(0.3));
        assert!((aspect_of(&held) - aspect_of(&word)).abs() < 1e-3);
        let change = aspect_of(&stretched) - aspect_of(&word);
        assert!((-0.3 - 1e-3..-0.05).contains(&change), "narrower for its height: {change}");
        assert!(stretched_iou > held_iou, "{held_iou} held, {stretched_iou} stretched");
    }

    #[test]
    fn the_ink_stays_on_the_canvas() {
        // A silhouette wider than the word's room on the canvas: the word grows towards
        // the edges and stops at them.
        let mask = Mask::builtin("shark", 256).unwrap();
        let mut word = vec![Outline::square(10.0, 100.0, 110.0), Outline::square(130.0, 100.0, 110.0)];
        let limits = PlacementLimits { scale: 0.5, aspect: Some(0.2), evaluations: Some(300) };
        place_on_hull(&mut word, &HullTarget::new(&mask), 0.5, limits);
        let b = ink_box(&word);
        assert!(b.min.cmpge(Vec2::splat(-0.5)).all() && b.max.cmple(Vec2::splat(256.5)).all(), "{b:?}");
    }

    #[test]
    fn a_global_run_ends_placed() {
        // At the defaults the candidate comes out where another search gains next to nothing;
        // with the placement off the same run leaves hull IoU to be had.
        let word = crate::text::shape_word("CAT", None, &crate::text::FontRequest::Default).unwrap();
        let mask = Mask::builtin("cat", 256).unwrap();
        let search = PlacementLimits { evaluations: Some(60), ..PlacementLimits::default() };
        let gain = |placement: PlacementLimits| {
            let s = crate::global::GlobalSettings { iterations: 60, placement, ..Default::default() };
            let c = crate::global::run(&word, &mask, &s, 1, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
            let mut outlines: Vec<Outline> = c.outlines().cloned().collect();
            let (a, b) = place_on_hull(&mut outlines, &HullTarget::new(&mask), 0.5, search);
            b - a
        };
        let (placed, unplaced) =
            (gain(PlacementLimits::default()), gain(PlacementLimits { evaluations: Some(0), ..search }));
        assert!(placed < 0.002, "a placed candidate gained {placed}");
        assert!(unplaced > placed + 0.003, "placed {placed}, unplaced {unplaced}");
    }

    #[test]
    fn no_evaluations_leave_the_word_alone() {
        let mask = Mask::builtin("bird", 256).unwrap();
        let mut word = vec![Outline::square(20.0, 20.0, 50.0)];
        let before = word.clone();
        let (a, b) = place_on_hull(
            &mut word,
            &HullTarget::new(&mask),
            0.5,
            PlacementLimits { evaluations: Some(0), ..PlacementLimits::default() },
        );
        assert_eq!(a, b);
        assert_eq!(word, before);
    }
}
