//! A word across a mask in several pieces: which glyphs go in which piece.
//!
//! The pieces are read in the script's direction (left to right, right to left
//! for right-to-left scripts), and the word's glyphs, in reading order, are
//! dealt out in runs: each piece gets at least one glyph and the rest go by
//! area (D'Hondt: the next glyph to the piece with the most area per glyph),
//! so a glyph stays whole in one piece. With more pieces than glyphs the
//! smallest are left out, and so is a piece too small to hold a glyph of the
//! word's mean share ([`MIN_SHARE_OF_A_GLYPH`]): a rain cloud's drops, a
//! butterfly's antennae cut loose.

use crate::candidate::PiecesReport;
use crate::mask::Mask;
use std::ops::Range;

/// The word's glyphs per piece, in reading order.
#[derive(Clone, Debug)]
pub struct PiecePlan {
    /// Each used piece and the glyphs (indices into the word) laid in it.
    pub runs: Vec<(Mask, Range<usize>)>,
    /// Pieces that got no glyph (the smallest, when there are more pieces than glyphs).
    pub left_out: u32,
}

/// A piece holds glyphs only if its area is at least this share of the mean
/// area per glyph (the pieces' total over the word's glyphs): a glyph squeezed
/// into less would not read, and would pull the word's sizes apart.
pub const MIN_SHARE_OF_A_GLYPH: f32 = 0.5;

/// The plan for `n` glyphs in `mask`; `None` when the mask is one piece.
pub fn plan(mask: &Mask, n: usize, rtl: bool) -> Option<PiecePlan> {
    let mut pieces = mask.pieces();
    if pieces.len() <= 1 || n == 0 {
        return None;
    }
    let all = pieces.len();
    let per_glyph = pieces.iter().map(|p| p.area as f32).sum::<f32>() / n as f32;
    // Largest first: the first always stays.
    pieces.truncate(n);
    let kept = 1 + pieces[1..].iter().take_while(|p| p.area as f32 >= MIN_SHARE_OF_A_GLYPH * per_glyph).count();
    pieces.truncate(kept);
    let left_out = (all - kept) as u32;
    // Reading order by the pieces' centres: x (mirrored for RTL), then y.
    let key = |m: &Mask| {
        let c = m.frame.centre;
        (if rtl { -c.x } else { c.x }, c.y)
    };
    pieces.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal));
    let counts = deal(&pieces.iter().map(|p| p.area).collect::<Vec<_>>(), n);
    let mut start = 0;
    let runs = pieces
        .into_iter()
        .zip(counts)
        .map(|(p, k)| {
            let r = start..start + k;
            start += k;
            (p, r)
        })
        .collect();
    Some(PiecePlan { runs, left_out })
}

/// The candidate's account of the pieces: `None` for a one-piece mask with
/// nothing dropped, so such candidates read as they always did.
pub(crate) fn report(mask: &Mask, plan: Option<&PiecePlan>) -> Option<PiecesReport> {
    match plan {
        None if mask.dropped_specks == 0 => None,
        None => Some(PiecesReport { used: 1, left_out: 0, dropped_specks: mask.dropped_specks }),
        Some(p) => {
            Some(PiecesReport { used: p.runs.len() as u32, left_out: p.left_out, dropped_specks: mask.dropped_specks })
        }
    }
}

/// `n` glyphs over pieces of `areas` (`n ≥ areas.len()`): one each, then by area
/// (D'Hondt; ties to the earlier piece).
fn deal(areas: &[u32], n: usize) -> Vec<usize> {
    let mut counts = vec![1usize; areas.len()];
    for _ in areas.len()..n {
        let next = (0..areas.len())
            .max_by(|&a, &b| {
                let (qa, qb) = (areas[a] as f64 / (counts[a] + 1) as f64, areas[b] as f64 / (counts[b] + 1) as f64);
                qa.total_cmp(&qb).then(b.cmp(&a))
            })
            .expect("at least one piece");
        counts[next] += 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Filled discs `(cx, cy, r)` on a `size`² canvas, as a mask.
    fn discs(size: u32, discs: &[(f32, f32, f32)]) -> Mask {
        crate::testing::mask_where(size * 2, size, 128, |x, y| {
            let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
            discs.iter().any(|&(cx, cy, r)| (x - cx).powi(2) + (y - cy).powi(2) < r * r)
        })
    }

    #[test]
    fn pieces_read_in_the_script_direction_and_tiny_ones_hold_no_glyph() {
        // A big disc on the right, a middling one on the left, a small one (≈ 3%) between.
        let m = discs(200, &[(90.0, 100.0, 60.0), (195.0, 100.0, 18.0), (300.0, 100.0, 80.0)]);
        assert_eq!(m.pieces().len(), 3);
        let x = |p: &PiecePlan| p.runs.iter().map(|(m, r)| (m.frame.centre.x < 64.0, r.clone())).collect::<Vec<_>>();
        // Five glyphs: ≈ 20% of the area each; the small disc is under half of that.
        let p = plan(&m, 5, false).unwrap();
        assert_eq!((x(&p), p.left_out), (vec![(true, 0..2), (false, 2..5)], 1));
        let p = plan(&m, 5, true).unwrap();
        assert_eq!((x(&p), p.left_out), (vec![(false, 0..3), (true, 3..5)], 1), "right to left");
        // Two glyphs: the two largest pieces.
        assert_eq!(plan(&m, 2, false).unwrap().left_out, 1);
        // Twenty glyphs: 5% each, and the small disc holds one.
        let p = plan(&m, 20, false).unwrap();
        assert_eq!((p.runs.len(), p.left_out), (3, 0));
        assert_eq!(p.runs[1].1.len(), 1);
    }

    #[test]
    fn glyphs_go_by_area_each_piece_one_at_least() {
        assert_eq!(deal(&[100, 100], 5), vec![3, 2]);
        assert_eq!(deal(&[300, 100], 4), vec![3, 1]);
        assert_eq!(deal(&[1000, 10, 10], 3), vec![1, 1, 1]);
        assert_eq!(deal(&[1000, 10], 6), vec![5, 1]);
    }
}
