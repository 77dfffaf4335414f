//! Shaping tests against the embedded fonts (and the system ones when present).

use super::union::{flatten, segments_touch, winding};
use super::*;
use crate::geom::{Contour, Vec2};
use unicode_normalization::UnicodeNormalization;

fn embedded(name: &str) -> FontRequest {
    FontRequest::Named(name.into())
}

fn texts(w: &ShapedWord) -> Vec<&str> {
    w.glyphs.iter().map(|g| g.text.as_str()).collect()
}

/// Every contour lying where the rest of the glyph is unfilled is positive
/// (an outer contour, or an island in a hole); every contour lying where the
/// rest is filled is negative (a hole); and no two contours share a point.
fn assert_well_formed(w: &ShapedWord) {
    for g in &w.glyphs {
        let rings: Vec<Vec<Vec2>> = g.outline.contours.iter().map(flatten).collect();
        assert!(!rings.is_empty(), "{}: empty glyph", g.text);
        for (i, ring) in rings.iter().enumerate() {
            // Positive contours wind +1 around their inside, holes −1.
            let depth: i32 = rings.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, r)| winding(r, ring[0])).sum();
            let area = g.outline.contours[i].area();
            assert!(
                if depth == 0 { area > 0.0 } else { depth == 1 && area < 0.0 },
                "{} contour {i}: winding of the rest {depth}, area {area}",
                g.text
            );
            for other in &rings[i + 1..] {
                let touch = (0..ring.len()).any(|a| {
                    (0..other.len()).any(|b| {
                        segments_touch(ring[a], ring[(a + 1) % ring.len()], other[b], other[(b + 1) % other.len()])
                    })
                });
                assert!(!touch, "{}: contours overlap", g.text);
            }
        }
    }
}

fn centre_x(g: &Glyph) -> f32 {
    g.outline.bbox().center().x
}

#[test]
fn latin_word_has_one_glyph_per_letter() {
    let w = shape_word("SHARK", None, &FontRequest::Default).unwrap();
    assert_eq!(w.script, Script::Latin);
    assert!(!w.rtl);
    assert_eq!(texts(&w), ["S", "H", "A", "R", "K"]);
    assert_eq!(w.font, FontRef { name: "LeagueSpartan-Black".into(), path: None, face_index: 0 });
    assert_well_formed(&w);
    // Typeset on one line, left to right, in em units above the baseline.
    assert!(w.glyphs.windows(2).all(|p| centre_x(&p[0]) < centre_x(&p[1])));
    let bb = w.glyphs[1].outline.bbox();
    assert!(bb.max.y.abs() < 0.01 && (0.5..1.0).contains(&-bb.min.y), "H box {bb:?}");
    // 'A' and 'R' have holes, kept as the font's own curves.
    assert!(w.glyphs[2].outline.contours.iter().any(|c| c.area() < 0.0));
}

#[test]
fn no_discretionary_ligatures() {
    let w = shape_word("office", None, &FontRequest::Default).unwrap();
    assert_eq!(texts(&w), ["o", "f", "f", "i", "c", "e"]);
}

#[test]
fn chinese_with_embedded_and_default_fonts() {
    for font in [embedded("NotoSansCJKSC-Bold-subset"), FontRequest::Default] {
        let w = shape_word("鲨鱼", None, &font).unwrap();
        assert_eq!(w.script, Script::Chinese);
        assert_eq!(texts(&w), ["鲨", "鱼"]);
        assert_well_formed(&w);
    }
    let w = shape_word("鲨鱼", None, &embedded("NotoSansCJKSC-Bold-subset")).unwrap();
    assert_eq!(w.font.path, None);
}

#[test]
fn japanese_with_embedded_font() {
    let w = shape_word("うさぎ", None, &embedded("NotoSansCJKJP-Bold-subset")).unwrap();
    assert_eq!(w.script, Script::Japanese);
    assert_eq!(texts(&w), ["う", "さ", "ぎ"]);
    assert_well_formed(&w);
}

#[test]
fn korean_syllables_compose_from_jamo() {
    let decomposed: String = "고양이".nfd().collect();
    assert_eq!(decomposed.chars().count(), 7);
    for word in ["고양이", decomposed.as_str()] {
        let w = shape_word(word, None, &embedded("NotoSansCJKKR-Bold-subset")).unwrap();
        assert_eq!(w.script, Script::Korean);
        assert_eq!(w.word, "고양이");
        assert_eq!(texts(&w), ["고", "양", "이"]);
        assert_well_formed(&w);
    }
}

#[test]
fn arabic_joins_and_reads_right_to_left() {
    let w = shape_word("جمل", None, &FontRequest::Default).unwrap();
    assert_eq!(w.script, Script::Arabic);
    assert!(w.rtl);
    assert_eq!(w.font.name, "NotoSansArabic-Bold-subset");
    // ج, م and ل all join: the word is one joined run.
    assert_eq!(texts(&w), ["جمل"]);
    assert_well_formed(&w);
    // Reading order is logical: the first run is the rightmost.
    let w = shape_word("أرنب", None, &FontRequest::Default).unwrap();
    assert_eq!(texts(&w), ["أ", "ر", "نب"]);
    assert!(centre_x(&w.glyphs[0]) > centre_x(&w.glyphs[1]));
    assert!(centre_x(&w.glyphs[1]) > centre_x(&w.glyphs[2]));
    assert_well_formed(&w);
    // Joined forms differ from the isolated letters: the run is wider than
    // its letters set apart would be less their joins.
    let isolated = shape_word("ج", None, &FontRequest::Default).unwrap();
    assert_ne!(isolated.glyphs[0].outline.segment_count(), 0);
    let run = shape_word("جمل", None, &FontRequest::Default).unwrap();
    assert!(run.glyphs[0].outline.bbox().size().x > 1.5 * isolated.glyphs[0].outline.bbox().size().x);
}

#[test]
fn a_joined_run_is_one_connected_outline_with_its_dots() {
    // Each run: one body (the letters joined) and its dots as small
    // separate contours of the same glyph.
    for (word, runs, dots) in [
        ("جمل", vec!["جمل"], vec![1]),
        ("أرنب", vec!["أ", "ر", "نب"], vec![0, 0, 2]),
        ("سمكة", vec!["سمكة"], vec![2]),
        ("قرش", vec!["قر", "ش"], vec![2, 3]),
        ("حصان", vec!["حصا", "ن"], vec![0, 1]),
        ("فيل", vec!["فيل"], vec![3]),
    ] {
        let w = shape_word(word, None, &FontRequest::Default).unwrap();
        assert_eq!(texts(&w), runs, "{word}");
        assert_well_formed(&w);
        for g in &w.glyphs {
            // A run keeps its letters (for the global level's per-letter lattices).
            let n = g.text.chars().filter(|c| !('\u{064B}'..='\u{065F}').contains(c)).count();
            assert_eq!(g.letters.len(), if n > 1 { n } else { 0 }, "{word}: {}", g.text);
        }
        for (g, d) in w.glyphs.iter().zip(&dots) {
            let mut positive: Vec<f32> = g.outline.contours.iter().map(|c| c.area()).filter(|a| *a > 0.0).collect();
            positive.sort_by(|a, b| b.total_cmp(a));
            // أ's hamza is a mark above, counted with the dots.
            let marks = usize::from(g.text.contains('أ'));
            assert_eq!(positive.len(), 1 + d + marks, "{word}: run {} has positive contours {positive:?}", g.text);
            // The body (the letters joined) dominates; the rest are dots and marks.
            assert!(positive[1..].iter().all(|a| *a < 0.5 * positive[0]), "{word}: run {} {positive:?}", g.text);
        }
    }
}

#[test]
fn a_non_joining_letter_starts_a_new_run() {
    // ا, د, ر, و join the letter before them, never the one after; marks
    // ride with their letter and do not break a join.
    let w = shape_word("دار", None, &FontRequest::Default).unwrap();
    assert_eq!(texts(&w), ["د", "ا", "ر"]);
    let w = shape_word("بوب", None, &FontRequest::Default).unwrap();
    assert_eq!(texts(&w), ["بو", "ب"]);
    let w = shape_word("بَيت", None, &FontRequest::Default).unwrap();
    assert_eq!(texts(&w), ["بَيت"]);
    assert_well_formed(&w);
    // Scripts that do not join keep one glyph per cluster.
    let w = shape_word("CAT", None, &FontRequest::Default).unwrap();
    assert_eq!(texts(&w), ["C", "A", "T"]);
}

#[test]
fn joined_arabic_words_have_no_overlapping_contours() {
    for word in ["سلام", "الله", "محمد", "قطة", "كلب", "سمكة", "فيل"] {
        let w = shape_word(word, None, &FontRequest::Default).unwrap();
        assert_well_formed(&w);
    }
}

#[test]
fn union_of_a_real_glyph_keeps_its_filled_area() {
    // A glyph overlapping a shifted copy of itself: the non-zero fill must
    // be the same before and after the union.
    let w = shape_word("م", None, &FontRequest::Default).unwrap();
    let base = &w.glyphs[0].outline;
    let shifted = base.map(|p| p + Vec2::new(0.12, 0.05));
    let raw = crate::geom::Outline { contours: base.contours.iter().chain(&shifted.contours).cloned().collect() };
    let merged = super::union::resolve_overlaps(raw.clone());
    assert_ne!(merged, raw, "the overlapping copies are merged");
    let (a, b) = (raster_area(&raw), raster_area(&merged));
    assert!((a - b).abs() < 0.02 * a, "filled area {a} before, {b} after");
    assert_well_formed(&ShapedWord {
        glyphs: vec![Glyph { text: "م".into(), outline: merged, letters: Vec::new() }],
        ..w
    });
}

#[test]
fn a_font_glyph_with_overlapping_contours_is_united() {
    // League Spartan draws '©' as a ring and a 'C' that overlap.
    use super::outline::{Builder, normalise_orientation};
    use ttf_parser::OutlineBuilder as _;
    let w = shape_word("©", None, &FontRequest::Default).unwrap();
    assert_eq!(w.font.name, "LeagueSpartan-Black");
    let data = include_bytes!("../../assets/fonts/LeagueSpartan-Black.otf");
    let face = ttf_parser::Face::parse(data, 0).unwrap();
    let mut b = Builder::new(face.units_per_em() as f32, Vec2::ZERO);
    face.outline_glyph(face.glyph_index('©').unwrap(), &mut b);
    b.close();
    let raw = normalise_orientation(b.finish());
    let united = &w.glyphs[0].outline;
    assert_ne!(&raw, united, "the union ran");
    let (a, b) = (raster_area(&raw), raster_area(united));
    assert!((a - b).abs() < 0.02 * a, "filled area {a} before, {b} after");
    assert_well_formed(&w);
}

/// Filled area (em²) under the non-zero rule, rasterised at 256 px per em.
fn raster_area(o: &crate::geom::Outline) -> f32 {
    let s = 256.0;
    let bb = o.bbox();
    let placed = o.map(|p| (p - bb.min) * s + Vec2::splat(2.0));
    let size = (bb.size() * s).ceil() + Vec2::splat(4.0);
    let mut pm = tiny_skia::Pixmap::new(size.x as u32, size.y as u32).unwrap();
    let paint = tiny_skia::Paint::default();
    pm.fill_path(
        &placed.to_path().unwrap(),
        &paint,
        tiny_skia::FillRule::Winding,
        tiny_skia::Transform::identity(),
        None,
    );
    pm.pixels().iter().map(|p| p.alpha() as f32 / 255.0).sum::<f32>() / (s * s)
}

#[test]
fn uncovered_character_is_named() {
    let err = shape_word("AB\u{F0000}", None, &FontRequest::Default).unwrap_err();
    let TextError::Uncovered { character, fonts_tried } = &err else { panic!("{err}") };
    assert_eq!(*character, '\u{F0000}');
    assert_eq!(fonts_tried[0], "LeagueSpartan-Black");
    let msg = err.to_string();
    assert!(
        msg.starts_with("the character '\u{F0000}' (U+F0000) is not covered by any font tried: LeagueSpartan-Black"),
        "{msg}"
    );
}

#[test]
fn cuneiform_is_found_on_the_system_or_named() {
    match shape_word("𒀀𒀁", None, &FontRequest::Default) {
        Ok(w) => assert!(w.font.path.is_some() && w.glyphs.len() == 2),
        Err(TextError::Uncovered { character, .. }) => assert_eq!(character, '𒀀'),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn requested_font_falls_back_when_it_lacks_a_character() {
    // League Spartan has no Cyrillic: the default chain takes over (or names it).
    match shape_word("ЖУК", None, &embedded("LeagueSpartan-Black")) {
        Ok(w) => assert_ne!(w.font.name, "LeagueSpartan-Black"),
        Err(TextError::Uncovered { character, fonts_tried }) => {
            assert_eq!(character, 'Ж');
            assert_eq!(fonts_tried[0], "LeagueSpartan-Black");
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn word_length_limits() {
    assert_eq!(shape_word(" \t ", None, &FontRequest::Default), Err(TextError::Empty));
    assert_eq!(shape_word("", None, &FontRequest::Default), Err(TextError::Empty));
    let err = shape_word("ABCDEFGHIJKLM", None, &FontRequest::Default).unwrap_err();
    assert_eq!(err, TextError::TooLong { chars: 13, max: 12 });
    assert_eq!(err.to_string(), "the word has 13 characters, more than the 12 allowed");
    assert_eq!(shape_word("ABCDEFGHIJKL", None, &FontRequest::Default).unwrap().glyphs.len(), 12);
    // Spaces count as characters but draw no glyph.
    assert_eq!(shape_word("ICE CREAM", None, &FontRequest::Default).unwrap().glyphs.len(), 8);
}

#[test]
fn bad_font_requests_are_errors() {
    let err = shape_word("CAT", None, &FontRequest::Path("/no/such/font.ttf".into(), 0)).unwrap_err();
    assert!(matches!(err, TextError::Font { .. }), "{err}");
    assert!(err.to_string().starts_with("the font '/no/such/font.ttf' cannot be used: "), "{err}");
    let err = shape_word("CAT", None, &FontRequest::Named("No Such Font 123".into())).unwrap_err();
    assert!(matches!(err, TextError::Font { .. }), "{err}");
    let dir = std::env::temp_dir().join(format!("mst-text-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let junk = dir.join("junk.ttf");
    std::fs::write(&junk, b"not a font").unwrap();
    let err = shape_word("CAT", None, &FontRequest::Path(junk, 0)).unwrap_err();
    assert!(err.to_string().contains("not a usable TrueType/OpenType font"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Debian's fonts-noto-cjk collection, installed by deploy/setup.sh.
const CJK_TTC: &str = "/usr/share/fonts/opentype/noto/NotoSansCJK-Bold.ttc";

#[test]
fn font_from_a_path_and_a_collection_face() {
    let Some(ttc) = crate::testing::system_font(CJK_TTC) else { return };
    let w = shape_word("상어", None, &FontRequest::Path(ttc.clone(), 1)).unwrap();
    assert_eq!(w.font.face_index, 1);
    assert_eq!(texts(&w), ["상", "어"]);
    let err = shape_word("상어", None, &FontRequest::Path(ttc, 99)).unwrap_err();
    assert!(err.to_string().contains("no face 99"), "{err}");
}

#[test]
fn embedded_fonts_are_listed_with_their_scripts() {
    let fonts = available_fonts();
    let find = |n: &str| fonts.iter().find(|f| f.name == n && f.path.is_none()).unwrap();
    assert_eq!(find("LeagueSpartan-Black").scripts, [Script::Latin]);
    assert!(find("NotoSansArabic-Bold-subset").scripts.contains(&Script::Arabic));
    assert!(find("NotoSansCJKKR-Bold-subset").scripts.contains(&Script::Korean));
    assert!(find("NotoSansCJKSC-Bold-subset").scripts.contains(&Script::Chinese));
    assert!(find("NotoSansCJKJP-Bold-subset").scripts.contains(&Script::Japanese));
    // The Debian CJK font (deploy/setup.sh): its faces are listed and found by family.
    if let Some(ttc) = crate::testing::system_font(CJK_TTC) {
        let ttc = ttc.as_path();
        let sc = fonts.iter().find(|f| f.path.as_deref() == Some(ttc) && f.face_index == 2).unwrap();
        assert!(sc.scripts.contains(&Script::Chinese), "{sc:?}");
        let w = shape_word("鱼", None, &FontRequest::Named("noto sans cjk sc".into())).unwrap();
        assert_eq!(w.font.name, "NotoSansCJKsc-Bold", "the bold face of the family");
        let w = shape_word("鱼", None, &FontRequest::Named("NotoSansCJK-Bold.ttc".into())).unwrap();
        assert_eq!((w.font.path.as_deref(), w.font.face_index), (Some(ttc), 0));
    }
}

#[test]
fn contours_are_closed() {
    let w = shape_word("猫", None, &FontRequest::Default).unwrap();
    for c in w.glyphs.iter().flat_map(|g| &g.outline.contours) {
        let c: &Contour = c;
        for (i, s) in c.segments.iter().enumerate() {
            assert_eq!(s.end(), c.segments[(i + 1) % c.segments.len()].start());
        }
    }
}

/// Draws a few shaped words (each contour's outline in a colour, fills in
/// grey) for a person to look at: `cargo test -p mst-worker --lib word_sheet
/// -- --ignored` writes /tmp/words.png.
#[test]
#[ignore]
fn word_sheet() {
    // MST_WORDS=word,word… draws those instead, larger.
    let env = std::env::var("MST_WORDS").ok();
    let default = "SHARK,Quixotic,جمل,الله,سمكة,鲨鱼,骆驼,うさぎ,らくだ,고양이,물고기";
    let words: Vec<&str> = env.as_deref().unwrap_or(default).split(',').collect();
    let em = if env.is_some() { 360.0 } else { 120.0 };
    let (w, row) = ((em * 6.0) as u32, (em * 1.35) as u32);
    let mut pm = tiny_skia::Pixmap::new(w, row * words.len() as u32).unwrap();
    pm.fill(tiny_skia::Color::WHITE);
    for (i, word) in words.iter().enumerate() {
        let shaped = shape_word(word, None, &FontRequest::Default).unwrap();
        let segments: Vec<usize> = shaped.glyphs.iter().map(|g| g.outline.segment_count()).collect();
        eprintln!("{word}: font {}, texts {:?}, segments {segments:?}", shaped.font.name, texts(&shaped));
        let place = |p: Vec2| p * em + Vec2::new(20.0, em * 1.08 + (i as u32 * row) as f32);
        for (k, g) in shaped.glyphs.iter().enumerate() {
            let o = g.outline.map(place);
            let mut fill = tiny_skia::Paint::default();
            fill.set_color_rgba8(200, 200, 200, 255);
            let path = o.to_path().unwrap();
            pm.fill_path(&path, &fill, tiny_skia::FillRule::Winding, tiny_skia::Transform::identity(), None);
            let mut stroke = tiny_skia::Paint::default();
            let c = [(200, 30, 30), (30, 120, 30), (30, 30, 200), (180, 120, 0)][k % 4];
            stroke.set_color_rgba8(c.0, c.1, c.2, 255);
            let st = tiny_skia::Stroke { width: 1.5, ..Default::default() };
            pm.stroke_path(&path, &stroke, &st, tiny_skia::Transform::identity(), None);
            // Segment ends as dots: shows where the union replaced curves by polylines.
            for p in o.contours.iter().flat_map(|c| c.segments.iter().map(|s| s.start())) {
                let r = tiny_skia::Rect::from_xywh(p.x - 1.5, p.y - 1.5, 3.0, 3.0).unwrap();
                pm.fill_rect(r, &stroke, tiny_skia::Transform::identity(), None);
            }
        }
    }
    pm.save_png("/tmp/words.png").unwrap();
}

/// Runs the overlap removal over every glyph of some system fonts and checks
/// the result wherever a union was needed: `cargo test -p mst-worker --lib
/// union_survey -- --ignored --nocapture`.
#[test]
#[ignore]
fn union_survey() {
    use super::outline::{Builder, normalise_orientation};
    let files = std::env::var("MST_SURVEY_FONTS").unwrap_or(
        "/usr/share/fonts/truetype/noto/NotoKufiArabic-Bold.ttf:/usr/share/fonts/truetype/noto/NotoSansArabic-Bold.ttf:/usr/share/fonts/truetype/noto/NotoSans-Bold.ttf:/usr/share/fonts/opentype/league-spartan/LeagueSpartan-Black.otf".into(),
    );
    for file in files.split(':') {
        let Ok(data) = std::fs::read(file) else {
            continue;
        };
        let face = ttf_parser::Face::parse(&data, 0).unwrap();
        let (mut united, mut worst) = (0, 0f32);
        let t = std::time::Instant::now();
        for id in 0..face.number_of_glyphs() {
            let mut b = Builder::new(face.units_per_em() as f32, Vec2::ZERO);
            face.outline_glyph(ttf_parser::GlyphId(id), &mut b);
            let raw = normalise_orientation(b.finish());
            if raw.contours.is_empty() {
                continue;
            }
            let out = super::union::resolve_overlaps(raw.clone());
            if out != raw {
                united += 1;
                if united <= 12 {
                    eprint!("{} ", face.glyph_name(ttf_parser::GlyphId(id)).unwrap_or("?"));
                }
                let (a, b) = (raster_area(&raw), raster_area(&out));
                worst = worst.max((a - b).abs() / a);
                let g = Glyph { text: format!("#{id}"), outline: out, letters: Vec::new() };
                let w = ShapedWord {
                    word: String::new(),
                    script: Script::Other,
                    rtl: false,
                    glyphs: vec![g],
                    font: FontRef { name: String::new(), path: None, face_index: 0 },
                };
                assert_well_formed(&w);
            }
        }
        eprintln!(
            "{file}: {} glyphs, {united} united, worst area change {:.2}%, {:?}",
            face.number_of_glyphs(),
            worst * 100.0,
            t.elapsed()
        );
        assert!(worst < 0.02);
    }
}

#[test]
fn control_and_format_characters_are_refused_with_their_code_points() {
    for (word, named) in [
        ("\u{200B}\u{200B}", "U+200B"),
        ("\u{0}", "U+0000"),
        ("\u{202E}", "U+202E"),
        ("\u{FEFF}", "U+FEFF"),
        ("\u{AD}", "U+00AD"),
        ("\u{7}", "U+0007"),
        ("FI\u{0}SH", "U+0000"),
        ("SH\u{202E}ARK", "U+202E"),
    ] {
        let err = shape_word(word, None, &FontRequest::Default).unwrap_err();
        assert!(matches!(err, TextError::Invisible { .. }), "{word:?}: {err}");
        assert!(err.to_string().contains(named), "{word:?}: {err}");
    }
}

#[test]
fn joiners_are_allowed_but_a_word_of_nothing_but_them_draws_nothing() {
    assert_eq!(shape_word("FI\u{200D}SH", None, &FontRequest::Default).unwrap().glyphs.len(), 4);
    assert_eq!(shape_word("\u{200D}\u{200C}", None, &FontRequest::Default), Err(TextError::NothingToDraw));
}
