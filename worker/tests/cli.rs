//! The `mst` binary as a user meets it: a good run writes everything it
//! promises; every bad input is one clear line on stderr, a non-zero exit,
//! and no output folder.

use std::path::Path;
use std::process::{Command, Output};

fn mst(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mst")).args(args).output().expect("mst runs")
}

/// Runs a command that must fail; returns its one-line error message.
fn fails(args: &[&str], out: &Path) -> String {
    let o = mst(args);
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(err.lines().count(), 1, "one line, got: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(!out.exists(), "a failed run leaves no output folder");
    err
}

fn png(path: &Path, size: u32, draw: impl Fn(u32, u32) -> bool) {
    let img = image::GrayImage::from_fn(size, size, |x, y| image::Luma([if draw(x, y) { 0 } else { 255 }]));
    img.save(path).unwrap();
}

#[test]
fn run_writes_candidates_sheet_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = mst(&[
        "run",
        "--word",
        "SHARK",
        "--shape",
        "shark",
        "--candidates",
        "4",
        "--top",
        "2",
        "--iterations",
        "60",
        "--local-iterations",
        "60",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["mask.png", "sheet.png", "best.svg", "best.png", "best-refined.png", "report.json"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let cands = report["candidates"].as_array().unwrap();
    assert_eq!(cands.len(), 4);
    assert_eq!(cands.iter().filter(|c| c["top"] == true).count(), 2);
    let ious: Vec<f64> = cands.iter().map(|c| c["hull_iou"].as_f64().unwrap()).collect();
    assert!(ious.windows(2).all(|w| w[0] >= w[1]), "ranked by hull IoU: {ious:?}");
    assert_eq!(cands[0]["area_ratios"].as_array().unwrap().len(), 5);
    assert!(!cands[0]["losses"].as_array().unwrap().is_empty());
    let svg = std::fs::read_to_string(out.join("best.svg")).unwrap();
    assert_eq!(svg.matches("<path").count(), 5);
    for ch in ["S", "H", "A", "R", "K"] {
        assert!(svg.contains(&format!("data-char=\"{ch}\"")), "glyph {ch} in the SVG");
    }
    for c in cands {
        assert!(out.join(c["svg"].as_str().unwrap()).is_file());
        assert!(out.join(c["png"].as_str().unwrap()).is_file());
    }
    // The top 2 were refined at the local level, every term recorded.
    let refined = report["refined"].as_array().unwrap();
    assert_eq!(refined.len(), 2);
    for r in refined {
        assert!(out.join(r["png"].as_str().unwrap()).is_file());
        let l = &r["local"];
        assert!(["on", "unavailable"].contains(&l["ocr"].as_str().unwrap()), "{l}");
        let last = l["losses"].as_array().unwrap().last().unwrap().clone();
        for k in ["guide", "ocr", "collision_self", "collision_inter", "arap", "total"] {
            assert!(last[k].is_number(), "{k} recorded");
        }
        assert!(l["intersections_after"]["glyph_crossings"].is_number());
    }
}

#[test]
fn bad_words_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    // A private-use code point of plane 16: no font covers it.
    let e = fails(&["run", "--word", "A\u{10FFFD}", "--shape", "shark", "--out", o], &out);
    assert!(e.contains("U+10FFFD") && e.contains("not covered"), "{e}");
    let e = fails(&["run", "--word", "", "--shape", "shark", "--out", o], &out);
    assert!(e.contains("empty"), "{e}");
    let e = fails(&["run", "--word", "   ", "--shape", "shark", "--out", o], &out);
    assert!(e.contains("empty"), "{e}");
    let e = fails(&["run", "--word", "ABCDEFGHIJKLM", "--shape", "shark", "--out", o], &out);
    assert!(e.contains("13") && e.contains("12"), "{e}");
}

#[test]
fn bad_shapes_and_masks_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let e = fails(&["run", "--word", "SHARK", "--shape", "sharc", "--out", o], &out);
    assert!(e.contains("sharc") && e.contains("shark"), "suggests the close name: {e}");

    let text = dir.path().join("notes.png");
    std::fs::write(&text, "this is not an image").unwrap();
    let e = fails(&["run", "--word", "SHARK", "--mask", text.to_str().unwrap(), "--out", o], &out);
    assert!(e.to_lowercase().contains("image"), "{e}");

    let missing = dir.path().join("missing.png");
    let e = fails(&["run", "--word", "SHARK", "--mask", missing.to_str().unwrap(), "--out", o], &out);
    assert!(e.contains("missing.png"), "{e}");

    let empty = dir.path().join("empty.png");
    png(&empty, 200, |_, _| false);
    let e = fails(&["run", "--word", "SHARK", "--mask", empty.to_str().unwrap(), "--out", o], &out);
    assert!(e.to_lowercase().contains("empty") || e.contains("no object"), "{e}");

    let tiny = dir.path().join("tiny.png");
    png(&tiny, 200, |x, y| (100..105).contains(&x) && (100..105).contains(&y));
    let e = fails(&["run", "--word", "SHARK", "--mask", tiny.to_str().unwrap(), "--out", o], &out);
    assert!(e.contains('%'), "says how small: {e}");

    let e = fails(&["run", "--word", "SHARK", "--shape", "shark", "--candidates", "4", "--top", "9", "--out", o], &out);
    assert!(e.contains("--top"), "{e}");
}

#[test]
fn an_uploaded_mask_the_engine_has_never_seen_works() {
    let dir = tempfile::tempdir().unwrap();
    let mask = dir.path().join("lens.png");
    // A lens shape: the intersection of two discs.
    png(&mask, 300, |x, y| {
        let (x, y) = (x as f32, y as f32);
        (x - 110.0).powi(2) + (y - 150.0).powi(2) < 120.0f32.powi(2)
            && (x - 190.0).powi(2) + (y - 150.0).powi(2) < 120.0f32.powi(2)
    });
    let out = dir.path().join("out");
    let o = mst(&[
        "run",
        "--word",
        "EYE",
        "--mask",
        mask.to_str().unwrap(),
        "--candidates",
        "2",
        "--iterations",
        "80",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("mask.png").is_file());
}

#[test]
fn shapes_lists_the_library() {
    let o = mst(&["shapes"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.lines().count() >= 40);
    for name in ["shark", "cat", "rabbit", "camel", "horse", "tree", "cup"] {
        assert!(s.lines().any(|l| l.starts_with(name)), "{name} listed");
    }
}
