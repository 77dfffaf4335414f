//! What each structural constraint of the local level buys: one global
//! candidate per seed, refined with every term and without each in turn,
//! each result read back and checked for crossings (`mst ablate`).

use super::{Entry, Language, MaskSource, Read, Readers, line_image};
use crate::candidate::Candidate;
use crate::global::{self, GlobalSettings};
use crate::local::{Intersections, LocalSettings};
use crate::mask::Mask;
use crate::pipeline;
use crate::text::{FontRequest, shape_word};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// The local level with every term, and without each.
pub const VARIANTS: [&str; 4] = ["all terms", "no OCR", "no collision", "no ARAP"];

fn variant(base: &LocalSettings, v: usize) -> LocalSettings {
    let mut s = base.clone();
    match v {
        1 => s.ocr = false,
        2 => s.collision = false,
        3 => s.arap = false,
        _ => {}
    }
    s
}

/// The reader the table counts for a language: PP-OCR where it reads the
/// script, tesseract for Korean and Arabic.
fn judge(lang: Language) -> &'static str {
    if lang.ppocr_reads() { "PP-OCR" } else { "tesseract" }
}

fn read(readers: &mut Readers, c: &Candidate, lang: Language, truth: &str, rtl: bool) -> Result<Read, String> {
    let glyphs: Vec<_> = c.outlines().collect();
    let (pp, tess) = readers.read(&line_image(&glyphs, rtl), lang, truth)?;
    Ok(pp.unwrap_or(tess))
}

/// One seed: the global result and each variant's refinement of it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SeedResult {
    pub seed: u64,
    pub global_hull_iou: f32,
    pub global_read: Read,
    pub global_intersections: Intersections,
    /// Per variant, in [`VARIANTS`] order.
    pub refined: Vec<VariantResult>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VariantResult {
    pub hull_iou: f32,
    pub read: Read,
    pub intersections: Intersections,
    pub local_ms: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AblationRow {
    pub entry: Entry,
    pub reader: String,
    pub seeds: Vec<SeedResult>,
}

/// Runs `entry` for seeds `0..seeds`.
pub fn ablate(
    entry: &Entry,
    seeds: u64,
    g: &GlobalSettings,
    l: &LocalSettings,
    readers: &mut Readers,
) -> Result<AblationRow, String> {
    let font = entry.font.as_deref().map_or(FontRequest::Default, |f| FontRequest::from_arg(f, 0));
    let word = shape_word(&entry.word, Some(entry.language.script()), &font).map_err(|e| e.to_string())?;
    let load = |size: u32| match &entry.mask {
        MaskSource::Shape(name) => Mask::builtin(name, size),
        MaskSource::Path(p) => Mask::from_path(p, size),
    };
    let mask = load(g.resolution).map_err(|e| e.to_string())?;
    let fine = load(l.resolution).map_err(|e| e.to_string())?;
    let globals: Vec<Candidate> = (0..seeds)
        .into_par_iter()
        .map(|s| global::run(&word, &mask, g, s, &mut |_| std::ops::ControlFlow::Continue(())).expect("not cancelled"))
        .map(|mut c| {
            c.report.hull_iou = crate::cull::hull_iou(&c, &mask);
            c
        })
        .collect();
    // Every (seed, variant) refinement is independent: all of them in parallel.
    let jobs: Vec<(usize, usize)> = (0..globals.len()).flat_map(|s| (0..VARIANTS.len()).map(move |v| (s, v))).collect();
    let refined: Vec<(Candidate, f64)> = jobs
        .par_iter()
        .map(|&(s, v)| {
            let settings = variant(l, v);
            let (mut r, ms) =
                pipeline::refine_each(&word, &mask, &fine, std::slice::from_ref(&globals[s]), &settings, &|_| {})
                    .map_err(|e| e.to_string())?;
            Ok((r.remove(0), ms))
        })
        .collect::<Result<_, String>>()?;
    let mut out = Vec::new();
    for (s, c) in globals.iter().enumerate() {
        let global_read = read(readers, c, entry.language, &word.word, word.rtl)?;
        let mut variants = Vec::new();
        for v in 0..VARIANTS.len() {
            let (r, ms) = &refined[s * VARIANTS.len() + v];
            let rep = r.report.local.as_ref().expect("refined candidates carry their local report");
            variants.push(VariantResult {
                hull_iou: r.report.hull_iou,
                read: read(readers, r, entry.language, &word.word, word.rtl)?,
                intersections: rep.intersections_after,
                local_ms: *ms,
            });
        }
        let before = refined[s * VARIANTS.len()].0.report.local.as_ref().map(|l| l.intersections_before);
        out.push(SeedResult {
            seed: c.seed,
            global_hull_iou: c.report.hull_iou,
            global_read,
            global_intersections: before.unwrap_or_default(),
            refined: variants,
        });
    }
    Ok(AblationRow { entry: entry.clone(), reader: judge(entry.language).into(), seeds: out })
}

/// Three tables: read-back rate, worst hull-IoU change, crossings left.
pub fn ablation_markdown(rows: &[AblationRow], command: &str) -> String {
    let mut md = String::new();
    let n = rows.first().map_or(0, |r| r.seeds.len());
    let _ = writeln!(
        md,
        "# Local-level ablation\n\nMade by `{command}`: per word, {n} seeds, one global candidate each, refined with every term and without each in turn.\n"
    );
    let header = |md: &mut String, first: &str| {
        let _ = writeln!(md, "| word | {first} | global | {} |", VARIANTS.join(" | "));
        let _ = writeln!(md, "|---|---|---|{}", "---|".repeat(VARIANTS.len()));
    };
    let _ = writeln!(md, "## Read back exactly (of {n} seeds)\n");
    header(&mut md, "reader");
    for r in rows {
        let count = |f: &dyn Fn(&SeedResult) -> bool| r.seeds.iter().filter(|s| f(s)).count();
        let cells: Vec<String> =
            (0..VARIANTS.len()).map(|v| format!("{}/{n}", count(&|s| s.refined[v].read.exact))).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {}/{n} | {} |",
            r.entry.word,
            r.reader,
            count(&|s| s.global_read.exact),
            cells.join(" | ")
        );
    }
    let _ = writeln!(md, "\n## Mean character accuracy\n");
    header(&mut md, "reader");
    for r in rows {
        let mean = |f: &dyn Fn(&SeedResult) -> f32| r.seeds.iter().map(f).sum::<f32>() / r.seeds.len().max(1) as f32;
        let cells: Vec<String> =
            (0..VARIANTS.len()).map(|v| format!("{:.2}", mean(&|s| s.refined[v].read.char_accuracy))).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {} |",
            r.entry.word,
            r.reader,
            mean(&|s| s.global_read.char_accuracy),
            cells.join(" | ")
        );
    }
    let _ = writeln!(md, "\n## Hull IoU: mean, and the worst change from the global result\n");
    header(&mut md, "—");
    for r in rows {
        let g = r.seeds.iter().map(|s| s.global_hull_iou).sum::<f32>() / r.seeds.len().max(1) as f32;
        let cells: Vec<String> = (0..VARIANTS.len())
            .map(|v| {
                let mean = r.seeds.iter().map(|s| s.refined[v].hull_iou).sum::<f32>() / r.seeds.len().max(1) as f32;
                let worst =
                    r.seeds.iter().map(|s| s.refined[v].hull_iou - s.global_hull_iou).fold(f32::INFINITY, f32::min);
                format!("{mean:.3} ({worst:+.3})")
            })
            .collect();
        let _ = writeln!(md, "| {} | | {g:.3} | {} |", r.entry.word, cells.join(" | "));
    }
    let _ = writeln!(md, "\n## Self-intersections + glyph crossings left (sum over seeds)\n");
    header(&mut md, "—");
    for r in rows {
        let sum = |f: &dyn Fn(&SeedResult) -> Intersections| {
            let (a, b) =
                r.seeds.iter().map(f).fold((0, 0), |(a, b), i| (a + i.self_intersections, b + i.glyph_crossings));
            format!("{a} + {b}")
        };
        let cells: Vec<String> = (0..VARIANTS.len()).map(|v| sum(&|s| s.refined[v].intersections)).collect();
        let _ = writeln!(md, "| {} | | {} | {} |", r.entry.word, sum(&|s| s.global_intersections), cells.join(" | "));
    }
    let _ = writeln!(md, "\n## Median local time per refinement, seconds (all refinements run side by side)\n");
    header(&mut md, "—");
    for r in rows {
        let cells: Vec<String> = (0..VARIANTS.len())
            .map(|v| {
                let mut t: Vec<f64> = r.seeds.iter().map(|s| s.refined[v].local_ms).collect();
                t.sort_by(f64::total_cmp);
                format!("{:.1}", t.get(t.len() / 2).copied().unwrap_or(0.0) / 1e3)
            })
            .collect();
        let _ = writeln!(md, "| {} | | | {} |", r.entry.word, cells.join(" | "));
    }
    md
}
