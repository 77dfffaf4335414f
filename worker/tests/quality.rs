//! Regression floors for the global level's quality, on the full default
//! settings (500 iterations at 256×256) with a few candidates. The issue's
//! targets (best of 32) are measured by `mst run`; these floors catch a
//! change that makes results clearly worse.

use mst::candidate::Candidate;
use mst::global::GlobalSettings;
use mst::mask::Mask;
use mst::text::{FontRequest, shape_word};

fn best_of(word: &str, mask: &Mask, k: u64) -> Candidate {
    let w = shape_word(word, None, &FontRequest::Default).unwrap();
    let s = GlobalSettings::default();
    let (ranked, _) = mst::pipeline::global_ranked(&w, mask, &s, 0, k as u32, &|_| {});
    ranked.into_iter().next().unwrap()
}

fn assert_legible_layout(c: &Candidate) {
    for (i, r) in c.report.area_ratios.iter().enumerate() {
        assert!((0.3..=3.0).contains(r), "glyph {i} area ratio {r}");
    }
    for (i, o) in c.report.overlaps.iter().enumerate() {
        assert!(*o <= 0.05, "glyph {i} overlaps a neighbour by IoU {o}");
    }
}

#[test]
fn shark_fills_the_shark() {
    let mask = Mask::builtin("shark", 256).unwrap();
    let c = best_of("SHARK", &mask, 8);
    assert!(c.report.hull_iou >= 0.72, "hull IoU {}", c.report.hull_iou);
    assert_legible_layout(&c);
    // The glyphs fill the silhouette as a whole: the word spans most of the
    // object's length, not a row in its middle.
    let b = c.outlines().fold(mst::geom::Rect::EMPTY, |b, o| b.union(o.bbox()));
    let (lo, hi) = mask.frame.along;
    assert!(b.size().x >= 0.85 * (hi - lo), "word spans {} of {}", b.size().x, hi - lo);
}

#[test]
fn an_unseen_mask_is_filled() {
    // A crescent: nothing like the built-in shapes.
    let img = image::GrayImage::from_fn(320, 320, |x, y| {
        let (x, y) = (x as f32, y as f32);
        let outer = (x - 160.0).powi(2) + (y - 160.0).powi(2) < 140.0f32.powi(2);
        let inner = (x - 215.0).powi(2) + (y - 130.0).powi(2) < 110.0f32.powi(2);
        image::Luma([if outer && !inner { 0 } else { 255 }])
    });
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let mask = Mask::from_bytes(&png, 256).unwrap();
    let c = best_of("MOON", &mask, 8);
    assert!(c.report.hull_iou >= 0.6, "hull IoU {}", c.report.hull_iou);
    assert_legible_layout(&c);
}
