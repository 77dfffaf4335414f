//! Evaluation: how recognizable the object is and how legible the word,
//! with numbers, over a suite of words (see `mst eval`).
//!
//! Every entry is run through the whole pipeline (global, cull, local) and
//! three results are scored: the *baseline* (the undeformed word scaled
//! into the mask: perfectly legible, not shaped), the best global candidate
//! and the best final (refined) one. Recognizability is hull and pixel IoU
//! with the mask; legibility is what two independent recognizers read and
//! how far the recognizer's features of each glyph moved from the
//! undeformed glyph.

mod ablation;
mod arrangement;
mod readers;
mod report;
mod sheet;
mod suite;

pub use ablation::{AblationRow, SeedResult, VARIANTS, VariantResult, ablate, ablation_markdown};
pub use arrangement::{balance, max_lean, max_tilt, min_gap, outside, spread};
pub use readers::{Read, Readers, SCALES, ScaledRead, Tesseract, char_accuracy, cosine_distance, normalise};
pub use report::{LanguageSummary, Summary, markdown, summarise};
pub use sheet::{finals_sheet, language_sheet};
pub use suite::{Entry, Language, SuiteError, default_suite, engine_words, load_suite, with_masks_from};

use crate::candidate::Candidate;
use crate::global::{self, GlobalSettings, LayoutSettings};
use crate::input::ValidInput;
use crate::legibility::line_image;
use crate::local::LocalSettings;
use crate::mask::Mask;
use crate::pipeline::{self, StageTimes};
use crate::render::Raster;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How hard each entry is worked.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvalSettings {
    pub candidates: u32,
    pub top: u32,
    pub seed: u64,
    pub global: GlobalSettings,
    pub local: LocalSettings,
}

impl EvalSettings {
    /// What a job gets by default: 32 candidates, the best 4 refined.
    pub fn full() -> EvalSettings {
        EvalSettings {
            candidates: 32,
            top: 4,
            seed: 0,
            global: GlobalSettings::default(),
            local: LocalSettings::default(),
        }
    }

    /// For CI: 8 candidates of 300 iterations, the best 2 refined for 150.
    pub fn quick() -> EvalSettings {
        let mut s = EvalSettings::full();
        s.candidates = 8;
        s.top = 2;
        s.global.iterations = 300;
        s.local.iterations = 150;
        s.local.check_every = 50;
        s
    }
}

/// One result's scores.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    pub hull_iou: f32,
    pub pixel_iou: f32,
    /// None where PP-OCR does not read the script (Korean, Arabic).
    pub ppocr: Option<Read>,
    pub tesseract: Read,
    /// Tesseract's reads of the same line at each of [`SCALES`] (empty in
    /// reports made before they were taken).
    #[serde(default)]
    pub tesseract_scaled: ScaledRead,
    /// Mean cosine distance of each glyph's recognizer features to the
    /// undeformed glyph's (0 for the baseline itself).
    pub feature_distance: f32,
}

/// How the glyphs are arranged (see [`arrangement`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Arrangement {
    /// Spread of the glyphs' centres over the K global candidates (share of the canvas).
    pub spread: f32,
    /// The final result's smallest gap between neighbours, pixels at 256²
    /// (None for a single glyph).
    pub final_min_gap: Option<f32>,
    /// The final result's largest turn of a glyph from upright, degrees.
    pub final_max_tilt: f32,
    /// The final result's largest lean of a glyph's strokes, degrees.
    #[serde(default)]
    pub final_max_lean: f32,
    /// Mean hull IoU change the local level made, over the refined candidates
    /// (each against the same candidate before refinement).
    pub local_gain: f32,
    /// The final result's legibility as the pipeline ranks it (None where
    /// its recognizer does not read the script).
    #[serde(default)]
    pub final_legibility: Option<f32>,
    /// The final result's smallest glyph, its linear scale over the word's
    /// geometric mean, and its largest change of a glyph's aspect, as a factor
    /// (see [`arrangement::balance`]).
    #[serde(default)]
    pub final_smallest: f32,
    #[serde(default)]
    pub final_aspect: f32,
    /// The final result's crossings: edges of one glyph through each other
    /// and of two glyphs through each other (a word piled on itself).
    #[serde(default)]
    pub final_crossings: u32,
    /// The share of the final's ink outside its canvas (see [`arrangement::outside`]).
    #[serde(default)]
    pub final_outside: f32,
}

/// Wall time per stage, milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EntryTimes {
    pub global_ms: f64,
    pub cull_ms: f64,
    pub local_ms: f64,
    pub read_ms: f64,
    pub total_ms: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EntryResult {
    pub entry: Entry,
    pub font: String,
    pub baseline: Scores,
    pub global: Scores,
    pub refined: Scores,
    /// Seeds of the best global and the best refined candidate.
    pub global_seed: u64,
    pub refined_seed: u64,
    pub times: EntryTimes,
    #[serde(default)]
    pub arrangement: Arrangement,
    /// How a mask in several pieces was used (the final result's; absent for one
    /// piece with nothing dropped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pieces: Option<crate::candidate::PiecesReport>,
    #[serde(skip)]
    pub results: Option<Box<Results>>,
}

/// The scored results themselves, and the mask, for contact sheets.
#[derive(Clone, Debug)]
pub struct Results {
    pub mask: Mask,
    pub baseline: Candidate,
    pub global: Candidate,
    pub refined: Candidate,
    /// The text lines the readers saw: baseline, global, refined.
    pub lines: [image::GrayImage; 3],
}

/// Why an entry could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("{word}: {reason}")]
    Entry { word: String, reason: String },
    #[error("{0}")]
    Readers(String),
}

/// Runs one entry through the pipeline and scores its three results.
pub fn evaluate(entry: &Entry, s: &EvalSettings, readers: &mut Readers) -> Result<EntryResult, EvalError> {
    let fail = |reason: String| EvalError::Entry { word: entry.word.clone(), reason };
    let started = Instant::now();
    let input = entry.input().validate(s.global.resolution).map_err(|e| fail(e.to_string()))?;
    let fine_mask = input.mask_at(s.local.resolution).map_err(|e| fail(e.to_string()))?;
    let ValidInput { word, mask, .. } = input;

    let baseline = undeformed(&word, &mask, &s.global);
    let (ranked, StageTimes { global_ms, cull_ms, .. }) =
        pipeline::global_ranked(&word, &mask, &s.global, s.seed, s.candidates, &|_| {});
    let top = &ranked[..(s.top as usize).clamp(1, ranked.len())];
    let (refined, local_ms) =
        pipeline::refine_each(&word, &mask, &fine_mask, top, &s.local, &|_| {}).map_err(|e| fail(e.to_string()))?;
    let local_gain = refined
        .iter()
        .map(|r| {
            r.report.hull_iou - top.iter().find(|g| g.seed == r.seed).map_or(r.report.hull_iou, |g| g.report.hull_iou)
        })
        .sum::<f32>()
        / refined.len().max(1) as f32;
    let spread = spread(&ranked);
    let best_refined = refined.into_iter().next().expect("at least one refined");
    let em: Vec<_> = word.glyphs.iter().map(|g| &g.outline).collect();
    let (final_smallest, final_aspect) = balance(&best_refined, &em);
    let arrangement = Arrangement {
        final_smallest,
        final_aspect,
        spread,
        final_min_gap: min_gap(&best_refined),
        final_max_tilt: max_tilt(&best_refined),
        final_max_lean: max_lean(&best_refined),
        final_outside: outside(&best_refined),
        local_gain,
        final_legibility: best_refined.report.legibility,
        // Counted by the local level on the kept outlines, as the ranking saw them.
        final_crossings: best_refined.report.local.as_ref().map_or_else(
            || crate::geom::intersections::count(&best_refined.outlines().cloned().collect::<Vec<_>>()).total(),
            |l| l.intersections_after.total(),
        ),
    };
    let best_global = ranked[0].clone();

    let t_read = Instant::now();
    let undeformed_glyphs: Vec<_> = baseline.outlines().collect();
    let mut lines = Vec::new();
    let mut score = |c: &Candidate| -> Result<Scores, EvalError> {
        let glyphs: Vec<_> = c.outlines().collect();
        let line = line_image(&glyphs, word.rtl);
        let (ppocr, tesseract, tesseract_scaled) =
            readers.read_scaled(&line, entry.language, &word.word).map_err(&fail)?;
        lines.push(line);
        let feature_distance =
            readers.feature_distance(&glyphs, &undeformed_glyphs).map_err(|e| EvalError::Readers(e.to_string()))?;
        Ok(Scores {
            feature_distance: feature_distance.max(0.0),
            hull_iou: crate::metric::hull_iou(c, &mask),
            pixel_iou: pixel_iou(c, &mask),
            ppocr,
            tesseract,
            tesseract_scaled,
        })
    };
    let (b, g, r) = (score(&baseline)?, score(&best_global)?, score(&best_refined)?);
    let read_ms = t_read.elapsed().as_secs_f64() * 1e3;
    let lines: [image::GrayImage; 3] = lines.try_into().expect("three results scored");
    Ok(EntryResult {
        entry: entry.clone(),
        font: word.font.name.clone(),
        baseline: b,
        global: g,
        refined: r,
        global_seed: best_global.seed,
        refined_seed: best_refined.seed,
        arrangement,
        pieces: best_refined.report.pieces,
        times: EntryTimes { global_ms, cull_ms, local_ms, read_ms, total_ms: started.elapsed().as_secs_f64() * 1e3 },
        results: Some(Box::new(Results { mask, baseline, global: best_global, refined: best_refined, lines })),
    })
}

/// The word laid out as the global level starts it, but neither stretched
/// nor jittered nor optimised: the undeformed word scaled into the mask,
/// on the row whose hull fits best.
pub fn undeformed(word: &crate::text::ShapedWord, mask: &Mask, s: &GlobalSettings) -> Candidate {
    let plain = GlobalSettings {
        iterations: 0,
        resolution: mask.size,
        layout: LayoutSettings {
            max_stretch: 1.0,
            jitter_along: 0.0,
            jitter_across: 0.0,
            jitter_scale: 0.0,
            ..s.layout
        },
        lattice_noise: 0.0,
        // Where the layout puts it, so the reference does not move with the placement's search.
        placement: global::PlacementLimits { evaluations: Some(0), ..s.placement },
        ..s.clone()
    };
    let mut c =
        global::run(word, mask, &plain, 0, &mut |_| std::ops::ControlFlow::Continue(())).expect("not cancelled");
    c.report.hull_iou = crate::metric::hull_iou(&c, mask);
    c
}

/// Plain pixel IoU of `c` rendered on the mask's canvas.
fn pixel_iou(c: &Candidate, mask: &Mask) -> f32 {
    let outlines: Vec<_> = c.outlines().cloned().collect();
    let mut raster = Raster::new(mask.size, outlines.len());
    raster.draw(&outlines);
    crate::metric::pixel_iou(raster.coverage(), &mask.data)
}
