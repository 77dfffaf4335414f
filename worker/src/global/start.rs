//! Where a candidate starts: the word along the row (or column) whose plain
//! layout's hull fits the object best, its run in each of a mask's pieces,
//! or broken over lines stacked in the object ([`super::lines`]).

use super::layout::{
    Jitter, LayoutSettings, Placement, candidate_rows, horizontal_row, placements, relative_stretch_for,
};
use super::lines::{LINES_MARGIN, bands_for, line_breaks, min_per_line};
use super::pieces::PiecePlan;
use crate::geom::{Outline, Vec2};
use crate::mask::Mask;
use crate::metric;
use crate::text::ShapedWord;
use std::ops::Range;

/// How much better (initial hull IoU) a top-to-bottom column must fit than
/// a row for a word in a script that is not written in columns: a stacked
/// Latin word reads letter by letter, not as a word.
const COLUMN_MARGIN: f32 = 0.1;

/// A candidate's start: the glyphs placed, and the runs they are read in.
pub(super) struct Start {
    /// Each run's glyphs and reading direction: the whole word, a piece's
    /// glyphs, or a line's.
    pub runs: Vec<(Range<usize>, Vec2)>,
    /// Per glyph: its outline where it starts, and how it got there.
    pub placed: Vec<Outline>,
    pub maps: Vec<Placement>,
    /// Per glyph: the run it is in.
    pub run_of: Vec<usize>,
    /// Whether the runs are the lines of one word (not a mask's pieces).
    pub lines: bool,
}

impl Start {
    fn empty(lines: bool) -> Start {
        Start { runs: Vec::new(), placed: Vec::new(), maps: Vec::new(), run_of: Vec::new(), lines }
    }

    /// The next run: glyphs `r`, read along `dir`, placed by `maps` as `placed`.
    fn push(&mut self, r: Range<usize>, dir: Vec2, placed: Vec<Outline>, maps: Vec<Placement>) {
        self.run_of.extend(std::iter::repeat_n(self.runs.len(), r.len()));
        self.runs.push((r, dir));
        self.placed.extend(placed);
        self.maps.extend(maps);
    }
}

/// The start of `word` in `mask` (its pieces as `plan` deals them), jittered by `jitter`.
pub(super) fn start(
    word: &ShapedWord,
    mask: &Mask,
    plan: Option<&PiecePlan>,
    layout: &LayoutSettings,
    jitter: Jitter,
) -> Start {
    let n = word.glyphs.len();
    let layout = &LayoutSettings {
        relative_stretch: Some(layout.relative_stretch.unwrap_or_else(|| relative_stretch_for(word.script))),
        ..*layout
    };
    let em: Vec<&Outline> = word.glyphs.iter().map(|g| &g.outline).collect();
    let word_starts = word.word_starts();
    // The row whose plain layout's hull fits the object best; a column
    // only by a clear margin where the script is not written in columns.
    let column_handicap =
        layout.column_margin.unwrap_or(if word.script.reads_in_columns() { 0.0 } else { COLUMN_MARGIN });
    let lay = |r: Range<usize>, mask: &Mask| {
        candidate_rows(mask, word.rtl)
            .iter()
            .map(|row| {
                let jitter = Jitter { glyphs: &jitter.glyphs[r.clone()], scale: jitter.scale };
                let maps = placements(&em[r.clone()], &word_starts[r.clone()], mask, row, layout, jitter, word.rtl);
                let placed: Vec<Outline> = maps.iter().zip(&em[r.clone()]).map(|(m, g)| m.outline(g)).collect();
                let handicap = if row.is_column() { column_handicap } else { 0.0 };
                (metric::hull_iou_of(placed.iter(), mask) - handicap, row.dir, placed, maps)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .expect("at least one row")
    };
    match plan {
        None => {
            let (score, dir, placed, maps) = lay(0..n, mask);
            let one_run = Start { runs: vec![(0..n, dir)], placed, maps, run_of: vec![0; n], lines: false };
            match over_lines(word, &em, &word_starts, mask, layout, jitter) {
                Some((s, lines)) if s > score => lines,
                _ => one_run,
            }
        }
        Some(plan) => {
            let mut start = Start::empty(false);
            for (piece, r) in &plan.runs {
                let (_, dir, placed, maps) = lay(r.clone(), piece);
                start.push(r.clone(), dir, placed, maps);
            }
            start
        }
    }
}

/// The best start of `word` over lines, one per band of the object, and its
/// hull less the margin a broken word must win by; `None` where the word is
/// not broken (too short, a script never broken, the margin above 1).
fn over_lines(
    word: &ShapedWord,
    em: &[&Outline],
    word_starts: &[bool],
    mask: &Mask,
    layout: &LayoutSettings,
    jitter: Jitter,
) -> Option<(f32, Start)> {
    let margin = layout.lines_margin.unwrap_or(LINES_MARGIN);
    let min = layout.min_per_line.or(min_per_line(word.script)).filter(|_| margin <= 1.0)?;
    let lengths: Vec<f32> = em.iter().map(|g| g.bbox().size().x + layout.gap_em).collect();
    let lay_lines = |lines: &[Range<usize>]| {
        let bands = bands_for(mask, lines, &lengths)?;
        let mut start = Start::empty(true);
        for (band, r) in bands {
            let row = horizontal_row(&band, word.rtl);
            let jitter = Jitter { glyphs: &jitter.glyphs[r.clone()], scale: jitter.scale };
            let maps = placements(&em[r.clone()], &word_starts[r.clone()], &band, &row, layout, jitter, word.rtl);
            let placed = maps.iter().zip(&em[r.clone()]).map(|(m, g)| m.outline(g)).collect();
            start.push(r, row.dir, placed, maps);
        }
        Some((metric::hull_iou_of(start.placed.iter(), mask) - margin, start))
    };
    line_breaks(&lengths, word_starts, min).iter().filter_map(|l| lay_lines(l)).max_by(|a, b| a.0.total_cmp(&b.0))
}
