//! A long word broken over lines: a compact object holds it better in two or
//! three rows, one above the other, than along one row, where the letters at
//! the ends shrink into the object's thin edges (ELEPHANT's E and T on an
//! elephant), or down one column of many letters (PENGUIN on a penguin).
//!
//! The word's glyphs, in reading order, are cut into lines of about equal
//! length, each of at least [`min_per_line`] glyphs; the object is cut top to
//! bottom into bands holding shares of its area in proportion to the lines'
//! lengths ([`Mask::bands`]), and each line is laid out across its band as a
//! horizontal row. The word is one word still: one hull over all its lines,
//! one placement, its glyphs' sizes balanced over the whole word.

use crate::mask::Mask;
use crate::text::Script;
use std::ops::Range;

/// How much better (initial hull IoU) the broken word must fit than the best
/// row or column: a word on one line reads at a glance, one over lines a
/// line at a time.
pub const LINES_MARGIN: f32 = 0.05;

/// The most lines a word is broken over.
pub const MAX_LINES: usize = 3;

/// The fewest glyphs a line holds, by script; `None` where words are not
/// broken over lines: Arabic, whose letters join across the word, and the
/// scripts without defaults of their own (some join too). Three for
/// Latin, where a line of two reads as a syllable cut off; two for Chinese,
/// Japanese and Korean, whose characters read one by one.
pub fn min_per_line(script: Script) -> Option<usize> {
    match script {
        Script::Latin => Some(3),
        Script::Chinese | Script::Japanese | Script::Korean => Some(2),
        Script::Arabic | Script::Other => None,
    }
}

/// The ways to break a word whose glyphs are `lengths` long (in reading
/// order, gaps included) over two to [`MAX_LINES`] lines of at least `min`
/// glyphs: for each number of lines, the breaks whose longest line is
/// shortest (ties: the longer first line). A text of several words
/// (`word_starts`, see [`crate::text::ShapedWord::word_starts`]) breaks
/// only between its words, however short.
///
/// ```
/// use mst::global::line_breaks;
/// // ELEPHANT, every letter alike, at least three a line: ELEP | HANT.
/// assert_eq!(line_breaks(&[1.0; 8], &[false; 8], 3), vec![vec![0..4, 4..8]]);
/// // SEA TURTLE: SEA | TURTLE, not SEAT | URTLE.
/// let starts = [false, false, false, true, false, false, false, false, false];
/// assert_eq!(line_breaks(&[1.0; 9], &starts, 3), vec![vec![0..3, 3..9]]);
/// ```
pub fn line_breaks(lengths: &[f32], word_starts: &[bool], min: usize) -> Vec<Vec<Range<usize>>> {
    let n = lengths.len();
    let words = word_starts.iter().any(|s| *s);
    let min = if words { 1 } else { min.max(1) };
    let may_cut = |i: usize| !words || word_starts.get(i).copied().unwrap_or(false);
    let len = |r: &Range<usize>| lengths[r.clone()].iter().sum::<f32>();
    let mut out = Vec::new();
    for lines in 2..=MAX_LINES {
        if n < lines * min {
            break;
        }
        let mut best: Option<(f32, Vec<Range<usize>>)> = None;
        let mut consider = |cuts: &[usize]| {
            let bounds: Vec<usize> = std::iter::once(0).chain(cuts.iter().copied()).chain([n]).collect();
            let runs: Vec<Range<usize>> = bounds.windows(2).map(|w| w[0]..w[1]).collect();
            if runs.iter().any(|r| r.len() < min) || !cuts.iter().all(|&c| may_cut(c)) {
                return;
            }
            let longest = runs.iter().map(len).fold(0.0, f32::max);
            if best.as_ref().is_none_or(|(b, _)| longest < *b - 1e-6) {
                best = Some((longest, runs));
            }
        };
        // Latest cuts first, so a tie keeps the longer first line.
        for i in (1..n).rev() {
            if lines == 2 {
                consider(&[i]);
            } else {
                for j in (i + 1..n).rev() {
                    consider(&[i, j]);
                }
            }
        }
        out.extend(best.map(|(_, runs)| runs));
    }
    out
}

/// `mask` cut into one band per line, in proportion to the lines' lengths;
/// `None` when a band is too thin to hold its line (under half its share).
pub(super) fn bands_for(mask: &Mask, lines: &[Range<usize>], lengths: &[f32]) -> Option<Vec<(Mask, Range<usize>)>> {
    let shares: Vec<f32> = lines.iter().map(|r| lengths[r.clone()].iter().sum::<f32>()).collect();
    let total: f32 = shares.iter().sum::<f32>().max(1e-9);
    let bands = mask.bands(&shares);
    let thin = bands.iter().zip(&shares).any(|(b, s)| (b.area as f32) < 0.5 * s / total * mask.area as f32);
    (!thin).then(|| bands.into_iter().zip(lines.iter().cloned()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breaks_balance_the_lines_and_keep_the_fewest_glyphs_a_line() {
        // Too short to break at three a line.
        assert!(line_breaks(&[1.0; 5], &[false; 5], 3).is_empty());
        // Six: two lines of three; three lines need nine.
        assert_eq!(line_breaks(&[1.0; 6], &[false; 6], 3), vec![vec![0..3, 3..6]]);
        // A wide first glyph: the first line holds fewer.
        assert_eq!(line_breaks(&[3.0, 1.0, 1.0, 1.0, 1.0, 1.0], &[false; 6], 2)[0], vec![0..2, 2..6]);
        // Seven at two a line: 4 | 3, and 3 | 2 | 2 (the longer first line on ties).
        assert_eq!(line_breaks(&[1.0; 7], &[false; 7], 2), vec![vec![0..4, 4..7], vec![0..3, 3..5, 5..7]]);
        // Words: A CAT ON (1, 3, 2 glyphs) breaks at its spaces only, lines of one allowed.
        let starts = [false, true, false, false, true, false];
        assert_eq!(line_breaks(&[1.0; 6], &starts, 3), vec![vec![0..4, 4..6], vec![0..1, 1..4, 4..6]]);
    }

    #[test]
    fn bands_follow_the_lines_lengths_top_to_bottom() {
        let m = Mask::builtin("cat", 96).unwrap();
        let lengths = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        let b = bands_for(&m, &[0..2, 2..6], &lengths).unwrap();
        assert_eq!(b.len(), 2);
        let share = b[0].0.area as f32 / m.area as f32;
        assert!((share - 1.0 / 3.0).abs() < 0.05, "{share}");
        assert!(b[0].0.frame.centre.y < b[1].0.frame.centre.y);
        assert_eq!((b[0].1.clone(), b[1].1.clone()), (0..2, 2..6));
    }
}
