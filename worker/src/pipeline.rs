//! A job's stages as functions of one candidate, and the whole job on one
//! machine as loops over them: K global candidates in parallel, ranked by
//! [`cull::rank`], the best N refined at the local level. `mst run` and
//! `mst eval` run the loops; the service runs one stage function a task, so
//! every front end scores and ranks a candidate the same way.

use crate::candidate::{Candidate, Progress};
use crate::cull;
use crate::global::{self, Cancelled, GlobalSettings};
use crate::local::{self, LocalSettings, RefineError};
use crate::mask::Mask;
use crate::render::Backend;
use crate::render::gpu::Gpu;
use crate::text::ShapedWord;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

/// Called from the worker threads with iterations done since the last call.
pub type Tick<'a> = &'a (dyn Fn(u64) + Sync);

/// A stage's progress callback: `Break` stops it.
pub type OnProgress<'a> = &'a mut dyn FnMut(Progress) -> ControlFlow<()>;

/// Wall time of each stage, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageTimes {
    pub global_ms: f64,
    pub cull_ms: f64,
    pub local_ms: f64,
}

/// Measures the candidate's legibility (unless its level read it already)
/// and sets its ranking key.
fn scored(mut c: Candidate, word: &ShapedWord) -> Candidate {
    if !std::mem::take(&mut c.report.read) {
        c.report.legibility = crate::legibility::measure(&c, word);
    }
    c.report.widest = Some(crate::legibility::widest(c.outlines(), word.glyphs.iter().map(|g| &g.outline)));
    c.report.score = cull::score(&c);
    c
}

/// One global candidate for `seed`, scored for ranking.
pub fn global_candidate(
    word: &ShapedWord,
    mask: &Mask,
    settings: &GlobalSettings,
    seed: u64,
    on_progress: OnProgress,
) -> Result<Candidate, Cancelled> {
    global::run(word, mask, settings, seed, on_progress).map(|c| scored(c, word))
}

/// One refinement of `c` on `fine_mask` (the mask loaded again at the local
/// resolution), scored on `mask`, the global canvas, like the candidates it
/// is ranked with.
pub fn refined_candidate(
    word: &ShapedWord,
    mask: &Mask,
    fine_mask: &Mask,
    c: &Candidate,
    settings: &LocalSettings,
    on_progress: OnProgress,
) -> Result<Candidate, RefineError> {
    let mut r = local::refine(word, fine_mask, c, settings, c.seed, on_progress)?;
    r.report.hull_iou = crate::metric::hull_iou(&r, mask);
    Ok(scored(r, word))
}

/// `candidates` in ranking order, best first.
pub fn ranked(candidates: Vec<Candidate>) -> Vec<Candidate> {
    let order = cull::rank(&candidates);
    let mut slots: Vec<Option<Candidate>> = candidates.into_iter().map(Some).collect();
    order.iter().filter_map(|&i| slots[i].take()).collect()
}

/// Reports to `tick` every 25 iterations and at the end; never stops.
fn ticking(tick: Tick<'_>) -> impl FnMut(Progress) -> ControlFlow<()> + '_ {
    let mut last = 0;
    move |p: Progress| {
        if p.iteration - last >= 25 || p.iteration == p.total {
            tick((p.iteration - last) as u64);
            last = p.iteration;
        }
        ControlFlow::Continue(())
    }
}

/// Candidates for seeds `seed..seed + k`, best first, and the time the
/// global level and the ranking took.
pub fn global_ranked(
    word: &ShapedWord,
    mask: &Mask,
    settings: &GlobalSettings,
    seed: u64,
    k: u32,
    tick: Tick,
) -> (Vec<Candidate>, StageTimes) {
    let t0 = Instant::now();
    let seeds: Vec<u64> = (0..k as u64).map(|i| seed + i).collect();
    // On a GPU the candidates step in lockstep, one submission for all.
    let gpu = match settings.backend {
        Backend::Cpu => None,
        b => Gpu::shared(b).ok(),
    };
    let candidates: Vec<Candidate> = match gpu {
        Some(gpu) => {
            let mut last = 0;
            let mut each = |p: Progress| {
                if p.iteration - last >= 25 || p.iteration == p.total {
                    tick((p.iteration - last) as u64 * k as u64);
                    last = p.iteration;
                }
                ControlFlow::Continue(())
            };
            global::run_lockstep(word, mask, settings, &seeds, gpu, &mut each)
                .expect("never cancelled here")
                .into_par_iter()
                .map(|c| scored(c, word))
                .collect()
        }
        None => seeds
            .into_par_iter()
            .map(|s| global_candidate(word, mask, settings, s, &mut ticking(tick)).expect("never cancelled here"))
            .collect(),
    };
    let t1 = Instant::now();
    let ranked = ranked(candidates);
    let times = StageTimes {
        global_ms: (t1 - t0).as_secs_f64() * 1e3,
        cull_ms: t1.elapsed().as_secs_f64() * 1e3,
        local_ms: 0.0,
    };
    (ranked, times)
}

/// Refines each of `top` in parallel; the results in ranking order, best
/// first, and the time it took.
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
        .map(|c| refined_candidate(word, mask, fine_mask, c, settings, &mut ticking(tick)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((ranked(refined), t0.elapsed().as_secs_f64() * 1e3))
}
