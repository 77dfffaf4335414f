//! How the glyphs are arranged, as numbers a reader's complaints map to:
//! how far apart neighbours stay, how far a glyph turned, and how much the
//! K candidates of one word differ (culling needs real alternatives).

use crate::candidate::Candidate;
use crate::geom::{Outline, Vec2};

/// The smallest gap between neighbouring glyphs (in reading order), in
/// pixels of a 256² canvas: 0 where their ink overlaps or touches; None for
/// a single glyph (a joined Arabic word).
pub fn min_gap(c: &Candidate) -> Option<f32> {
    let outlines: Vec<Outline> = c.outlines().cloned().collect();
    crate::spacing::min_gap(&outlines, c.canvas)
}

/// The share of the word's ink that lies outside its canvas (0 when all of
/// it is inside). The fill cannot see ink off the canvas, so a glyph that
/// does not fit costs nothing there, and the picture a user gets cuts it.
pub fn outside(c: &Candidate) -> f32 {
    let side = c.canvas;
    // Drawn on a canvas three times the side with the candidate's in the middle.
    let shift = Vec2::splat(side as f32);
    let shifted: Vec<Outline> = c.outlines().map(|o| o.map(|p| p + shift)).collect();
    let mut raster = crate::render::Raster::new(3 * side, shifted.len());
    raster.draw(&shifted);
    let cov = raster.coverage();
    let (mut all, mut inside) = (0.0f64, 0.0f64);
    for y in 0..3 * side {
        let row = &cov[(y * 3 * side) as usize..((y + 1) * 3 * side) as usize];
        let ink: f64 = row.iter().map(|&v| v as f64).sum();
        all += ink;
        if (side..2 * side).contains(&y) {
            inside += row[side as usize..2 * side as usize].iter().map(|&v| v as f64).sum::<f64>();
        }
    }
    if all <= 0.0 { 0.0 } else { (1.0 - inside / all).max(0.0) as f32 }
}

/// How evenly the glyphs share the word, against the font's glyphs `em`
/// (one per glyph of `c`): the smallest glyph's linear scale (the square
/// root of its area over its area in the font) over the word's geometric
/// mean, and the largest factor by which a glyph grew wider or narrower for
/// its height than designed (1 when undeformed). A tiny B reads as a speck
/// and a flattened A as a slab, however well the word fills the shape.
pub fn balance(c: &Candidate, em: &[&Outline]) -> (f32, f32) {
    let scales: Vec<f32> =
        c.glyphs.iter().zip(em).map(|(g, e)| crate::loss::log_scale(g.outline.area(), e.area().abs())).collect();
    if scales.is_empty() {
        return (1.0, 1.0);
    }
    let mean = scales.iter().sum::<f32>() / scales.len() as f32;
    let smallest = scales.iter().fold(f32::INFINITY, |m, &l| m.min(l)) - mean;
    (smallest.exp(), crate::legibility::widest(c.outlines(), em.iter().copied()))
}

/// The largest turn from upright of any glyph, degrees (after the global
/// level, where a glyph can turn; 0 when not recorded).
pub fn max_tilt(c: &Candidate) -> f32 {
    c.report.tilts.iter().fold(0.0, |m, t| m.max(t.abs()))
}

/// The largest lean of any glyph's strokes from the page's axes, degrees
/// (see `loss::mean_lean`; after the global level; 0 when not recorded).
/// At least the tilt: a shear leans the verticals the tilt halves.
pub fn max_lean(c: &Candidate) -> f32 {
    c.report.most_lean().unwrap_or(0.0)
}

/// How much the candidates' arrangements differ: the root-mean-square
/// distance of each glyph's centre from that glyph's mean centre over the
/// candidates, averaged over the glyphs, as a share of the canvas side.
/// The same arch 32 times scores near 0 however the letters wobble; a word
/// that starts in the tail in some candidates and in the head in others
/// scores high. (Ink IoU does not tell these apart.)
pub fn spread(candidates: &[Candidate]) -> f32 {
    let Some(first) = candidates.first() else { return 0.0 };
    let n = first.glyphs.len();
    if candidates.len() < 2 || n == 0 || candidates.iter().any(|c| c.glyphs.len() != n) {
        return 0.0;
    }
    let centre = |o: &Outline| o.bbox().center();
    let mut total = 0.0;
    for i in 0..n {
        let pts: Vec<Vec2> = candidates.iter().map(|c| centre(&c.glyphs[i].outline) / c.canvas as f32).collect();
        let mean = pts.iter().copied().sum::<Vec2>() / pts.len() as f32;
        total += (pts.iter().map(|p| p.distance_squared(mean)).sum::<f32>() / pts.len() as f32).sqrt();
    }
    total / n as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::candidate::{CandidateReport, PlacedGlyph};

    fn word(squares: &[(f32, f32)]) -> Candidate {
        Candidate {
            seed: 0,
            canvas: 256,
            glyphs: squares
                .iter()
                .map(|&(x, y)| PlacedGlyph { text: "a".into(), outline: Outline::square(x, y, 40.0) })
                .collect(),
            report: CandidateReport::default(),
        }
    }

    #[test]
    fn ink_off_the_canvas_is_a_share_of_the_word() {
        assert!(outside(&word(&[(10.0, 10.0), (100.0, 10.0)])) < 1e-3);
        // One of two 40² squares half off the left edge: a quarter of the ink.
        let half_off = outside(&word(&[(-20.0, 10.0), (100.0, 10.0)]));
        assert!((half_off - 0.25).abs() < 0.01, "{half_off}");
        assert!((outside(&word(&[(-60.0, 10.0), (300.0, 10.0)])) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn gaps_between_neighbours_in_pixels() {
        assert!((min_gap(&word(&[(10.0, 10.0), (55.0, 10.0), (100.0, 10.0)])).unwrap() - 5.0).abs() < 0.3);
        assert_eq!(min_gap(&word(&[(10.0, 10.0), (40.0, 10.0)])), Some(0.0), "overlapping ink has no gap");
        assert_eq!(min_gap(&word(&[(10.0, 10.0)])), None);
    }

    #[test]
    fn balance_finds_the_starved_and_the_flattened_glyph() {
        let em = Outline::square(0.0, 0.0, 1.0);
        let ems = [&em, &em, &em];
        let even = word(&[(10.0, 10.0), (55.0, 10.0), (100.0, 10.0)]);
        let (smallest, widest) = balance(&even, &ems);
        assert!((smallest - 1.0).abs() < 1e-4 && (widest - 1.0).abs() < 1e-3, "{smallest} {widest}");
        // The middle glyph at a quarter of the others' side, the last twice as wide as tall.
        let mut c = even.clone();
        c.glyphs[1].outline = Outline::square(55.0, 10.0, 10.0);
        c.glyphs[2].outline = c.glyphs[2].outline.map(|p| Vec2::new(100.0 + 2.0 * (p.x - 100.0), p.y));
        let (smallest, widest) = balance(&c, &ems);
        // Log scales ln 40, ln 10, ln(40·√2): the mean is ln 40 − ln 4 / 3 + ln 2 / 6.
        let expected = (10f32.ln() - (3.0 * 40f32.ln() - 4f32.ln() + 0.5 * 2f32.ln()) / 3.0).exp();
        assert!((smallest - expected).abs() < 1e-3, "{smallest} vs {expected}");
        assert!((widest - 2.0).abs() < 0.02, "{widest}");
    }

    #[test]
    fn the_same_arrangement_has_no_spread() {
        let a = word(&[(10.0, 10.0), (60.0, 10.0)]);
        assert_eq!(spread(&[a.clone(), a.clone()]), 0.0);
        let b = word(&[(10.0, 110.0), (60.0, 110.0)]);
        // Each glyph's centre is 100 px from the other candidate's: 50 px from the mean.
        assert!((spread(&[a, b]) - 50.0 / 256.0).abs() < 1e-5);
    }
}
