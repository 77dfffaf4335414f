//! Culling: the one ranking key every stage sorts candidates by, so that
//! the candidates the local level refines, the best result of `mst run` and
//! `mst eval`, and the order of a job's results through the API agree.

use crate::candidate::Candidate;

/// The ranking key of a scored candidate: its concave-hull IoU with the mask
/// (`metric::hull_iou`, set by the stage that made it).
pub fn score(c: &Candidate) -> f32 {
    c.report.hull_iou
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

/// The best of `candidates` by [`rank`]'s order.
pub fn best(candidates: &[Candidate]) -> Option<&Candidate> {
    rank(candidates).first().map(|&i| &candidates[i])
}
