//! `mst bench`: how fast one candidate is on one core, where its time goes,
//! and how K candidates scale over all cores. Medians of repeated runs.

use anyhow::Result;
use clap::Args;
use mst::global::{self, GlobalSettings};
use mst::local::{self, LocalSettings};
use mst::mask::Mask;
use mst::render::Backend;
use mst::text::{FontRequest, shape_word};
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

#[derive(Args, Debug)]
pub(crate) struct BenchArgs {
    #[arg(long, default_value = "SHARK")]
    pub word: String,
    #[arg(long, default_value = "shark")]
    pub shape: String,
    /// Repetitions per figure (the median is printed).
    #[arg(long, default_value_t = 7)]
    pub runs: usize,
    #[arg(long, default_value_t = 500)]
    pub iterations: u32,
    /// Candidates for the all-cores figure.
    #[arg(long, default_value_t = 32)]
    pub candidates: u64,
    /// The renderer (see `mst run --backend`). On a software adapter such as
    /// lavapipe the wgpu figures say nothing about a GPU's speed.
    #[arg(long, value_enum, default_value_t = Backend::Auto, env = "MST_BACKEND")]
    pub backend: Backend,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub(crate) fn bench(a: BenchArgs) -> Result<()> {
    let word = shape_word(&a.word, None, &FontRequest::Default)?;
    let settings = GlobalSettings { iterations: a.iterations, backend: a.backend, ..GlobalSettings::default() };
    let mask = Mask::builtin(&a.shape, settings.resolution)?;
    let mut go = |_: mst::candidate::Progress| ControlFlow::Continue(());
    let runs = a.runs.max(1);
    println!(
        "word {} ({} glyphs), shape {}, {} iterations at {}x{}, {} runs each",
        a.word,
        word.glyphs.len(),
        a.shape,
        a.iterations,
        settings.resolution,
        settings.resolution,
        runs
    );
    let (mut total, mut render, mut backward, mut losses, mut cull) = (vec![], vec![], vec![], vec![], vec![]);
    let mut rendered = String::new();
    for r in 0..runs {
        let t = Instant::now();
        let c = global::run(&word, &mask, &settings, r as u64, &mut go)?;
        rendered = c.report.backend.clone();
        let wall = t.elapsed().as_secs_f64() * 1e3;
        let tm = c.report.timings;
        total.push(wall - tm.cull_ms);
        render.push(tm.render_ms);
        backward.push(tm.backward_ms);
        losses.push(tm.losses_ms);
        cull.push(tm.cull_ms);
    }
    println!("backend {} (asked: {})", rendered, a.backend);
    let t = median(total.clone());
    println!(
        "one candidate, one core: median {:.1} ms (min {:.1}, max {:.1})",
        t,
        total.iter().cloned().fold(f64::MAX, f64::min),
        total.iter().cloned().fold(0.0, f64::max)
    );
    let (r, b, l) = (median(render), median(backward), median(losses));
    println!("  render   {:>7.1} ms  {:>4.0}%", r, 100.0 * r / t);
    println!("  backward {:>7.1} ms  {:>4.0}%", b, 100.0 * b / t);
    println!("  losses   {:>7.1} ms  {:>4.0}%", l, 100.0 * l / t);
    println!("  hull IoU (culling, once per candidate) {:.1} ms", median(cull));

    local_bench(&word, &a.shape, &settings, runs)?;
    if let Some(ep) = mst::models::execution_provider() {
        println!("OCR execution provider: {ep}");
    }

    let cores = rayon::current_num_threads();
    // On a GPU the K candidates step in lockstep (as `mst run` and the
    // service's pipeline do), otherwise one per core.
    let gpu = match a.backend {
        Backend::Cpu => None,
        b => mst::render::gpu::Gpu::shared(b).ok(),
    };
    let mut walls = vec![];
    for _ in 0..runs.min(3) {
        let t = Instant::now();
        let seeds: Vec<u64> = (0..a.candidates).collect();
        match &gpu {
            Some(gpu) => {
                global::run_lockstep(&word, &mask, &settings, &seeds, gpu.clone(), &mut |_| ControlFlow::Continue(()))?;
            }
            None => {
                let _: Vec<_> = seeds
                    .into_par_iter()
                    .map(|s| global::run(&word, &mask, &settings, s, &mut |_| ControlFlow::Continue(())))
                    .collect();
            }
        }
        walls.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let w = median(walls);
    let serial = t * a.candidates as f64;
    println!(
        "{} candidates {} on {} threads: median {:.0} ms wall, {:.2}x the one-core rate",
        a.candidates,
        if gpu.is_some() { "in lockstep" } else { "one per core" },
        cores,
        w,
        serial / w
    );
    Ok(())
}

/// One local refinement of the best-seeded candidate, on this thread (one
/// core), with and without the OCR term.
fn local_bench(word: &mst::text::ShapedWord, shape: &str, g: &GlobalSettings, runs: usize) -> Result<()> {
    let mask = Mask::builtin(shape, g.resolution)?;
    let c = global::run(word, &mask, g, 0, &mut |_| ControlFlow::Continue(()))?;
    let base = LocalSettings { backend: g.backend, ..LocalSettings::default() };
    let fine = Mask::builtin(shape, base.resolution)?;
    // OCR off; on every 25 iterations (the default); every 10 (the default
    // before); every 3; on every iteration. Three runs each at most: slow.
    let reps = runs.min(3);
    for (ocr, every) in [(false, 25), (true, 25), (true, 10), (true, 3), (true, 1)] {
        let s = LocalSettings { ocr, ocr_every: every, ..base.clone() };
        let (mut total, mut guide, mut coll, mut arap, mut ocr_ms) = (vec![], vec![], vec![], vec![], vec![]);
        let mut status = mst::candidate::OcrStatus::Off;
        for _ in 0..reps {
            let t = Instant::now();
            let r = local::refine(word, &fine, &c, &s, 0, &mut |_| ControlFlow::Continue(()))?;
            total.push(t.elapsed().as_secs_f64() * 1e3);
            let l = r.report.local.expect("a local report");
            guide.push(l.timings.guide_ms);
            coll.push(l.timings.collision_ms);
            arap.push(l.timings.arap_ms);
            ocr_ms.push(l.timings.ocr_ms);
            status = l.ocr;
        }
        println!(
            "local refinement, {} iterations at {}x{}, one core, OCR {}{}: median of {reps} {:.0} ms",
            s.iterations,
            s.resolution,
            s.resolution,
            status,
            if ocr { format!(" (every {every})") } else { String::new() },
            median(total)
        );
        let it = s.iterations as f64;
        let unavailable = ocr && status == mst::candidate::OcrStatus::Unavailable;
        println!(
            "  per iteration: guide {:.3} ms, collision {:.3} ms, ARAP {:.3} ms, OCR {:.3} ms",
            median(guide) / it,
            median(coll) / it,
            median(arap) / it,
            median(ocr_ms) / it
        );
        if unavailable {
            break;
        }
    }
    Ok(())
}
