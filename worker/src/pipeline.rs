//! A whole job on one machine: K global candidates in parallel, ranked by
//! hull IoU, the best N refined at the local level. The CLI's `run` and
//! `eval` use it; the service spreads the same stages over its workers.

use crate::candidate::Candidate;
use crate::global::{self, GlobalSettings};
use crate::local::{self, LocalSettings, RefineError};
use crate::mask::Mask;
use crate::text::ShapedWord;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

/// Called from the worker threads with iterations done since the last call.
pub type Tick<'a> = &'a (dyn Fn(u64) + Sync);

/// Wall time of each stage, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageTimes {
    pub global_ms: f64,
    pub cull_ms: f64,
    pub local_ms: f64,
}

/// Candidates for seeds `seed..seed + k`, best hull IoU first, and the
/// time the global level and the ranking took.
pub fn global_ranked(
    word: &ShapedWord,
    mask: &Mask,
    settings: &GlobalSettings,
    seed: u64,
    k: u32,
    tick: Tick,
) -> (Vec<Candidate>, StageTimes) {
    let t0 = Instant::now();
    let candidates: Vec<Candidate> = (0..k as u64)
        .into_par_iter()
        .map(|i| {
            let mut last = 0;
            let mut progress = |p: global::Progress| {
                if p.iteration - last >= 25 || p.iteration == p.total {
                    tick((p.iteration - last) as u64);
                    last = p.iteration;
                }
                ControlFlow::Continue(())
            };
            global::run(word, mask, settings, seed + i, &mut progress).expect("never cancelled here")
        })
        .collect();
    let t1 = Instant::now();
    let order = crate::cull::rank(&candidates);
    let mut slots: Vec<Option<Candidate>> = candidates.into_iter().map(Some).collect();
    let ranked = order.iter().filter_map(|&i| slots[i].take()).collect();
    let times = StageTimes {
        global_ms: (t1 - t0).as_secs_f64() * 1e3,
        cull_ms: t1.elapsed().as_secs_f64() * 1e3,
        local_ms: 0.0,
    };
    (ranked, times)
}

/// Refines `top` in parallel on `fine_mask` (the mask loaded again at the
/// local resolution: a clean edge, not an upscaled one). Each result's hull
/// IoU is then measured on `mask`, the global canvas, like the candidates
/// it is compared with.
pub fn refine_each(
    word: &ShapedWord,
    mask: &Mask,
    fine_mask: &Mask,
    top: &[Candidate],
    settings: &LocalSettings,
    tick: Tick,
) -> Result<(Vec<Candidate>, f64), RefineError> {
    let t0 = Instant::now();
    let refined = top
        .par_iter()
        .map(|c| {
            let mut progress = |p: global::Progress| {
                if p.iteration.is_multiple_of(25) {
                    tick(25);
                }
                ControlFlow::Continue(())
            };
            let mut r = local::refine(word, fine_mask, c, settings, c.seed, &mut progress)?;
            r.report.hull_iou = crate::cull::hull_iou(&r, mask);
            Ok(r)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((refined, t0.elapsed().as_secs_f64() * 1e3))
}
