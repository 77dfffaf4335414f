//! Culling: the one ranking key every stage sorts candidates by, so that
//! the candidates the local level refines, the best result of `mst run` and
//! `mst eval`, and the order of a job's results through the API agree.

use crate::candidate::Candidate;
use crate::geom::intersections::Intersections;

/// Below this legibility (the recognizer's per-character likelihood of the
/// word) a candidate loses score one for one: shape is chosen among the
/// candidates that read, and where none does, the most legible wins. At
/// 0.5 most misread candidates passed (BUNNY read as BJNNY at 0.75); 0.9
/// lifted PP-OCR exact reads from 0.50 to 0.78 on 18 quick entries.
pub const LEGIBLE: f32 = 0.9;

/// A glyph may grow up to this much wider or narrower for its height than
/// the font's (as the initial layout's stretch may) before the ranking key
/// loses the log of the excess: a flattened N reads as a Z and 青 squeezed
/// flat as stripes, though the recognizer may read the line.
pub const WIDEST_FREE: f32 = 2.0;

/// A glyph's strokes may lean this far from the page's axes (degrees; see
/// `loss::mean_lean`) before the ranking key loses [`LEAN_COST`] per radian
/// beyond it: the upright term lets the fill turn and shear a glyph where
/// the shape pulls hard (鸟 of 小鸟 into the bird's head), and a leaning
/// glyph that the recognizer still reads in its word reads worse by eye.
pub const LEAN_FREE_DEG: f32 = 15.0;
pub const LEAN_COST: f32 = 1.0;

/// What the most leaning of `leans` (degrees, per glyph) costs in the ranking key.
///
/// ```
/// use mst::cull::lean_cost;
/// assert_eq!(lean_cost(&[3.0, -14.0]), 0.0);
/// assert!((lean_cost(&[2.0, -25.0]) - 10f32.to_radians()).abs() < 1e-6);
/// ```
pub fn lean_cost(leans: &[f32]) -> f32 {
    let most = leans.iter().fold(0.0f32, |m, t| m.max(t.abs()));
    LEAN_COST * (most - LEAN_FREE_DEG).max(0.0).to_radians()
}

/// What a flaw of the outlines costs in the ranking key. Shape and
/// legibility ([`score_of`]) span less than 2, so neighbours that touch rank
/// a result below every one whose neighbours are apart, and each crossing (a
/// contour through itself or through another glyph) below every result with
/// one fewer: a word piled on itself fills a shape but does not read.
pub const TOUCHING: f32 = 2.0;
pub const CROSSING: f32 = 4.0;

/// The ranking key of a measured candidate: its concave-hull IoU with the
/// mask, less its legibility's shortfall below [`LEGIBLE`] where legibility
/// was measured (the paper culls by IoU alone, which trades the word away),
/// less its most leaning glyph's excess ([`lean_cost`]), less its flaws where
/// the local level checked them (see [`flawed`]; the global level's touching
/// neighbours and small crossings are the local level's to undo, so they do
/// not cost a global candidate its refinement).
pub fn score(c: &Candidate) -> f32 {
    let base = score_of(c.report.hull_iou, c.report.legibility, c.report.widest) - lean_cost(&c.report.leans);
    match &c.report.local {
        Some(l) => {
            let kept = l.checkpoints.iter().rev().find(|k| k.iteration == l.kept_iteration);
            flawed(base, l.intersections_after, kept.and_then(|k| k.min_gap))
        }
        None => base,
    }
}

/// [`score`] from its two figures: what the global level's checkpoints are
/// kept by.
pub fn score_of(hull_iou: f32, legibility: Option<f32>, widest: Option<f32>) -> f32 {
    hull_iou
        - legibility.map_or(0.0, |l| (LEGIBLE - l).max(0.0))
        - widest.map_or(0.0, |w| (w.max(1e-6).ln() - WIDEST_FREE.ln()).max(0.0))
}

/// `base` less the flaws' cost: [`CROSSING`] per crossing and [`TOUCHING`]
/// where neighbouring glyphs come closer than `spacing::MIN_GAP_PX`
/// (`min_gap` None: a single glyph). What the local level's checkpoints and
/// its results are ranked by.
///
/// ```
/// use mst::cull::{flawed, score_of};
/// use mst::geom::intersections::Intersections;
/// let clean = Intersections::default();
/// let crossed = Intersections { self_intersections: 0, glyph_crossings: 2 };
/// let fits = score_of(0.80, Some(0.95), None);
/// let reads_less = score_of(0.70, Some(0.50), None);
/// // Apart beats touching, whatever the shape; no crossing beats any.
/// assert!(flawed(reads_less, clean, Some(3.0)) > flawed(fits, clean, Some(0.5)));
/// assert!(flawed(reads_less, clean, Some(0.0)) > flawed(fits, crossed, Some(4.0)));
/// assert_eq!(flawed(fits, clean, None), fits);
/// ```
pub fn flawed(base: f32, crossings: Intersections, min_gap: Option<f32>) -> f32 {
    let touching = min_gap.is_some_and(|g| g < crate::spacing::MIN_GAP_PX);
    base - CROSSING * crossings.total() as f32 - if touching { TOUCHING } else { 0.0 }
}

/// The state with the highest key, ties to the later one, where each state's
/// key is at most its `bound` and costly to find (a recognizer's read): the
/// states are keyed from the highest bound down and the keying stops where
/// no bound left can beat the best key found. The same pick as keying them
/// all. `states` are `(bound, order, state)`; `key` gives the key and what
/// else it measured, which comes back with the pick.
///
/// ```
/// use mst::cull::best_within_bounds;
/// let mut keyed = 0;
/// let states = vec![(0.70, 1, 'a'), (0.80, 2, 'b'), (0.75, 3, 'c')];
/// let best = best_within_bounds(states, |&s| {
///     keyed += 1;
///     let key = match s { 'a' => 0.70, 'b' => 0.78, _ => 0.60 };
///     (key, ())
/// });
/// // 'b' keys 0.78, above every other bound: 'c' and 'a' are not keyed.
/// assert_eq!((best.map(|(s, key, _)| (s, key)), keyed), (Some(('b', 0.78)), 1));
/// ```
pub fn best_within_bounds<T, E>(
    mut states: Vec<(f32, u32, T)>,
    mut key: impl FnMut(&T) -> (f32, E),
) -> Option<(T, f32, E)> {
    states.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
    let mut best: Option<(u32, T, f32, E)> = None;
    for (bound, order, state) in states {
        // Sorted: neither this state nor any after it can rank above the best.
        if best.as_ref().is_some_and(|(o, _, k, _)| bound < *k || (bound == *k && order < *o)) {
            break;
        }
        let (k, extra) = key(&state);
        if best.as_ref().is_none_or(|(o, _, bk, _)| k > *bk || (k == *bk && order > *o)) {
            best = Some((order, state, k, extra));
        }
    }
    best.map(|(_, state, k, extra)| (state, k, extra))
}

/// Indices of `candidates` ranked by their score, best first (ties by the
/// lower seed, as the store orders them).
pub fn rank(candidates: &[Candidate]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..candidates.len()).collect();
    idx.sort_by(|&a, &b| {
        let (ca, cb) = (&candidates[a], &candidates[b]);
        cb.report.score.total_cmp(&ca.report.score).then(ca.seed.cmp(&cb.seed))
    });
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keyed from the highest bound down, the pick is the one of keying every
    /// state (highest key, ties to the later), for fewer keys.
    #[test]
    fn keying_by_bounds_picks_what_keying_all_picks() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut keyed, mut all) = (0, 0);
        for _ in 0..2000 {
            let n = rng.random_range(1..8u32);
            // Coarse values, so bounds and keys tie often.
            let states: Vec<(f32, u32, f32)> = (0..n)
                .map(|i| {
                    let bound = rng.random_range(0..6) as f32 / 4.0;
                    let key = bound - rng.random_range(0..3) as f32 / 4.0;
                    (bound, i, key)
                })
                .collect();
            let exhaustive = states
                .iter()
                .max_by(|a, b| a.2.total_cmp(&b.2).then(a.1.cmp(&b.1)))
                .map(|&(_, order, key)| (order, key));
            all += states.len();
            let ordered: Vec<(f32, u32, (u32, f32))> = states.iter().map(|&(b, o, k)| (b, o, (o, k))).collect();
            let picked = best_within_bounds(ordered, |&(_, k)| {
                keyed += 1;
                (k, ())
            });
            assert_eq!(picked.map(|(s, k, _)| (s.0, k)), exhaustive, "{states:?}");
        }
        assert!(keyed * 2 < all, "{keyed} keyed of {all}");
    }

    fn scored(seed: u64, hull_iou: f32, legibility: Option<f32>) -> Candidate {
        let mut c = Candidate { seed, canvas: 64, glyphs: vec![], report: Default::default() };
        c.report.hull_iou = hull_iou;
        c.report.legibility = legibility;
        c.report.score = score(&c);
        c
    }

    #[test]
    fn shape_decides_among_legible_candidates_and_legibility_below_the_floor() {
        let cs = [
            scored(0, 0.80, Some(0.30)),
            scored(1, 0.74, Some(0.95)),
            scored(2, 0.76, Some(0.92)),
            scored(3, 0.70, Some(0.60)),
        ];
        // 2 and 1 read (above the floor): the better shape first; then the
        // misread ones by how far they fall short.
        assert_eq!(rank(&cs), vec![2, 1, 3, 0]);
        // Unmeasured (a script the recognizer does not read): shape alone, ties by seed.
        let plain = [scored(5, 0.7, None), scored(4, 0.7, None), scored(6, 0.9, None)];
        assert_eq!(rank(&plain), vec![2, 1, 0]);
    }

    #[test]
    fn a_glyph_flattened_past_the_free_factor_costs_the_log_of_the_excess() {
        // Within the free factor, wider or narrower: shape alone.
        assert_eq!(score_of(0.8, None, Some(1.9)), 0.8);
        assert_eq!(score_of(0.8, Some(0.95), Some(1.0)), 0.8);
        let flat = score_of(0.9, None, Some(3.0 * WIDEST_FREE));
        assert!((flat - (0.9 - 3f32.ln())).abs() < 1e-6, "{flat}");
        // A column of slabs loses to the row whose letters keep their shape.
        let mut column = scored(0, 0.89, None);
        column.report.widest = Some(3.9);
        column.report.score = score(&column);
        let mut row = scored(1, 0.61, None);
        row.report.widest = Some(WIDEST_FREE);
        row.report.score = score(&row);
        assert_eq!(rank(&[column, row]), vec![1, 0]);
    }

    fn refined(seed: u64, hull_iou: f32, crossings: u32, min_gap: Option<f32>) -> Candidate {
        use crate::candidate::{Checkpoint, LocalReport};
        let mut c = scored(seed, hull_iou, Some(0.95));
        let intersections = Intersections { self_intersections: 0, glyph_crossings: crossings };
        let kept =
            Checkpoint { iteration: 100, hull_iou, legibility: Some(0.95), widest: None, intersections, min_gap };
        let start = Checkpoint { iteration: 0, ..Default::default() };
        c.report.local = Some(LocalReport {
            intersections_after: intersections,
            kept_iteration: 100,
            checkpoints: vec![start, kept],
            ..Default::default()
        });
        c.report.score = score(&c);
        c
    }

    #[test]
    fn a_refined_result_whose_glyphs_cross_or_touch_ranks_below_a_clean_one() {
        let cs = [
            refined(0, 0.63, 4, Some(0.0)),
            refined(1, 0.57, 0, Some(4.4)),
            refined(2, 0.60, 0, Some(1.0)),
            refined(3, 0.56, 0, Some(4.2)),
            refined(4, 0.70, 1, Some(3.0)),
        ];
        assert_eq!(rank(&cs), vec![1, 3, 2, 4, 0]);
        // The key is the one the checkpoints are kept by, read off the kept one.
        assert!((cs[2].report.score - (score_of(0.60, Some(0.95), None) - TOUCHING)).abs() < 1e-6);
        assert!((cs[4].report.score - (score_of(0.70, Some(0.95), None) - CROSSING)).abs() < 1e-6);
    }
}
