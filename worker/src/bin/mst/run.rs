//! `mst run`: K global candidates in parallel, ranked, the best N refined.

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use mst::candidate::Candidate;
use mst::export::{SheetEntry, contact_sheet};
use mst::global::GlobalSettings;
use mst::input::{JobInput, MaskSource, ValidInput, WordInput};
use mst::local::LocalSettings;
use mst::pipeline;
use mst::render::Backend;
use mst::text::{FontRequest, Script};
use serde_json::json;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub(crate) struct RunArgs {
    /// The word to shape (1–12 characters).
    #[arg(long)]
    pub word: String,
    /// A built-in silhouette (see `mst shapes`).
    #[arg(long, required_unless_present = "mask", conflicts_with = "mask")]
    pub shape: Option<String>,
    /// A mask image (PNG, JPEG or WebP): the object on a plain background, or with alpha.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// A font file (TTF, OTF or TTC) or an installed font's name.
    #[arg(long)]
    pub font: Option<String>,
    /// Face index inside a TTC collection.
    #[arg(long, default_value_t = 0)]
    pub face: u32,
    /// The word's script, when the guess from its characters is wrong.
    #[arg(long, value_parser = clap::builder::ValueParser::new(str::parse::<Script>))]
    pub script: Option<Script>,
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub candidates: u32,
    /// How many of the best candidates to keep (default: 4, or all when fewer).
    #[arg(long)]
    pub top: Option<u32>,
    /// First seed; candidate i uses seed + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u32).range(1..=20000))]
    pub iterations: u32,
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(64..=1024))]
    pub resolution: u32,
    /// Advanced: global-level settings as JSON, merged over the defaults
    /// (e.g. '{"weights":{"overlap":3000},"rates":{"lattice":0.3}}').
    #[arg(long)]
    pub settings: Option<String>,
    /// Refine the top candidates at the local level (`--local false` to skip).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub local: bool,
    /// Ablation: no OCR term at the local level.
    #[arg(long)]
    pub no_ocr: bool,
    /// Ablation: no collision term at the local level.
    #[arg(long)]
    pub no_collision: bool,
    /// Ablation: no ARAP term at the local level.
    #[arg(long)]
    pub no_arap: bool,
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u32).range(1..=20000))]
    pub local_iterations: u32,
    /// Advanced: local-level settings as JSON, merged over the defaults
    /// (e.g. '{"weights":{"arap":1.0},"tau_px":6}').
    #[arg(long)]
    pub local_settings: Option<String>,
    /// The renderer: `auto` takes a real GPU adapter when there is one, else
    /// the CPU; `wgpu` takes any adapter, a software one (lavapipe) included.
    #[arg(long, value_enum, default_value_t = Backend::Auto, env = "MST_BACKEND")]
    pub backend: Backend,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

/// The flags as a job's input.
pub(crate) fn job_input(a: &RunArgs) -> Result<JobInput> {
    let font = a.font.as_deref().map_or(FontRequest::Default, |f| FontRequest::from_arg(f, a.face));
    let mask = match (&a.shape, &a.mask) {
        (_, Some(p)) => MaskSource::Path(p.clone()),
        (Some(s), None) => MaskSource::Shape(s.clone()),
        (None, None) => bail!("give a built-in shape with --shape or a mask image with --mask"),
    };
    Ok(JobInput { word: WordInput { word: a.word.clone(), script: a.script, font }, mask })
}

/// Shapes the word and loads the mask, or says exactly what is wrong.
pub(crate) fn prepare(a: &RunArgs) -> Result<ValidInput> {
    Ok(job_input(a)?.validate(a.resolution)?)
}

pub(crate) fn run(a: RunArgs) -> Result<()> {
    let top = a.top.unwrap_or(a.candidates.min(4));
    if top == 0 || top > a.candidates {
        bail!("--top must be between 1 and --candidates ({})", a.candidates);
    }
    let input = prepare(&a)?;
    let (word, mask) = (&input.word, &input.mask);
    std::fs::create_dir_all(a.out.join("candidates")).with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut settings: GlobalSettings = match &a.settings {
        Some(j) => serde_json::from_str(j).context("--settings is not valid global-settings JSON")?,
        None => GlobalSettings::default(),
    };
    settings.iterations = a.iterations;
    settings.resolution = a.resolution;
    settings.backend = a.backend;

    let bar = ProgressBar::new(a.candidates as u64 * a.iterations as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}/{duration}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} candidates", a.candidates));
    let tick = |n: u64| bar.inc(n);
    let (ranked, times) = pipeline::global_ranked(word, mask, &settings, a.seed, a.candidates, &tick);
    bar.finish_and_clear();
    let wall = std::time::Duration::from_secs_f64((times.global_ms + times.cull_ms) / 1e3);
    std::fs::write(a.out.join("mask.png"), mask.to_png())?;
    let mut entries = Vec::new();
    for (rank, c) in ranked.iter().enumerate() {
        let stem = format!("candidates/rank{:02}-seed{}", rank + 1, c.seed);
        std::fs::write(a.out.join(format!("{stem}.svg")), mst::export::svg(c))?;
        std::fs::write(a.out.join(format!("{stem}.png")), mst::export::png(c, 512))?;
        if std::env::var_os("MST_DEBUG_COLORS").is_some() {
            mst::export::render_colored(c, 512).save_png(a.out.join(format!("{stem}-colors.png")))?;
        }
        entries.push(json!({
            "rank": rank + 1,
            "seed": c.seed,
            "top": rank < top as usize,
            "svg": format!("{stem}.svg"),
            "png": format!("{stem}.png"),
            "score": c.report.score,
            "legibility": c.report.legibility,
            "hull_iou": c.report.hull_iou,
            "pixel_iou": c.report.pixel_iou,
            "area_ratios": c.report.area_ratios,
            "overlaps": c.report.overlaps,
            "tilts": c.report.tilts,
            "leans": c.report.leans,
            "timings": c.report.timings,
            "losses": c.report.losses,
        }));
    }
    let refined = if a.local { refine_top(&a, &input, &ranked[..top as usize])? } else { Vec::new() };
    let mut refined_entries = Vec::new();
    if !refined.is_empty() {
        std::fs::create_dir_all(a.out.join("refined"))?;
    }
    // Refined results are ranked among themselves; each is paired with the
    // global candidate it came from (same seed).
    let source = |r: &Candidate| ranked.iter().find(|g| g.seed == r.seed).expect("refined from a ranked candidate");
    for (rank, r) in refined.iter().enumerate() {
        let g = source(r);
        let stem = format!("refined/rank{:02}-seed{}", rank + 1, r.seed);
        std::fs::write(a.out.join(format!("{stem}.svg")), mst::export::svg(r))?;
        std::fs::write(a.out.join(format!("{stem}.png")), mst::export::png(r, 512))?;
        let lr = r.report.local.as_ref();
        refined_entries.push(json!({
            "rank": rank + 1,
            "seed": r.seed,
            "svg": format!("{stem}.svg"),
            "png": format!("{stem}.png"),
            "global_hull_iou": g.report.hull_iou,
            "score": r.report.score,
            "legibility": r.report.legibility,
            "hull_iou": r.report.hull_iou,
            "pixel_iou": r.report.pixel_iou,
            "local": lr,
        }));
    }
    // The sheet: every global candidate, then the refined ones.
    let mut sheet: Vec<SheetEntry> = ranked
        .iter()
        .enumerate()
        .map(|(r, c)| SheetEntry {
            candidate: c,
            label: sheet_label(&format!("#{}", r + 1), c),
            highlight: r < top as usize,
        })
        .collect();
    let pad = (8 - sheet.len() % 8) % 8;
    if !refined.is_empty() && pad > 0 {
        // Start the refined results on their own row.
        let filler = &ranked[0];
        for _ in 0..pad {
            sheet.push(SheetEntry { candidate: filler, label: String::new(), highlight: false });
        }
    }
    for (r, c) in refined.iter().enumerate() {
        sheet.push(SheetEntry { candidate: c, label: sheet_label(&format!("R{}", r + 1), c), highlight: true });
    }
    std::fs::write(a.out.join("sheet.png"), contact_sheet(&sheet, &mask.data, 192, 8))?;
    if let Some(best) = refined.first() {
        std::fs::write(a.out.join("best-refined.svg"), mst::export::svg(best))?;
        std::fs::write(a.out.join("best-refined.png"), mst::export::png(best, 512))?;
    }
    if let Some(best) = ranked.first() {
        std::fs::write(a.out.join("best.svg"), mst::export::svg(best))?;
        std::fs::write(a.out.join("best.png"), mst::export::png(best, 512))?;
    }
    let report = json!({
        "word": word.word,
        "script": word.script,
        "font": word.font.name,
        "shape": a.shape,
        "mask": a.mask,
        "canvas": mask.size,
        "backend": ranked.first().map(|c| c.report.backend.clone()),
        "ocr_provider": mst::models::execution_provider(),
        "pieces": ranked.first().and_then(|c| c.report.pieces),
        "settings": settings,
        "wall_ms": wall.as_secs_f64() * 1e3,
        "candidates": entries,
        "local_settings": local_settings(&a)?,
        "refined": refined_entries,
    });
    std::fs::write(a.out.join("report.json"), serde_json::to_string_pretty(&report)?)?;
    for r in &refined {
        let g = source(r);
        let l = r.report.local.as_ref().expect("refined candidates carry their local report");
        println!(
            "refined seed {}: hull IoU {:.3} -> {:.3}; self-intersections {} -> {}, glyph crossings {} -> {}; folds cut {}, collapsed contours dropped {}; ocr {}; {:.0} ms",
            r.seed,
            g.report.hull_iou,
            r.report.hull_iou,
            l.intersections_before.self_intersections,
            l.intersections_after.self_intersections,
            l.intersections_before.glyph_crossings,
            l.intersections_after.glyph_crossings,
            l.loops_cut,
            l.contours_dropped,
            l.ocr,
            l.timings.total_ms
        );
    }
    if let Some(p) = ranked.first().and_then(|c| c.report.pieces) {
        println!(
            "mask in pieces: the word across {} piece(s), {} left out (too small for a glyph, or more pieces than glyphs), {} speck(s) dropped",
            p.used, p.left_out, p.dropped_specks
        );
    }
    let best = ranked.first().map(|c| c.report.hull_iou).unwrap_or(0.0);
    println!(
        "{} candidates in {:.1} s; best hull IoU {:.3} (seed {}); wrote {}",
        ranked.len(),
        wall.as_secs_f64(),
        best,
        ranked.first().map(|c| c.seed).unwrap_or(0),
        a.out.display()
    );
    Ok(())
}

/// The local settings from the command line.
pub(crate) fn local_settings(a: &RunArgs) -> Result<LocalSettings> {
    let mut s: LocalSettings = match &a.local_settings {
        Some(j) => serde_json::from_str(j).context("--local-settings is not valid local-settings JSON")?,
        None => LocalSettings::default(),
    };
    s.iterations = a.local_iterations;
    s.ocr &= !a.no_ocr;
    s.collision &= !a.no_collision;
    s.arap &= !a.no_arap;
    s.backend = a.backend;
    Ok(s)
}

/// Refines `top` in parallel on the mask loaded again at the local
/// resolution; the results best first.
fn refine_top(a: &RunArgs, input: &ValidInput, top: &[Candidate]) -> Result<Vec<Candidate>> {
    let s = local_settings(a)?;
    let fine_mask = input.mask_at(s.resolution)?;
    let (word, mask) = (&input.word, &input.mask);
    let bar = ProgressBar::new(top.len() as u64 * s.iterations as u64);
    bar.set_message(format!("refining {}", top.len()));
    let tick = |n: u64| bar.inc(n);
    let (refined, _) = pipeline::refine_each(word, mask, &fine_mask, top, &s, &tick)?;
    bar.finish_and_clear();
    Ok(refined)
}

/// A sheet cell's label: its rank (`#k` a global candidate, `Rk` a refined
/// one), hull IoU and, where the ranking's reader reads the script, its
/// legibility, so a candidate ranked low for reading badly shows why.
fn sheet_label(rank: &str, c: &mst::candidate::Candidate) -> String {
    match c.report.legibility {
        Some(l) => format!("{rank} IoU {:.2} read {:.2}", c.report.hull_iou, l),
        None => format!("{rank} IoU {:.3}", c.report.hull_iou),
    }
}
