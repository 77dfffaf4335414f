//! End-to-end checks of the local level on small synthetic words (fast).

use super::*;
use crate::candidate::{Candidate, CandidateReport, OcrStatus, PlacedGlyph};
use crate::geom::{Contour, Intersections, Outline, Vec2, intersections};
use crate::text::{FontRequest, shape_word};

/// Two 24-pixel squares overlapping by 3 pixels, on a 64-pixel canvas, and
/// a mask a little larger than both.
fn overlapping_pair() -> (Candidate, Mask) {
    let c = square_pair([(8.0, 20.0), (29.0, 21.3)], 24.0);
    (c, mask_of(|x, y| (4..60).contains(&x) && (16..48).contains(&y)))
}

/// Glyphs "a" and "b" as squares of side `side` at the given corners, on a
/// 64-pixel canvas.
fn square_pair(corners: [(f32, f32); 2], side: f32) -> Candidate {
    let glyphs = ["a", "b"]
        .iter()
        .zip(corners)
        .map(|(t, (x, y))| PlacedGlyph { text: (*t).into(), outline: Outline::square(x, y, side) })
        .collect();
    Candidate { seed: 0, canvas: 64, glyphs, report: CandidateReport::default() }
}

/// A 64² mask of the pixels where `inside` holds, loaded as a user's PNG is.
fn mask_of(inside: impl Fn(u32, u32) -> bool) -> Mask {
    crate::testing::mask_where(64, 64, 64, inside)
}

fn word() -> ShapedWord {
    shape_word("ab", None, &FontRequest::Default).unwrap()
}

fn quick() -> LocalSettings {
    LocalSettings { iterations: 150, resolution: 128, ..LocalSettings::default() }
}

#[test]
fn refinement_separates_crossing_glyphs() {
    let (c, mask) = overlapping_pair();
    let before = intersections::count(&c.outlines().cloned().collect::<Vec<_>>());
    assert!(before.glyph_crossings > 0, "the test starts with crossing glyphs");
    // Collision and ARAP alone: the OCR term (on wherever $MST_MODELS finds
    // the models) would read two squares as letters.
    // Unplaced: the placement after refining scales the word as one.
    let s = LocalSettings { ocr: false, place_evaluations: 0, ..quick() };
    let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
    let rep = r.report.local.as_ref().unwrap();
    assert_eq!(rep.intersections_before, before);
    assert_eq!(rep.intersections_after, Intersections::default(), "{rep:?}");
    assert_eq!(r.canvas, 64, "results stay in the candidate's frame");
    // The squares kept their size (ARAP) while moving apart.
    for g in &r.glyphs {
        let a = g.outline.area();
        assert!((a - 576.0).abs() < 0.15 * 576.0, "area {a}");
    }
    assert!(rep.faces > 0 && rep.samples > 0);
    assert_eq!((rep.ocr, rep.weights.ocr), (OcrStatus::Off, 0.0));
    assert!(rep.losses.len() > 10);
}

/// Without models on the search path the report says the OCR term did not
/// run, and why, and weighs it 0.
#[test]
fn missing_ocr_models_are_reported() {
    if load_ocr().0.is_some() {
        return;
    }
    let (c, mask) = overlapping_pair();
    let s = LocalSettings { iterations: 20, ..quick() };
    let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
    let rep = r.report.local.as_ref().unwrap();
    assert_eq!(rep.ocr, OcrStatus::Unavailable);
    assert!(rep.ocr_note.contains("deploy/models.sh"), "{}", rep.ocr_note);
    assert_eq!(rep.weights.ocr, 0.0);
}

/// The line read term asked for where no installed recognizer reads the
/// word (PP-OCR has no Hangul) is off, weighs 0, and the report says why.
#[test]
fn a_line_read_that_cannot_run_is_reported() {
    let (c, mask) = overlapping_pair();
    let korean = shape_word("고래", None, &FontRequest::Default).unwrap();
    let mut s = LocalSettings { iterations: 10, ..quick() };
    s.weights.line = 8.0;
    let r = refine(&korean, &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
    let rep = r.report.local.as_ref().unwrap();
    assert_eq!(rep.weights.line, 0.0);
    assert!(rep.ocr_note.contains("line read off"), "{}", rep.ocr_note);
}

#[test]
fn folds_from_the_global_level_are_cut_before_refining() {
    // The first square's top-right corner overshoots into a small loop (a
    // swallowtail, as a squeezed lattice leaves them): a self-intersection
    // the gradients cannot undo.
    let (mut c, mask) = overlapping_pair();
    let pts = [(8.0, 20.0), (30.0, 20.0), (28.0, 18.0), (28.0, 44.0), (8.0, 44.0)];
    let pts: Vec<Vec2> = pts.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    c.glyphs[0].outline = Outline { contours: vec![Contour::from_polygon(&pts)] };
    c.glyphs[1].outline = Outline::square(34.0, 21.3, 24.0);
    let before = intersections::count(&c.outlines().cloned().collect::<Vec<_>>());
    assert!(before.self_intersections > 0, "{before:?}");
    let r = refine(&word(), &mask, &c, &quick(), 0, &mut |_| ControlFlow::Continue(())).unwrap();
    let rep = r.report.local.as_ref().unwrap();
    assert_eq!(rep.loops_cut, 1);
    assert_eq!(rep.intersections_after, Intersections::default(), "{rep:?}");
}

#[test]
fn without_collision_the_crossing_stays() {
    let (c, mask) = overlapping_pair();
    let s = LocalSettings { collision: false, ocr: false, ..quick() };
    let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
    let rep = r.report.local.unwrap();
    assert_eq!(rep.ocr, OcrStatus::Off);
    assert_eq!(rep.weights.collision, 0.0);
    assert!(rep.intersections_after.glyph_crossings > 0, "fill alone does not care: {rep:?}");
}

#[test]
fn sds_without_models_is_a_clear_error() {
    let (c, mask) = overlapping_pair();
    let s = LocalSettings { guidance: GuidanceKind::Sds, ..quick() };
    let e = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap_err();
    assert!(matches!(e, RefineError::SdsUnavailable { .. }));
    assert!(e.to_string().starts_with("sds guidance needs diffusion models in $MST_MODELS"), "{e}");
}

#[test]
fn cancel_stops_the_run() {
    let (c, mask) = overlapping_pair();
    let e = refine(&word(), &mask, &c, &quick(), 0, &mut |p| {
        if p.iteration >= 3 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    })
    .unwrap_err();
    assert_eq!(e, RefineError::Cancelled);
}

#[test]
fn settings_round_trip_and_per_script_weights() {
    let s: LocalSettings = serde_json::from_str(r#"{"weights":{"arap":2.0},"collision":false}"#).unwrap();
    assert_eq!(s.weights.arap, 2.0);
    assert_eq!(s.weights.collision, 1.0);
    assert!(!s.collision && s.iterations == 500 && s.resolution == 512);
    assert_eq!(ocr_weight(Script::Chinese), 0.2);
    assert_eq!(ocr_weight(Script::Korean), 0.2);
    assert_eq!(ocr_weight(Script::Latin), 0.4);
    assert_eq!(s.step_norm, None, "resolved by script");
    let w: LocalSettings = serde_json::from_str(r#"{"step_norm":"point"}"#).unwrap();
    assert_eq!(w.step_norm, Some(StepNorm::Point));
    assert_eq!(step_norm_for(Script::Latin), StepNorm::Word);
    assert_eq!(step_norm_for(Script::Japanese), StepNorm::Word);
    assert_eq!(step_norm_for(Script::Korean), StepNorm::Point);
    assert_eq!(step_norm_for(Script::Arabic), StepNorm::Point);
    for script in [Script::Latin, Script::Chinese, Script::Japanese, Script::Korean] {
        assert_eq!((reach_weight(script), hull_guided_for(script)), (8.0, true), "{script:?}");
    }
    assert_eq!((reach_weight(Script::Arabic), hull_guided_for(Script::Arabic)), (0.0, false));
    assert_eq!(
        (tone_weight(Script::Korean), tone_weight(Script::Latin), tone_weight(Script::Arabic)),
        (30.0, 0.0, 0.0)
    );
    assert_eq!((s.hull_guided, s.weights.tone, s.weights.reach), (None, None, None), "resolved by script");
}

/// Total absolute turn along each contour, radians: 2π for a convex
/// outline, more for every wobble.
fn turning(o: &Outline) -> f32 {
    o.contours
        .iter()
        .map(|c| {
            let p = c.sample(4);
            let n = p.len();
            (0..n)
                .map(|i| {
                    let (a, b) = (p[(i + 1) % n] - p[i], p[(i + 2) % n] - p[(i + 1) % n]);
                    if a.length() < 1e-6 || b.length() < 1e-6 { 0.0 } else { a.perp_dot(b).atan2(a.dot(b)).abs() }
                })
                .sum::<f32>()
        })
        .sum()
}

/// The total turn along the edges at the start and after the fill alone
/// refines the overlapping pair (no reach: it would pull the edges towards the
/// mask as well) with steps normalised by `norm` and smoothed `passes` times.
fn turn_after_the_fill(norm: StepNorm, passes: u32) -> (f32, f32) {
    let (c, mask) = overlapping_pair();
    let weights = LocalWeights { reach: Some(0.0), ..LocalWeights::default() };
    let s = LocalSettings {
        step_norm: Some(norm),
        step_smooth_passes: passes,
        weights,
        ocr: false,
        check_every: 0,
        ..quick()
    };
    let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
    (c.outlines().map(turning).sum(), r.outlines().map(turning).sum())
}

/// Adam's per-point moment moves a point with a small, noisy gradient as far
/// as one the guidance pulls, and the edges turn ragged; the word's shared
/// moment moves points by their gradients. (Raw steps: smoothed after Adam,
/// the per-point steps turn less than the word's, 14.13 against 14.21.)
#[test]
fn word_normalised_steps_keep_edges_smoother() {
    let ((start, point), (_, word)) = (turn_after_the_fill(StepNorm::Point, 0), turn_after_the_fill(StepNorm::Word, 0));
    println!("turn along the edges: start {start:.2}, per point {point:.2}, per word {word:.2}");
    assert!(word < point, "turn along the edges: per point {point:.2}, per word {word:.2} (start {start:.2})");
}

/// Per point, Adam's step is ragged even where the gradient was smoothed;
/// smoothing the step itself along each contour (the default's 16 passes)
/// keeps the edges straighter.
#[test]
fn smoothed_steps_keep_per_point_edges_smoother() {
    let ((start, raw), (_, smoothed)) =
        (turn_after_the_fill(StepNorm::Point, 0), turn_after_the_fill(StepNorm::Point, 16));
    println!("turn along the edges: start {start:.2}, raw steps {raw:.2}, smoothed steps {smoothed:.2}");
    assert!(smoothed < raw, "turn along the edges: raw {raw:.2}, smoothed {smoothed:.2} (start {start:.2})");
}

#[test]
fn ocr_term_runs_and_pulls_back_towards_the_reference() {
    let Some(dir) = crate::testing::models() else { return };
    let model = crate::models::OcrModel::pooled(&dir).expect("installed models load");
    let (c, mask) = overlapping_pair();
    let s = LocalSettings { iterations: 30, ocr_every: 5, ..quick() };
    let mut p = Problem::new(&word(), &mask, &c, &s, Some(Box::new(OcrCrops::new(model)))).unwrap();
    for it in 0..s.iterations {
        p.step(it);
    }
    let r = p.finish();
    let rep = r.report.local.unwrap();
    assert_eq!(rep.ocr, OcrStatus::On);
    assert_eq!(rep.weights.ocr, 0.4, "Latin weight");
    // At the start the glyphs are their own reference; moving them costs.
    assert!(rep.losses[0].ocr < 1e-8, "{}", rep.losses[0].ocr);
    assert!(rep.losses.iter().any(|l| l.ocr > 0.0), "{:?}", rep.losses);
    assert!(rep.timings.ocr_ms > 0.0);
}

/// The refinement keeps its best crossing-free checkpoint by the ranking key,
/// the start (iteration 0) among them: hull IoU less the word's legibility
/// shortfall, so a state that fits better but reads worse loses.
#[test]
fn the_kept_checkpoint_ranks_highest() {
    let (c, mask) = overlapping_pair();
    // Unplaced, so the result is the kept state itself (placed, it is that state moved).
    let s = LocalSettings { check_every: 30, place_evaluations: 0, ..quick() };
    let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
    let rep = r.report.local.as_ref().unwrap();
    let its: Vec<u32> = rep.checkpoints.iter().map(|c| c.iteration).collect();
    assert_eq!(its, vec![0, 30, 60, 90, 120, 150], "the start and every 30 iterations");
    let rank = super::problem::rank;
    let kept = rep.checkpoints.iter().find(|c| c.iteration == rep.kept_iteration).expect("the kept one was checked");
    for cp in &rep.checkpoints {
        assert!(rank(cp) <= rank(kept), "{cp:?} ranks above the kept {kept:?}");
    }
    assert_eq!(rep.hull_iou_after, kept.hull_iou, "the result is the kept checkpoint");
}

/// With the font's glyphs in the reference, a deformed word costs from the
/// start, and a small step down the term's gradient lowers that cost: the
/// term leads the glyphs back towards the font's forms (with share 0 the
/// start is its own reference and costs nothing).
#[test]
fn a_font_reference_leads_deformed_glyphs_towards_the_font() {
    let Some(dir) = crate::testing::models() else { return };
    let w = word();
    // The font's glyphs, 24 px tall and sheared, side by side.
    let sheared: Vec<Outline> = w
        .glyphs
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let b = g.outline.bbox();
            let k = 24.0 / b.size().y;
            g.outline.map(|p| {
                let q = (p - b.min) * k;
                Vec2::new(8.0 + 28.0 * i as f32 + q.x + 0.5 * (24.0 - q.y), 20.0 + q.y)
            })
        })
        .collect();
    let zero = || sheared.iter().map(|o| vec![[Vec2::ZERO; 4]; o.segment_count()]).collect::<Vec<_>>();
    let crops = || OcrCrops::new(crate::models::OcrModel::pooled(&dir).expect("installed models load"));

    let mut own = crops();
    assert!(own.evaluate(&sheared, 1.0, &mut zero()) < 1e-8, "share 0: the start is the reference");

    let mut towards_font = crops();
    towards_font.set_font_reference(w.glyphs.iter().map(|g| g.outline.clone()).collect(), 1.0);
    let mut grad = zero();
    let start = towards_font.evaluate(&sheared, 1.0, &mut grad);
    assert!(start > 1e-4, "the sheared glyphs differ from the font's: {start}");
    let longest = grad.iter().flatten().flatten().map(|v| v.length()).fold(0.0, f32::max);
    assert!(longest > 0.0);
    let step = 0.3 / longest;
    let moved: Vec<Outline> = sheared
        .iter()
        .zip(&grad)
        .map(|(o, g)| {
            let mut o = o.clone();
            for (s, d) in o.contours.iter_mut().flat_map(|c| c.segments.iter_mut()).zip(g) {
                for (p, d) in s.0.iter_mut().zip(d) {
                    *p -= *d * step;
                }
            }
            o
        })
        .collect();
    let after = towards_font.evaluate(&moved, 1.0, &mut zero());
    println!("L_OCR against the font: {start:.5} -> {after:.5} after a step of at most 0.3 px");
    assert!(after < start, "{start} -> {after}");
}

/// The overlapping pair's mask with an ear above the first square: the
/// reach term pulls that square's top edge up into it.
fn pair_with_an_ear() -> (Candidate, Mask) {
    let (c, _) = overlapping_pair();
    let body = |x: u32, y: u32| (4..60).contains(&x) && (16..48).contains(&y);
    (c, mask_of(|x, y| body(x, y) || ((8..18).contains(&x) && (4..16).contains(&y))))
}

/// The tone term holds each glyph's blurred ink where the refinement's start
/// put it in its box: pulled into the ear, the square keeps its tone better
/// with the term on, and the term costs nothing at the start.
#[test]
fn the_tone_term_holds_a_glyph_pulled_into_a_part() {
    let (c, mask) = pair_with_an_ear();
    let tone_error = |tone: f32| {
        let mut weights = LocalWeights { reach: Some(8.0), tone: Some(tone), ..LocalWeights::default() };
        weights.ocr = Some(0.0);
        let s = LocalSettings { weights, ocr: false, check_every: 0, learning_rate: 0.2, ..quick() };
        let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
        let rep = r.report.local.as_ref().unwrap();
        assert_eq!(rep.weights.tone, tone);
        assert_eq!(rep.losses[0].tone, 0.0, "the start is its own reference");
        let mut t = crate::loss::Tone::new(c.outlines());
        let o = &r.glyphs[0].outline;
        let mut g = vec![Vec2::ZERO; o.segment_count() * 4];
        (t.glyph(0, o, 0.0, 0.0, &mut g), rep.hull_iou_after - rep.hull_iou_before)
    };
    let ((off, gain_off), (on, gain_on)) = (tone_error(0.0), tone_error(100.0));
    println!("tone error of the pulled square: off {off:.4} (gain {gain_off:+.3}), on {on:.4} (gain {gain_on:+.3})");
    assert!(gain_off > 0.0, "the reach pulls the square into the ear: {gain_off}");
    assert!(on < 0.7 * off, "tone error off {off:.4}, on {on:.4}");
}

/// Hull-guided, the fill pulls only where the word's hull misses the mask:
/// the gap between two glyphs lies inside the hull, so their facing sides
/// barely move (the smoothing along each contour carries a little of the
/// outer sides' pull round the corners), while with the paper's fill both
/// grow into it (fill alone: no ARAP or collision to hold them).
#[test]
fn hull_guided_fill_leaves_the_gap_between_glyphs() {
    let c = square_pair([(8.0, 20.0), (36.0, 20.0)], 22.0);
    let mask = mask_of(|x, y| (2..62).contains(&x) && (12..52).contains(&y));
    let gap = |hull_guided: bool| {
        let s = LocalSettings {
            hull_guided: Some(hull_guided),
            // A gentle reach with a wide dead zone (the gap stays out of it either way).
            weights: LocalWeights { reach: Some(2.0), ..LocalWeights::default() },
            reach_px: 12.0,
            ocr: false,
            collision: false,
            arap: false,
            check_every: 0,
            learning_rate: 0.1,
            ..quick()
        };
        let r = refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap();
        let right_of_a = r.glyphs[0].outline.bbox().max.x;
        let left_of_b = r.glyphs[1].outline.bbox().min.x;
        (left_of_b - right_of_a, r.report.hull_iou)
    };
    let ((plain, hull_plain), (guided, hull_guided)) = (gap(false), gap(true));
    println!(
        "gap: paper's fill {plain:.2} px (hull {hull_plain:.3}), hull-guided {guided:.2} px (hull {hull_guided:.3})"
    );
    // The gap starts 6 px wide.
    let (closed_plain, closed_guided) = (6.0 - plain, 6.0 - guided);
    assert!(closed_plain > 1.0, "the paper's fill grows both glyphs into the gap: {plain}");
    assert!(closed_guided < 0.6 * closed_plain, "hull-guided {guided}, paper's {plain}");
}

/// Refined, the word is placed on the mask's hull as one: two squares beside
/// a mask that lies lower and to the right move onto it, and the kept
/// state's gap is the one measured after the move.
#[test]
fn the_refined_word_is_placed_on_the_hull() {
    let c = square_pair([(6.0, 10.0), (30.0, 10.0)], 20.0);
    let mask = mask_of(|x, y| (14..62).contains(&x) && (22..46).contains(&y));
    let run = |place_evaluations| {
        let s = LocalSettings { iterations: 20, ocr: false, place_evaluations, ..quick() };
        refine(&word(), &mask, &c, &s, 0, &mut |_| ControlFlow::Continue(())).unwrap()
    };
    let (unplaced, placed) = (run(0), run(LocalSettings::default().place_evaluations));
    let hull = |r: &Candidate| r.report.local.as_ref().unwrap().hull_iou_after;
    assert!(hull(&placed) > hull(&unplaced) + 0.1, "{} -> {}", hull(&unplaced), hull(&placed));
    let rep = placed.report.local.as_ref().unwrap();
    let kept = rep.checkpoints.iter().rev().find(|k| k.iteration == rep.kept_iteration).unwrap();
    let outlines: Vec<Outline> = placed.outlines().cloned().collect();
    assert_eq!(kept.min_gap, crate::spacing::min_gap(&outlines, placed.canvas));
}
