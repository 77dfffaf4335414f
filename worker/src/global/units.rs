//! Which lattice unit moves which part of the word: one unit per glyph,
//! pairs of neighbours in long words, and within a joined run one unit per
//! letter with the outline blended between them around the joins.

use crate::geom::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// How much of `p` each piece's unit moves: 1 for the nearest piece (inside
/// it counts as distance 0), falling linearly to 0 for pieces `width` farther
/// away, normalised. Continuous in `p`, so the run's outline stays whole.
pub(super) fn shares(pieces: &[(usize, Vec<Vec<Vec2>>)], p: Vec2, width: f32) -> Vec<(usize, f32)> {
    let d: Vec<f32> = pieces
        .iter()
        .map(|(_, rings)| {
            if crate::geom::winding(rings, p) != 0 {
                return 0.0;
            }
            rings.iter().flatten().map(|q| q.distance_squared(p)).fold(f32::INFINITY, f32::min).sqrt()
        })
        .collect();
    let best = d.iter().copied().fold(f32::INFINITY, f32::min);
    let mut out: Vec<(usize, f32)> = Vec::new();
    for ((u, _), di) in pieces.iter().zip(&d) {
        let w = (1.0 - (di - best) / width.max(1e-3)).max(0.0);
        match out.iter_mut().find(|(v, _)| v == u) {
            Some(e) => e.1 += w,
            None => out.push((*u, w)),
        }
    }
    let total: f32 = out.iter().map(|x| x.1).sum::<f32>().max(1e-6);
    out.iter_mut().for_each(|x| x.1 /= total);
    out
}

/// Units of adjacent glyphs: one per glyph for short words; for longer
/// words, pairs (and a few singles, placed by the seed).
pub(super) fn group(n: usize, group_above: usize, rng: &mut ChaCha8Rng, seed: u64) -> Vec<std::ops::Range<usize>> {
    if n <= group_above {
        return (0..n).map(|i| i..i + 1).collect();
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        let len = if i + 1 < n && (seed == 0 || rng.random_bool(0.75)) { 2 } else { 1 };
        out.push(i..i + len);
        i += len;
    }
    out
}

/// `units` cut wherever `part` (of a piece index) changes inside a unit, so no
/// unit spans two parts; unchanged where none does.
pub(super) fn split_runs(
    units: Vec<std::ops::Range<usize>>,
    part: impl Fn(usize) -> usize,
) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::with_capacity(units.len());
    for r in units {
        let mut start = r.start;
        for k in r.start + 1..r.end {
            if part(k) != part(k - 1) {
                out.push(start..k);
                start = k;
            }
        }
        out.push(start..r.end);
    }
    out
}
