//! Culling: the one ranking key every stage sorts candidates by, so that
//! the candidates the local level refines, the best result of `mst run` and
//! `mst eval`, and the order of a job's results through the API agree.

use crate::candidate::Candidate;

/// Below this legibility (the recognizer's per-character likelihood of the
/// word) a candidate loses score one for one: shape is chosen among the
/// candidates that read, and where none does, the most legible wins. At
/// 0.5 most misread candidates passed (BUNNY read as BJNNY at 0.75); 0.9
/// lifted PP-OCR exact reads from 0.50 to 0.78 on 18 quick entries.
pub const LEGIBLE: f32 = 0.9;

/// The ranking key of a measured candidate: its concave-hull IoU with the
/// mask, less its legibility's shortfall below [`LEGIBLE`] where legibility
/// was measured (the paper culls by IoU alone, which trades the word away).
pub fn score(c: &Candidate) -> f32 {
    score_of(c.report.hull_iou, c.report.legibility)
}

/// [`score`] from its two figures: what the levels' checkpoints are kept by.
pub fn score_of(hull_iou: f32, legibility: Option<f32>) -> f32 {
    hull_iou - legibility.map_or(0.0, |l| (LEGIBLE - l).max(0.0))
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
}
