//! What each structural constraint of the local level buys: one global
//! candidate per seed, refined with every term and without each in turn,
//! each result read back and checked for crossings (`mst ablate`).

use super::{Entry, Language, Read, Readers};
use crate::candidate::Candidate;
use crate::geom::Intersections;
use crate::global::GlobalSettings;
use crate::legibility::line_image;
use crate::local::LocalSettings;
use crate::pipeline;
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
    let input = entry.input().validate(g.resolution).map_err(|e| e.to_string())?;
    let fine = input.mask_at(l.resolution).map_err(|e| e.to_string())?;
    let (word, mask) = (input.word, input.mask);
    let globals: Vec<Candidate> = (0..seeds)
        .into_par_iter()
        .map(|s| {
            pipeline::global_candidate(&word, &mask, g, s, &mut |_| std::ops::ControlFlow::Continue(()))
                .expect("not cancelled")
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

/// One table: a row per word, its global cell, then a cell per variant.
fn table(
    md: &mut String,
    title: &str,
    reader: bool,
    rows: &[AblationRow],
    cell: impl Fn(&AblationRow, Option<usize>) -> String,
) {
    let _ = writeln!(md, "\n## {title}\n");
    let _ = writeln!(md, "| word | {}global | {} |", if reader { "reader | " } else { "" }, VARIANTS.join(" | "));
    let _ = writeln!(md, "|---|{}---|{}", if reader { "---|" } else { "" }, "---|".repeat(VARIANTS.len()));
    for r in rows {
        let cells: Vec<String> = (0..VARIANTS.len()).map(|v| cell(r, Some(v))).collect();
        let who = if reader { format!("{} | ", r.reader) } else { String::new() };
        let _ = writeln!(md, "| {} | {who}{} | {} |", r.entry.word, cell(r, None), cells.join(" | "));
    }
}

/// The seed's result for variant `v`, or the global result for None.
fn pick(s: &SeedResult, v: Option<usize>) -> (&Read, f32, Intersections) {
    match v {
        Some(v) => (&s.refined[v].read, s.refined[v].hull_iou, s.refined[v].intersections),
        None => (&s.global_read, s.global_hull_iou, s.global_intersections),
    }
}

/// The tables: read-back rate, character accuracy, hull IoU and its worst
/// change, crossings left, local time.
pub fn ablation_markdown(rows: &[AblationRow], command: &str) -> String {
    let mut md = String::new();
    let n = rows.first().map_or(0, |r| r.seeds.len());
    let _ = writeln!(
        md,
        "# Local-level ablation\n\nMade by `{command}`: per word, {n} seeds, one global candidate each, refined \
         with every term and without each in turn. Reader: PP-OCRv6 for Latin, Chinese and Japanese, tesseract for \
         Korean and Arabic."
    );
    let mean = |r: &AblationRow, f: &dyn Fn(&SeedResult) -> f32| {
        r.seeds.iter().map(f).sum::<f32>() / r.seeds.len().max(1) as f32
    };
    table(&mut md, &format!("Read back exactly (of {n} seeds)"), true, rows, |r, v| {
        format!("{}/{n}", r.seeds.iter().filter(|s| pick(s, v).0.exact).count())
    });
    table(&mut md, "Mean character accuracy", true, rows, |r, v| {
        format!("{:.2}", mean(r, &|s| pick(s, v).0.char_accuracy))
    });
    table(&mut md, "Hull IoU: mean, and the worst change from the global result", false, rows, |r, v| {
        let m = mean(r, &|s| pick(s, v).1);
        match v {
            None => format!("{m:.3}"),
            Some(_) => {
                let worst = r.seeds.iter().map(|s| pick(s, v).1 - s.global_hull_iou).fold(f32::INFINITY, f32::min);
                format!("{m:.3} ({worst:+.3})")
            }
        }
    });
    table(&mut md, "Self-intersections + glyph crossings left (sum over seeds)", false, rows, |r, v| {
        let (a, b) = r
            .seeds
            .iter()
            .map(|s| pick(s, v).2)
            .fold((0, 0), |(a, b), i| (a + i.self_intersections, b + i.glyph_crossings));
        format!("{a} + {b}")
    });
    table(&mut md, "Median local time per refinement, seconds (two at a time, one core each)", false, rows, |r, v| {
        let Some(v) = v else { return String::new() };
        let mut t: Vec<f64> = r.seeds.iter().map(|s| s.refined[v].local_ms).collect();
        t.sort_by(f64::total_cmp);
        format!("{:.1}", t.get(t.len() / 2).copied().unwrap_or(0.0) / 1e3)
    });
    md
}
