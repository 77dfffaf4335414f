//! The global level's whole gradient against finite differences.

use super::*;
use crate::text::{FontRequest, shape_word};

/// The whole chain — rasters, losses, edge sampling, lattice, Jacobian —
/// against central differences of `L_glob` on a sample of parameters of
/// a jittered start (seed 3: lattice noise, so nothing sits at the
/// identity). Glyph edges are away from the mask's edges there; at
/// convergence they lie on them, where the fill loss's per-pixel
/// derivative jumps within a pixel and half-pixel differences no longer
/// measure the derivative at a point.
#[test]
fn global_gradient_matches_finite_differences() {
    gradient_check("SHARK", "shark", 3, 1.0, 1e-2);
}

/// The same with the balance terms pulling hard: no free band for size or
/// aspect, so every glyph's scale and shape is in the gradient.
#[test]
fn global_gradient_matches_finite_differences_with_balance() {
    let mut settings = GlobalSettings::default();
    settings.weights.size = 5.0;
    settings.weights.size_free = 1.0;
    settings.weights.aspect = 5.0;
    settings.weights.aspect_free = 1.0;
    check_with("SHARK", "shark", 3, settings, 1e-2);
}

/// The same with the part balance and no free band: every face of a glyph's
/// mesh against the glyph's mean zoom.
#[test]
fn global_gradient_matches_finite_differences_with_part_balance() {
    let mut settings = GlobalSettings::default();
    settings.weights.parts = 5.0;
    settings.weights.parts_free = 1.0;
    check_with("SHARK", "shark", 3, settings, 1e-2);
}

/// The whole chain with the gap term on, wide enough that every neighbouring
/// pair is inside it at the start, and weighted to rival the fill.
#[test]
fn global_gradient_matches_finite_differences_with_the_gap_term() {
    let mut settings = GlobalSettings::default();
    settings.weights.gap = 0.05;
    settings.weights.gap_px = 12.0;
    check_with("SHARK", "shark", 3, settings, 1e-2);
}

/// The same with a joined run: one glyph, a unit per letter, the outline
/// blended between the letters' lattices at the joins. Without lattice
/// noise (seed 0) and the word well inside the canvas (off it is a wall
/// in the gradient, not in the loss). The run's union is a polyline of
/// many short edges, and half-pixel differences of its raster are
/// noisier than of the font's Béziers: a plain Arabic word with no run
/// (دار) measures 1–2 % there too, hence 3 %.
#[test]
fn global_gradient_matches_finite_differences_for_joined_runs() {
    let word = shape_word("سمكة", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("fish", 256).unwrap();
    let p = Problem::new(&word, &mask, &GlobalSettings::default(), 0);
    assert_eq!(p.glyphs.len(), 1);
    assert_eq!(p.deform.units(), 4, "one unit per letter");
    let points = &p.glyphs[0].points;
    assert!(points.iter().any(|b| b.blend.is_some()), "joins are blended");
    assert!(points.iter().filter(|b| b.blend.is_none()).count() > points.len() / 2, "letters away from joins are not");
    gradient_check("سمكة", "fish", 0, 0.8, 3e-2);
}

/// The whole chain with the cell term on every pair: their allowance set
/// below any penetration, so the term is active from the start, and their
/// soft extremes at 3 px instead of 0.3 (sharper ones than the 0.5 px
/// step of the differences are not differentiated by them), weighted over
/// the fill (at weight 2 the fill's raster noise reads 1.4 %).
#[test]
fn global_gradient_matches_finite_differences_with_the_cell_term() {
    let mut settings = GlobalSettings::default();
    settings.weights.cells = Some(20.0);
    check_problem("SHARK", "shark", 3, settings, 1e-2, |p| {
        for c in &mut p.cell_pairs {
            c.allow = -1.0;
            c.t = 0.1 * c.h;
        }
        assert_eq!(p.cell_pairs.len(), 4);
    });
}

/// The whole chain with the tone term weighted to rival the fill (seed 3's
/// lattice noise has moved each glyph's ink within its box).
#[test]
fn global_gradient_matches_finite_differences_with_the_tone_term() {
    let mut settings = GlobalSettings::default();
    settings.weights.tone = Some(30.0);
    check_with("SHARK", "shark", 3, settings, 2e-2);
}

fn gradient_check(text: &str, shape: &str, seed: u64, span: f32, tol: f64) {
    let mut settings = GlobalSettings::default();
    settings.layout.span = span;
    check_with(text, shape, seed, settings, tol);
}

fn check_with(text: &str, shape: &str, seed: u64, settings: GlobalSettings, tol: f64) {
    check_problem(text, shape, seed, settings, tol, |_| {});
}

fn check_problem(text: &str, shape: &str, seed: u64, settings: GlobalSettings, tol: f64, edit: impl Fn(&mut Problem)) {
    let word = shape_word(text, None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin(shape, 256).unwrap();
    let mut p = Problem::new(&word, &mask, &settings, seed);
    edit(&mut p);
    p.evaluate(0);
    let analytic = p.param_grad.clone();
    let base = p.deform.params.clone();
    let per_unit = super::super::deform::UNIT_PARAMS;
    // Per unit: translation x and y, scale, and two lattice coordinates.
    let picks: Vec<usize> = (0..p.deform.units())
        .flat_map(|u| {
            let o = u * per_unit;
            [o, o + 1, o + 2, o + 3 + 2 * (u % 12), o + 4 + 2 * ((u + 5) % 12)]
        })
        .collect();
    let mut a = Vec::new();
    let mut n = Vec::new();
    for &k in &picks {
        let h = if k % per_unit == 2 { 0.01 } else { 0.5 };
        let mut at = |v: f32| {
            p.deform.params.copy_from_slice(&base);
            p.deform.params[k] = v;
            p.evaluate(0).total as f64
        };
        n.push((at(base[k] + h) - at(base[k] - h)) / (2.0 * h as f64));
        a.push(analytic[k] as f64);
    }
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = a.iter().zip(&n).map(|(x, y)| x - y).collect();
    let rel = norm(&diff) / norm(&n);
    assert!(rel < tol, "{text}: relative error of the sampled gradient {rel:.3e}");
    let floor = 0.02 * a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    crate::loss::fd::assert_close(&a, &n, 5e-2, floor);
}

/// The smallest glyph's linear scale over the word's geometric mean, as the
/// report measures it.
fn smallest(word: &crate::text::ShapedWord, settings: &GlobalSettings, shape: &str, seed: u64) -> f32 {
    let mask = Mask::builtin(shape, 256).unwrap();
    let c = crate::global::run(word, &mask, settings, seed, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
    let em: Vec<_> = word.glyphs.iter().map(|g| &g.outline).collect();
    crate::eval::balance(&c, &em).0
}

/// BUNNY on the rabbit starts as a column with its B in an ear: without the
/// size term the fill pulls the body's letters wide and leaves the B at about
/// 0.6 of the word's size. The term is a soft floor at 1 / `size_free` (0.87):
/// against the fill and the overlap it lifts the B most of the way there.
#[test]
fn a_starved_glyph_gets_its_floor() {
    let word = shape_word("BUNNY", None, &FontRequest::Default).unwrap();
    let mut without = GlobalSettings::default();
    without.weights.size = 0.0;
    let starved = smallest(&word, &without, "rabbit", 1);
    assert!(starved < 0.7, "the B is starved without the term: {starved:.2}");
    let with = GlobalSettings::default();
    assert!(with.weights.size > 0.0, "the term is on by default");
    let floor = 1.0 / with.weights.size_free;
    let fed = smallest(&word, &with, "rabbit", 1);
    assert!(
        fed > 0.75 && fed - starved > 0.6 * (floor - starved),
        "the B is fed towards {floor:.2}: {starved:.2} -> {fed:.2}"
    );
}

/// The candidate is the run's best checkpoint by the ranking key (hull IoU,
/// less the word's legibility shortfall where it is read): one of the checked
/// iterations, and never below the last iterate that a run without
/// checkpoints ends on.
#[test]
fn the_candidate_is_the_best_checkpoint_by_the_ranking_key() {
    let word = shape_word("CAT", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("cat", 256).unwrap();
    let go = &mut |_| std::ops::ControlFlow::Continue(());
    let mut s = GlobalSettings { iterations: 200, check_every: 50, ..GlobalSettings::default() };
    let kept = crate::global::run(&word, &mask, &s, 2, go).unwrap();
    s.check_every = 0;
    let last = crate::global::run(&word, &mask, &s, 2, go).unwrap();
    assert_eq!(last.report.kept_iteration, 200);
    let at = kept.report.kept_iteration;
    assert!(at > 0 && at <= 200 && at.is_multiple_of(50), "kept iteration {at}");
    let em: Vec<_> = word.glyphs.iter().map(|g| &g.outline).collect();
    let key = |c: &Candidate| {
        let widest = crate::legibility::widest(c.outlines(), em.iter().copied());
        crate::cull::score_of(metric::hull_iou(c, &mask), crate::legibility::measure(c, &word), Some(widest))
            - crate::cull::lean_cost(&c.report.leans)
    };
    assert!(key(&kept) >= key(&last) - 1e-6, "kept {} < last {}", key(&kept), key(&last));
    if crate::testing::models().is_some() {
        assert!(kept.report.legibility.is_some(), "with the models installed the key reads the word");
    }
    let same = kept.glyphs.iter().zip(&last.glyphs).all(|(a, b)| a.outline == b.outline);
    assert_eq!(same, at == 200, "the last iterate's outlines exactly when it was kept");
}

/// The part balance keeps each part of a glyph at the glyph's zoom. قطة on
/// the cat: without it ق's bowl swells into a blob under the word while its
/// loop and the dots keep their size.
#[test]
fn the_part_balance_keeps_a_glyphs_parts_at_its_zoom() {
    let word = shape_word("قطة", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("cat", 256).unwrap();
    // The spread of the faces' zoom around each glyph's mean (the term with
    // no free band), averaged over the glyphs, after a run with weight `parts`.
    let spread = |parts: f32| {
        let mut s = GlobalSettings { iterations: 300, check_every: 0, ..GlobalSettings::default() };
        s.weights.parts = parts;
        let mut p = Problem::new(&word, &mask, &s, 2);
        for it in 0..s.iterations {
            p.step(it);
        }
        let mut total = 0.0;
        for g in &p.glyphs {
            let mut pos = Vec::new();
            p.deform.apply(&g.mesh_points, &mut pos);
            total += loss::part_balance(&g.faces, &pos, 0.0, &mut vec![Vec2::ZERO; pos.len()]);
        }
        total / p.glyphs.len() as f32
    };
    let default = GlobalSettings::default().weights.parts;
    assert!(default > 0.0, "the term is on by default");
    let (without, with) = (spread(0.0), spread(default));
    assert!(with < 0.6 * without, "the parts' zoom spreads less with the term: {without:.4} -> {with:.4}");
}

/// The deepest penetration between neighbours past what the font does, as
/// the cell term measures it (hard extremes).
fn deepest_slide(word: &crate::text::ShapedWord, settings: &GlobalSettings, shape: &str, seed: u64) -> f32 {
    let mask = Mask::builtin(shape, 256).unwrap();
    let c = crate::global::run(word, &mask, settings, seed, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
    let pts: Vec<Vec<Vec2>> = c.glyphs.iter().map(|g| g.outline.points().collect()).collect();
    (0..pts.len() - 1)
        .map(|i| {
            let h = pair_size(c.glyphs[i].outline.area(), c.glyphs[i + 1].outline.area());
            loss::penetration(&pts[i], &pts[i + 1], h) - typeset_penetration(word, i).max(0.0)
        })
        .fold(f32::MIN, f32::max)
}

/// らくだ on the camel: without the cell term the fill slides く into だ
/// and the pair reads as one kana; with it (the default for Japanese) each
/// glyph keeps to its cell.
#[test]
fn neighbours_keep_to_their_cells() {
    let word = shape_word("らくだ", None, &FontRequest::Default).unwrap();
    let mut without = GlobalSettings::default();
    without.weights.cells = Some(0.0);
    let with = GlobalSettings::default();
    for seed in [0, 1] {
        let (slid, kept) = (deepest_slide(&word, &without, "camel", seed), deepest_slide(&word, &with, "camel", seed));
        // Measured 0.76 -> 0.03 (seed 0) and 0.65 -> 0.03 (seed 1).
        assert!(slid > 0.3 && kept < 0.1, "seed {seed}: deepest slide past the font's {slid:.2} -> {kept:.2}");
    }
}

/// قطة on the cat: at Arabic's default tone weight each glyph's blurred ink
/// stays nearer where its start put it than with the term off (the fill
/// swells ق's bowl into a blob).
#[test]
fn the_tone_term_keeps_each_glyphs_ink_where_its_start_put_it() {
    let word = shape_word("قطة", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("cat", 256).unwrap();
    let tone_error = |tone: Option<f32>| {
        let mut settings = GlobalSettings { iterations: 200, ..GlobalSettings::default() };
        settings.weights.tone = tone;
        let mut p = Problem::new(&word, &mask, &settings, 1);
        for it in 0..settings.iterations {
            p.step(it);
        }
        p.forward();
        let mut t = loss::Tone::new(p.glyphs.iter().map(|g| &g.rest));
        let n = p.outlines.len();
        (0..n)
            .map(|i| {
                let mut scratch = vec![Vec2::ZERO; 4 * p.outlines[i].segment_count()];
                t.glyph(i, &p.outlines[i], 0.0, 0.0, &mut scratch)
            })
            .sum::<f32>()
            / n as f32
    };
    let (off, held) = (tone_error(Some(0.0)), tone_error(None));
    println!("tone error: off {off:.4}, Arabic's default {held:.4}");
    assert!(held < 0.7 * off, "tone error off {off:.4}, held {held:.4}");
}

/// A word broken over lines: its sizes balanced over the whole word, the
/// order term per line, no unit across a line.
#[test]
fn global_gradient_matches_finite_differences_over_lines() {
    check_problem("PENGUIN", "penguin", 3, GlobalSettings::default(), 1e-2, |p| {
        assert_eq!(p.order_runs.len(), 2, "PEN | GUIN on the penguin");
        assert_eq!(p.balance_runs, std::iter::once(0..7).collect::<Vec<_>>());
    });
}

/// The glyphs' centres of the candidate's start, top to bottom in rows: how
/// many rows (a row starts where a centre lies below the last one's box and
/// left of its centre).
fn start_rows(text: &str, shape: &str, settings: &GlobalSettings) -> usize {
    let word = shape_word(text, None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin(shape, 256).unwrap();
    let p = Problem::new(&word, &mask, settings, 0);
    let boxes: Vec<Rect> = p.outlines.iter().map(Outline::bbox).collect();
    1 + boxes.windows(2).filter(|w| w[1].center().x < w[0].center().x && w[1].center().y > w[0].max.y).count()
}

/// ELEPHANT on the elephant starts on two lines, PENGUIN on the penguin too
/// (on one row their end letters shrink into the mask's thin edges, or down
/// one column of seven); a word too short to break (SHARK) and Arabic never
/// are unless asked, nor any word when the margin is above 1.
#[test]
fn long_words_in_compact_objects_start_over_lines() {
    let defaults = GlobalSettings::default();
    assert_eq!(start_rows("ELEPHANT", "elephant", &defaults), 2);
    assert_eq!(start_rows("PENGUIN", "penguin", &defaults), 2);
    assert_eq!(start_rows("SHARK", "shark", &defaults), 1);
    let mut never = GlobalSettings::default();
    never.layout.lines_margin = Some(2.0);
    assert_eq!(start_rows("ELEPHANT", "elephant", &never), 1);
    let word = shape_word("سلحفاة", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("turtle", 256).unwrap();
    assert_eq!(Problem::new(&word, &mask, &defaults, 0).order_runs.len(), 1);
    // Asked for (and made to win), Arabic breaks too, between its joined
    // runs (أ / ر / نب).
    let mut asked = GlobalSettings::default();
    asked.layout.min_per_line = Some(1);
    asked.layout.lines_margin = Some(-1.0);
    let word = shape_word("أرنب", None, &FontRequest::Default).unwrap();
    let rabbit = Mask::builtin("rabbit", 256).unwrap();
    assert_eq!(Problem::new(&word, &rabbit, &defaults, 0).order_runs.len(), 1);
    assert!(Problem::new(&word, &rabbit, &asked, 0).order_runs.len() > 1);
}

/// A text of two words breaks between them (SEA | TURTLE, not SEAT | URTLE),
/// and on one row keeps a word space: the gap before TURTLE's T is wider
/// than any between letters of a word.
#[test]
fn a_text_of_words_breaks_and_spaces_between_its_words() {
    let word = shape_word("SEA TURTLE", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("turtle", 256).unwrap();
    let p = Problem::new(&word, &mask, &GlobalSettings::default(), 0);
    assert_eq!(p.order_runs.iter().map(|(r, _)| r.clone()).collect::<Vec<_>>(), vec![0..3, 3..9]);
    let mut one_row = GlobalSettings::default();
    one_row.layout.lines_margin = Some(2.0);
    let shark = Mask::builtin("shark", 256).unwrap();
    let p = Problem::new(&word, &shark, &one_row, 0);
    let boxes: Vec<Rect> = p.outlines.iter().map(Outline::bbox).collect();
    let gaps: Vec<f32> = boxes.windows(2).map(|w| w[1].min.x - w[0].max.x).collect();
    let widest_within = gaps.iter().enumerate().filter(|(i, _)| *i != 2).map(|(_, g)| *g).fold(f32::MIN, f32::max);
    assert!(gaps[2] > widest_within + 2.0, "gap before T {:.1} px, widest between letters {widest_within:.1}", gaps[2]);
}
