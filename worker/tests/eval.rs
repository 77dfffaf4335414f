//! `mst eval --quick` on the CI subset (eval/ci-suite.toml: the engine
//! issue's five words, one per language) must keep the floors the README
//! states; bad suites and mask folders are refused before anything runs.
//!
//! The eval and ablation runs need the models (deploy/models.sh) and
//! tesseract (deploy/setup.sh): the README's test command installs both;
//! without them these tests fail under CI and skip loudly elsewhere
//! ([`mst::testing::needs`]).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn mst(args: &[&str]) -> Output {
    let models = std::env::var_os("MST_MODELS").map(PathBuf::from).unwrap_or_else(|| repo().join("models"));
    Command::new(env!("CARGO_BIN_EXE_mst")).args(args).env("MST_MODELS", models).output().expect("mst runs")
}

/// The models and tesseract with its language packs, as the readers need them.
fn readers_installed() -> bool {
    mst::testing::models().is_some() && mst::testing::needs(mst::eval::Tesseract::find()).is_some()
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut v = v;
    for k in path {
        v = &v[*k];
    }
    v.as_f64().unwrap_or_else(|| panic!("{path:?} is not a number: {v}"))
}

/// `mst eval --quick` on the repository's suite file `suite`, written in a
/// temporary folder: the folder (kept while it is held), where the report went,
/// and its report.json. `None` where the readers are not installed.
fn quick_eval(suite: &str) -> Option<(tempfile::TempDir, PathBuf, Value)> {
    if !readers_installed() {
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    let suite = repo().join(suite);
    let o = mst(&["eval", "--quick", "--suite", suite.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "mst eval failed (models from deploy/models.sh, tesseract from deploy/setup.sh?): {stderr}"
    );
    println!("{stderr}");
    let report = serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report.json written")).unwrap();
    Some((dir, out, report))
}

#[test]
fn quick_eval_keeps_its_floors() {
    let Some((_dir, out, r)) = quick_eval("eval/ci-suite.toml") else { return };
    for f in ["report.md", "report.json"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    for lang in ["english", "chinese", "japanese", "korean", "arabic"] {
        let sheet = image::open(out.join(format!("sheet-{lang}.png"))).expect("a sheet per language");
        assert!(sheet.width() > 400 && sheet.height() > 100);
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| **all** | baseline |") && md.contains("| Korean | 고양이 |"), "{md}");
    // Every table renders: its separator row has as many cells as its header.
    let lines: Vec<&str> = md.lines().collect();
    let cells = |l: &str| l.trim().trim_matches('|').split('|').count();
    for (i, l) in lines.iter().enumerate().skip(1) {
        if l.starts_with("|---") {
            assert_eq!(cells(l), cells(lines[i - 1]), "table at line {i}: {} under {}", l, lines[i - 1]);
        }
    }

    let all = &r["summary"]["all"];
    let f = |stage: &str, metric: &str| num(all, &[stage, metric]);
    println!("summary: {all:#}");
    // The floors of README.md's "Evaluation" section.
    // Measured 0.696 with the placement after refining (0.691 before it), 0.690 with the placement on the hull (0.679 before it; 0.685 before the hull-guided reach, 0.691 before the tone term on
    // Korean and Arabic, 0.705 before the cell term, both of which trade hull for legible glyphs).
    assert!(f("refined", "hull_iou") >= 0.67, "final hull IoU {}", f("refined", "hull_iou"));
    assert!(f("refined", "hull_iou") >= f("baseline", "hull_iou") + 0.25, "shaping moves toward the object");
    assert!(f("refined", "hull_iou") >= f("global", "hull_iou") - 0.03, "refinement keeps the shape");
    // The local level brings in the silhouette's parts: its gain over the same candidate
    // before refining, averaged over the entries (measured +0.013 with the hull-guided
    // reach at these 150 iterations, +0.004 before; +0.012 with the placement on the hull,
    // +0.009 before it; +0.019 with the placement after refining, +0.011 before it).
    let entries = r["entries"].as_array().unwrap();
    let gain = entries.iter().map(|e| num(e, &["arrangement", "local_gain"])).sum::<f64>() / entries.len() as f64;
    assert!(gain >= 0.012, "local gain {gain:+.3}");
    // Ranking by legibility: PP-OCR reads the final SHARK, 鲨鱼 and うさぎ (measured 3 of 3).
    assert!(f("refined", "ppocr_exact") >= 0.66, "PP-OCR reads the final words: {}", f("refined", "ppocr_exact"));
    assert!(f("refined", "ppocr_char_accuracy") >= 0.9, "PP-OCR char accuracy {}", f("refined", "ppocr_char_accuracy"));
    // Tesseract, which the pipeline does not use (measured 0.54 with the word kept on its
    // canvas, 고양이 read '화|'; 0.61 with the hull-guided reach, うさぎ 0.50 -> 0.20; 0.67
    // with the tone term on Korean and Arabic: 고양이 and جمل; 0.53 before it, 0.38 before
    // the cell term, 0.33 before the part balance).
    assert!(
        f("refined", "tesseract_char_accuracy") >= 0.50,
        "tesseract char {}",
        f("refined", "tesseract_char_accuracy")
    );
    // The same read at five sizes, the steadier figure (measured 0.51 with the placement on
    // the hull, 0.55 before it: 鲨鱼 0.50 -> 0.30; うさぎ read 'ラ<さぎぎ' at 0.8×,
    // 'レイニー ゴ' at 0.6×).
    assert!(
        f("refined", "tesseract_scaled_char_accuracy") >= 0.45,
        "tesseract char at five sizes {}",
        f("refined", "tesseract_scaled_char_accuracy")
    );
    // Each glyph near its undeformed self in the recognizer's features (measured 0.18).
    assert!(f("refined", "feature_distance") <= 0.25);
    // The recognizers themselves: the undeformed words are read.
    assert!(f("baseline", "ppocr_char_accuracy") >= 0.8);
    assert!(f("baseline", "tesseract_char_accuracy") >= 0.6);
    assert!(f("baseline", "tesseract_scaled_char_accuracy") >= 0.6, "measured 0.71");
    assert!(f("baseline", "feature_distance") < 1e-3);
    for e in entries {
        let word = e["entry"]["word"].as_str().unwrap();
        // جمل, typeset as one joined run on a horizontal row: measured 0.609, then 0.550
        // with the part balance holding the run's letters at one zoom (tesseract reads it
        // better: 0.33 -> 0.67), 0.544 with the tone term (read exactly), 0.511 with the word
        // kept on its canvas, 0.498 with the per-point steps smoothed (at these 150
        // iterations no refinement beat its global candidate, 0.498; 0.543 in the full eval),
        // 0.502 with the placement on the hull.
        assert!(num(e, &["refined", "hull_iou"]) >= 0.48, "{word}: {}", e["refined"]);
        assert!(num(e, &["times", "total_ms"]) > 0.0);
        // Letters stay upright (measured at most 6°), their strokes unsheared (leaning at
        // most 7°), and apart (at least 1.4 px at 256²).
        assert!(num(e, &["arrangement", "final_max_tilt"]) <= 30.0, "{word}: {}", e["arrangement"]);
        assert!(num(e, &["arrangement", "final_max_lean"]) <= 30.0, "{word}: {}", e["arrangement"]);
        if let Some(gap) = e["arrangement"]["final_min_gap"].as_f64() {
            assert!(gap >= 1.0, "{word}: neighbours {gap} px apart");
        }
        // No final piles its glyphs on each other: a result with crossings ranks below
        // every one without.
        assert_eq!(num(e, &["arrangement", "final_crossings"]), 0.0, "{word}: {}", e["arrangement"]);
        // No glyph starved: the smallest at 0.77 of the word's scale or more (0.73 without
        // the size term).
        let smallest = num(e, &["arrangement", "final_smallest"]);
        assert!(smallest >= 0.65, "{word}: smallest glyph at {smallest:.2} of the word's scale");
    }
    // The candidates are not one picture: the glyphs' centres move between them
    // (measured 0.068 of the canvas on average; 0 would be 8 copies).
    let spread = entries.iter().map(|e| num(e, &["arrangement", "spread"])).sum::<f64>() / entries.len() as f64;
    assert!(spread >= 0.04, "candidate spread {spread}");
}

/// Long words in compact objects (eval/long-suite.toml) start over lines and read:
/// `mst eval --quick` measured final hull 0.850 / 0.835 / 0.799 / 0.817 (0.599 / 0.561 /
/// 0.756 / 0.577 on one row), ELEPHANT and PENGUIN read exactly by PP-OCR (PENGUIN read
/// RENGUN on one row), tesseract at five sizes 0.63 on average (0.08 on one row).
#[test]
fn long_words_read_over_lines() {
    let Some((_dir, _, r)) = quick_eval("eval/long-suite.toml") else { return };
    let entries = r["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 4);
    for e in entries {
        let word = e["entry"]["word"].as_str().unwrap();
        assert!(num(e, &["refined", "hull_iou"]) >= 0.72, "{word}: {}", e["refined"]);
        if e["entry"]["language"] == "english" {
            assert_eq!(e["refined"]["ppocr"]["exact"], Value::Bool(true), "{word}: {}", e["refined"]["ppocr"]);
        }
    }
    let scaled = entries.iter().map(|e| num(e, &["refined", "tesseract_scaled", "char_accuracy"])).sum::<f64>()
        / entries.len() as f64;
    assert!(scaled >= 0.45, "tesseract char at five sizes {scaled:.2}");
}

/// Runs a command that must fail before anything is written.
fn refused(args: &[&str], out: &Path) -> String {
    let o = mst(args);
    assert!(!o.status.success(), "{args:?} should fail");
    assert!(!out.exists(), "a refused eval writes nothing");
    String::from_utf8_lossy(&o.stderr).trim().to_string()
}

#[test]
fn bad_suites_and_mask_folders_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    let o = out.to_str().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[entry]]\nword = \"CAT\"\nlanguage = \"klingon\"\nconcept = \"cat\"\n").unwrap();
    let e = refused(&["eval", "--suite", bad.to_str().unwrap(), "--out", o], &out);
    assert!(e.starts_with("error: ") && e.contains("klingon") && e.lines().count() == 1, "{e}");

    let uncovered = dir.path().join("uncovered.toml");
    std::fs::write(&uncovered, "[[entry]]\nword = \"A\u{10FFFD}\"\nlanguage = \"english\"\nconcept = \"cat\"\n")
        .unwrap();
    let e = refused(&["eval", "--suite", uncovered.to_str().unwrap(), "--out", o], &out);
    assert!(e.contains("suite entry") && e.contains("U+10FFFD"), "{e}");

    let masks = dir.path().join("masks");
    std::fs::create_dir(&masks).unwrap();
    let e = refused(&["eval", "--masks", masks.to_str().unwrap(), "--out", o], &out);
    assert!(e.contains("no mask for any concept") && e.contains("shark, cat, rabbit, camel, horse, bird"), "{e}");

    let e = refused(&["eval", "--language", "klingon", "--out", o], &out);
    assert!(e.contains("klingon"), "{e}");
    let e = refused(&["eval", "--quick", "--top", "9", "--out", o], &out);
    assert!(e.contains("--top"), "{e}");
}

#[test]
fn ablation_refines_each_variant_and_reads_it_back() {
    if !readers_installed() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("one.toml");
    std::fs::write(&suite, "[[entry]]\nword = \"SHARK\"\nlanguage = \"english\"\nconcept = \"shark\"\n").unwrap();
    let out = dir.path().join("ablation");
    let o =
        mst(&["ablate", "--quick", "--seeds", "2", "--suite", suite.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("ablation.md")).unwrap();
    assert!(md.contains("| SHARK | PP-OCR |") && md.contains("no collision"), "{md}");
    let r: Value = serde_json::from_slice(&std::fs::read(out.join("ablation.json")).unwrap()).unwrap();
    let seeds = r["rows"][0]["seeds"].as_array().unwrap();
    assert_eq!(seeds.len(), 2);
    for s in seeds {
        let variants = s["refined"].as_array().unwrap();
        assert_eq!(variants.len(), 4, "all terms, no OCR, no collision, no ARAP");
        // The refinement keeps the shape, whichever term is off.
        for v in variants {
            assert!(num(v, &["hull_iou"]) >= num(s, &["global_hull_iou"]) - 0.05, "{v}");
        }
    }
    assert_eq!(r["local"]["ocr"], true);
}
