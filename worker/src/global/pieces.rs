//! A word across a mask in several pieces: which glyphs go in which piece.
//!
//! The pieces are read in the script's direction (left to right, right to left
//! for right-to-left scripts), and the word's glyphs, in reading order, are
//! dealt out in runs: each piece gets at least one glyph and the rest go by
//! area (D'Hondt: the next glyph to the piece with the most area per glyph),
//! so a glyph stays whole in one piece. With more pieces than glyphs the
//! smallest are left out.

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

/// The plan for `n` glyphs in `mask`; `None` when the mask is one piece.
pub fn plan(mask: &Mask, n: usize, rtl: bool) -> Option<PiecePlan> {
    let mut pieces = mask.pieces();
    if pieces.len() <= 1 || n == 0 {
        return None;
    }
    let left_out = pieces.len().saturating_sub(n) as u32;
    pieces.truncate(n);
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

    #[test]
    fn glyphs_go_by_area_each_piece_one_at_least() {
        assert_eq!(deal(&[100, 100], 5), vec![3, 2]);
        assert_eq!(deal(&[300, 100], 4), vec![3, 1]);
        assert_eq!(deal(&[1000, 10, 10], 3), vec![1, 1, 1]);
        assert_eq!(deal(&[1000, 10], 6), vec![5, 1]);
    }
}
