//! Averages per language and the Markdown report.

use super::{EntryResult, EvalSettings, Language, Read, Scores};
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// Means of one result kind (baseline, global, refined) over entries.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageSummary {
    pub hull_iou: f32,
    pub pixel_iou: f32,
    /// Share of words read exactly; None where PP-OCR reads none of them.
    pub ppocr_exact: Option<f32>,
    pub ppocr_char_accuracy: Option<f32>,
    pub tesseract_exact: f32,
    pub tesseract_char_accuracy: f32,
    /// Mean over entries of tesseract's character accuracy at each of
    /// [`super::SCALES`].
    #[serde(default)]
    pub tesseract_scaled_char_accuracy: f32,
    pub feature_distance: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LanguageSummary {
    /// None: every entry.
    pub language: Option<Language>,
    pub entries: usize,
    pub baseline: StageSummary,
    pub global: StageSummary,
    pub refined: StageSummary,
    pub seconds_per_entry: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub languages: Vec<LanguageSummary>,
    pub all: LanguageSummary,
}

fn mean(v: impl Iterator<Item = f32>) -> Option<f32> {
    let (s, n) = v.fold((0.0, 0), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f32)
}

fn stage(rs: &[&EntryResult], pick: impl Fn(&EntryResult) -> &Scores) -> StageSummary {
    let m = |f: &dyn Fn(&Scores) -> f32| mean(rs.iter().map(|r| f(pick(r)))).unwrap_or(0.0);
    let pp = |f: &dyn Fn(&Read) -> f32| mean(rs.iter().filter_map(|r| pick(r).ppocr.as_ref().map(f)));
    StageSummary {
        hull_iou: m(&|s| s.hull_iou),
        pixel_iou: m(&|s| s.pixel_iou),
        ppocr_exact: pp(&|r| r.exact as u8 as f32),
        ppocr_char_accuracy: pp(&|r| r.char_accuracy),
        tesseract_exact: m(&|s| s.tesseract.exact as u8 as f32),
        tesseract_char_accuracy: m(&|s| s.tesseract.char_accuracy),
        tesseract_scaled_char_accuracy: m(&|s| s.tesseract_scaled.char_accuracy),
        feature_distance: m(&|s| s.feature_distance),
    }
}

fn language(rs: &[&EntryResult], language: Option<Language>) -> LanguageSummary {
    LanguageSummary {
        language,
        entries: rs.len(),
        baseline: stage(rs, |r| &r.baseline),
        global: stage(rs, |r| &r.global),
        refined: stage(rs, |r| &r.refined),
        seconds_per_entry: rs.iter().map(|r| r.times.total_ms).sum::<f64>() / rs.len().max(1) as f64 / 1e3,
    }
}

pub fn summarise(results: &[EntryResult]) -> Summary {
    let languages = Language::ALL
        .iter()
        .filter_map(|&l| {
            let rs: Vec<&EntryResult> = results.iter().filter(|r| r.entry.language == l).collect();
            (!rs.is_empty()).then(|| language(&rs, Some(l)))
        })
        .collect();
    let all: Vec<&EntryResult> = results.iter().collect();
    Summary { languages, all: language(&all, None) }
}

fn opt(v: Option<f32>) -> String {
    v.map_or("—".into(), |v| format!("{v:.2}"))
}

fn read_cell(r: &Read) -> String {
    let text = if r.text.is_empty() { "∅".to_owned() } else { r.text.replace('|', "\\|").replace('`', "'") };
    format!("{text} {} {:.2}", if r.exact { "✓" } else { "✗" }, r.char_accuracy)
}

/// The report: how it was made, means per language, every entry, the cost.
pub fn markdown(results: &[EntryResult], s: &EvalSettings, command: &str, readers: &str) -> String {
    let sum = summarise(results);
    let mut md = String::new();
    let _ = writeln!(md, "# Evaluation report\n");
    let _ = writeln!(md, "Made by `{command}`.\n");
    let _ = writeln!(
        md,
        "Settings: {} global candidates × {} iterations at {}², the best {} refined for {} iterations at {}² \
         (OCR term every {} iterations), first seed {}. Readers: {readers}. {} entries, {:.1} s per entry, of \
         which {:.1} s reading the results back.\n",
        s.candidates,
        s.global.iterations,
        s.global.resolution,
        s.top,
        s.local.iterations,
        s.local.resolution,
        s.local.ocr_every,
        s.seed,
        results.len(),
        sum.all.seconds_per_entry,
        results.iter().map(|r| r.times.read_ms).sum::<f64>() / results.len().max(1) as f64 / 1e3
    );
    let sizes = {
        let each: Vec<String> = super::SCALES.iter().map(|s| s.to_string()).collect();
        let (last, rest) = each.split_last().expect("scales");
        format!("{} and {last}", rest.join(", "))
    };
    let _ = writeln!(
        md,
        "Each entry scores three results: **baseline**, the undeformed word scaled into the mask (legible, not \
         shaped); **global**, the best global candidate by the ranking the service uses (`cull::score`: hull IoU, less \
         the shortfall of the word's PP-OCR likelihood below 0.9 where PP-OCR reads the script, less the log of \
         the most stretched glyph's excess over 2× its font proportions); **final**, the \
         best refined candidate by the same ranking. \
         *read* is the share of words read exactly (after removing spaces and case), *char* is 1 − edit distance / \
         length; PP-OCRv6 does not read Korean or Arabic (—). *feature dist* is the mean cosine distance of each \
         glyph's PP-OCR encoder features to the undeformed glyph's. *×5* is tesseract's character accuracy \
         averaged over the line read at {sizes} times its size: one read flips between crops a pixel apart, the \
         mean over sizes is steadier.\n"
    );
    let _ = writeln!(md, "## Means per language\n");
    let _ = writeln!(
        md,
        "| language | result | hull IoU | pixel IoU | PP-OCR read | PP-OCR char | tesseract read | tesseract char | tesseract char ×5 | feature dist |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for l in sum.languages.iter().chain([&sum.all]) {
        let name = l.language.map_or("**all**", Language::name);
        for (kind, st) in [("baseline", &l.baseline), ("global", &l.global), ("final", &l.refined)] {
            let _ = writeln!(
                md,
                "| {name} | {kind} | {:.3} | {:.3} | {} | {} | {:.2} | {:.2} | {:.2} | {:.3} |",
                st.hull_iou,
                st.pixel_iou,
                opt(st.ppocr_exact),
                opt(st.ppocr_char_accuracy),
                st.tesseract_exact,
                st.tesseract_char_accuracy,
                st.tesseract_scaled_char_accuracy,
                st.feature_distance
            );
        }
    }
    let _ = writeln!(md, "\n## Entries\n");
    let _ = writeln!(md, "What each reader read, ✓ when exact, and its character accuracy.\n");
    let _ = writeln!(
        md,
        "| language | word | concept | font | result | hull IoU | pixel IoU | PP-OCR | tesseract | tesseract ×5 | feature dist |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        for (kind, sc) in [("baseline", &r.baseline), ("global", &r.global), ("final", &r.refined)] {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {kind} | {:.3} | {:.3} | {} | {} | {:.2} | {:.3} |",
                r.entry.language.name(),
                r.entry.word,
                r.entry.concept,
                r.font,
                sc.hull_iou,
                sc.pixel_iou,
                sc.ppocr.as_ref().map_or("—".into(), read_cell),
                read_cell(&sc.tesseract),
                sc.tesseract_scaled.char_accuracy,
                sc.feature_distance
            );
        }
    }
    let _ = writeln!(md, "\n## Arrangement\n");
    let _ = writeln!(
        md,
        "*spread*: how far each glyph's centre moves between the K global candidates (RMS, share of the canvas): \
         near 0 when all candidates are the same picture. *local gain*: the hull IoU the local level added, mean \
         over the refined candidates. *gap*: the final result's smallest gap between neighbouring glyphs, pixels \
         at 256² (0: their ink touches). *tilt*: its largest turn of a glyph from upright, degrees. \
         *lean*: its largest slant of a glyph's verticals or horizontals from the page's axes, degrees (a shear \
         leans one of them; the ranking loses score beyond 15°). \
         *legibility*: the per-character likelihood of the word under PP-OCR that the ranking uses. \
         *smallest*: the final's smallest glyph, its linear scale over the word's geometric mean (1: all alike). \
         *aspect*: the largest factor by which a final glyph grew wider or narrower for its height than the \
         font's. *crossings*: the final's edges that cross, in one glyph or between two. *off canvas*: the share of \
         the final's ink outside the canvas (cut from the picture).\n"
    );
    let _ = writeln!(
        md,
        "| language | word | spread | local gain | gap px | tilt ° | lean ° | legibility | smallest | aspect | crossings | off canvas |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        let a = &r.arrangement;
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:+.3} | {} | {:.0} | {:.0} | {} | {:.2} | {:.2} | {} | {:.1}% |",
            r.entry.language.name(),
            r.entry.word,
            a.spread,
            a.local_gain,
            a.final_min_gap.map_or("—".into(), |g| format!("{g:.1}")),
            a.final_max_tilt,
            a.final_max_lean,
            opt(a.final_legibility),
            a.final_smallest,
            a.final_aspect,
            a.final_crossings,
            a.final_outside * 100.0
        );
    }
    let n = results.len().max(1) as f32;
    let gaps: Vec<f32> = results.iter().filter_map(|r| r.arrangement.final_min_gap).collect();
    let _ = writeln!(
        md,
        "\nMeans: spread {:.3}, local gain {:+.3}, gap {:.1} px ({} of {} finals with neighbours under 2 px), tilt \
         {:.0}° ({} over 30°), lean {:.0}° ({} over 30°), smallest glyph {:.2} ({} under 0.7), aspect {:.2} ({} over 1.5, {} over 2), {} finals with crossings, {} with more than 1% of their ink off the canvas.",
        results.iter().map(|r| r.arrangement.spread).sum::<f32>() / n,
        results.iter().map(|r| r.arrangement.local_gain).sum::<f32>() / n,
        gaps.iter().sum::<f32>() / gaps.len().max(1) as f32,
        gaps.iter().filter(|&&g| g < 2.0).count(),
        gaps.len(),
        results.iter().map(|r| r.arrangement.final_max_tilt).sum::<f32>() / n,
        results.iter().filter(|r| r.arrangement.final_max_tilt > 30.0).count(),
        results.iter().map(|r| r.arrangement.final_max_lean).sum::<f32>() / n,
        results.iter().filter(|r| r.arrangement.final_max_lean > 30.0).count(),
        results.iter().map(|r| r.arrangement.final_smallest).sum::<f32>() / n,
        results.iter().filter(|r| r.arrangement.final_smallest < 0.7).count(),
        results.iter().map(|r| r.arrangement.final_aspect).sum::<f32>() / n,
        results.iter().filter(|r| r.arrangement.final_aspect > 1.5).count(),
        results.iter().filter(|r| r.arrangement.final_aspect > crate::cull::WIDEST_FREE).count(),
        results.iter().filter(|r| r.arrangement.final_crossings > 0).count(),
        results.iter().filter(|r| r.arrangement.final_outside > 0.01).count(),
    );
    pieces_section(&mut md, results);
    let _ = writeln!(md, "\n## Cost\n");
    let _ = writeln!(md, "Wall time per stage (the machine's cores shared by the candidates).\n");
    let _ = writeln!(md, "| language | word | global s | cull ms | local s | reading s | total s |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for r in results {
        let t = &r.times;
        let _ = writeln!(
            md,
            "| {} | {} | {:.1} | {:.0} | {:.1} | {:.1} | {:.1} |",
            r.entry.language.name(),
            r.entry.word,
            t.global_ms / 1e3,
            t.cull_ms,
            t.local_ms / 1e3,
            t.read_ms / 1e3,
            t.total_ms / 1e3
        );
    }
    md
}

/// The entries whose mask is in several pieces or lost specks (none in the
/// built-in suites: then no section, and the report reads as it always did).
fn pieces_section(md: &mut String, results: &[EntryResult]) {
    let with: Vec<_> = results.iter().filter_map(|r| r.pieces.map(|p| (r, p))).collect();
    if with.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Pieces\n");
    let _ = writeln!(
        md,
        "Masks in several pieces: the word is laid across the pieces in reading order. *used*: pieces that hold \
         glyphs; *left out*: the smallest, when there are more pieces than glyphs, and any under half the mean \
         area per glyph; *specks*: pieces under {}% of the \
         object's ink, dropped. Every other entry's mask is one piece.\n",
        crate::mask::PIECE_SHARE * 100.0
    );
    let _ = writeln!(md, "| language | word | concept | used | left out | specks |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for (r, p) in with {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            r.entry.language.name(),
            r.entry.word,
            r.entry.concept,
            p.used,
            p.left_out,
            p.dropped_specks
        );
    }
}
