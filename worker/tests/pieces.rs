//! A mask in several pieces: the word is laid across all of them (issue 12).

use mst::candidate::Candidate;
use mst::geom::Outline;
use mst::global::GlobalSettings;
use mst::mask::Mask;
use mst::text::{FontRequest, shape_word};

/// Filled black discs `(cx, cy, r)` on white, as an uploaded PNG.
fn discs_png(w: u32, h: u32, discs: &[(f32, f32, f32)]) -> Vec<u8> {
    let img = image::GrayImage::from_fn(w, h, |x, y| {
        let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
        let inside = discs.iter().any(|&(cx, cy, r)| (x - cx).powi(2) + (y - cy).powi(2) < r * r);
        image::Luma([if inside { 0 } else { 255 }])
    });
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    png
}

fn best_of(word: &str, mask: &Mask, k: u32, iterations: u32) -> Candidate {
    let w = shape_word(word, None, &FontRequest::Default).unwrap();
    let s = GlobalSettings { iterations, ..GlobalSettings::default() };
    let (ranked, _) = mst::pipeline::global_ranked(&w, mask, &s, 0, k, &|_| {});
    ranked.into_iter().next().unwrap()
}

/// Whether piece `p` has object within `r` pixels of `q`.
fn near(p: &Mask, q: mst::geom::Vec2, r: i32) -> bool {
    (-r..=r).any(|dy| {
        (-r..=r).any(|dx| {
            let (x, y) = (q.x as i32 + dx, q.y as i32 + dy);
            dx * dx + dy * dy <= r * r && x >= 0 && y >= 0 && p.get(x as u32, y as u32)
        })
    })
}

/// The share of the glyph's outline samples on each of `pieces` (within 3 px of it:
/// a glyph that fills its piece has its outline on the piece's edge).
fn shares(o: &Outline, pieces: &[Mask]) -> Vec<f32> {
    let pts: Vec<_> = o.contours.iter().flat_map(|c| c.sample_spaced(1.0)).collect();
    pieces.iter().map(|p| pts.iter().filter(|&&q| near(p, q, 3)).count() as f32 / pts.len().max(1) as f32).collect()
}

/// The piece (index into `pieces`) holding most of each glyph, and that share.
fn homes(c: &Candidate, pieces: &[Mask]) -> Vec<(usize, f32)> {
    c.outlines()
        .map(|o| {
            let s = shares(o, pieces);
            (0..s.len()).map(|k| (k, s[k])).max_by(|a, b| a.1.total_cmp(&b.1)).unwrap()
        })
        .collect()
}

#[test]
fn two_discs_get_the_word_in_both() {
    let mask = Mask::from_bytes(&discs_png(600, 300, &[(150.0, 150.0, 120.0), (450.0, 150.0, 120.0)]), 256).unwrap();
    let mut pieces = mask.pieces();
    assert_eq!(pieces.len(), 2);
    pieces.sort_by(|a, b| a.frame.centre.x.total_cmp(&b.frame.centre.x));
    let c = best_of("HELLO", &mask, 4, 500);
    let homes = homes(&c, &pieces);
    // Reading order left to right, split by area (3 + 2), each glyph in one disc
    // (none of its outline on the other; some may stick out past its disc's curve).
    assert_eq!(homes.iter().map(|h| h.0).collect::<Vec<_>>(), [0, 0, 0, 1, 1], "{homes:?}");
    for (i, o) in c.outlines().enumerate() {
        let s = shares(o, &pieces);
        assert!(s[homes[i].0] >= 0.6 && s[1 - homes[i].0] == 0.0, "glyph {i}: {s:?} of its outline on each disc");
    }
    let p = c.report.pieces.expect("the candidate says how the pieces were used");
    assert_eq!((p.used, p.left_out, p.dropped_specks), (2, 0, 0));
    assert!(c.report.hull_iou >= 0.8, "hull IoU {} against the pair", c.report.hull_iou);
    // One hull over both discs would bridge the gap (the column between them)
    // and score lower; the union of per-piece hulls does not. Shown on a
    // square in each disc, by its inner edge (a candidate's glyphs may stick
    // out past their disc's curve into the column).
    let n = mask.size;
    let gap = |m: &[u8]| (0..n).filter(|&y| m[(y * n + n / 2) as usize] == 1).count();
    assert!((0..n).all(|y| !mask.get(n / 2, y)), "the discs are apart");
    let squares: Vec<Outline> = pieces
        .iter()
        .map(|p| {
            let c = p.frame.centre;
            let toward_gap = if c.x < n as f32 / 2.0 { 0.0 } else { -30.0 };
            Outline::square(c.x + toward_gap, c.y - 15.0, 30.0)
        })
        .collect();
    let (one, union) =
        (gap(&mst::metric::hull_mask_of(squares.iter(), n)), gap(&mst::metric::hull_mask_in(squares.iter(), &mask)));
    assert!(one > 0, "one hull bridges the gap");
    assert_eq!(union, 0, "the union of per-piece hulls does not");
}

#[test]
fn more_pieces_than_glyphs_leave_the_smallest_out() {
    let mask = Mask::from_bytes(
        &discs_png(700, 300, &[(120.0, 150.0, 100.0), (350.0, 150.0, 60.0), (580.0, 150.0, 110.0)]),
        256,
    )
    .unwrap();
    let mut pieces = mask.pieces();
    assert_eq!(pieces.len(), 3);
    pieces.sort_by(|a, b| a.frame.centre.x.total_cmp(&b.frame.centre.x));
    let c = best_of("OK", &mask, 1, 60);
    let p = c.report.pieces.unwrap();
    assert_eq!((p.used, p.left_out), (2, 1));
    // O in the left disc, K in the right one; the small middle disc is left out.
    assert_eq!(homes(&c, &pieces).iter().map(|h| h.0).collect::<Vec<_>>(), [0, 2]);
}

#[test]
fn a_right_to_left_word_starts_in_the_right_piece() {
    let mask = Mask::from_bytes(&discs_png(600, 300, &[(150.0, 150.0, 120.0), (450.0, 150.0, 120.0)]), 256).unwrap();
    let mut pieces = mask.pieces();
    pieces.sort_by(|a, b| a.frame.centre.x.total_cmp(&b.frame.centre.x));
    // دار: three glyphs (none of its letters joins the next), read right to left.
    let w = shape_word("دار", None, &FontRequest::Default).unwrap();
    assert_eq!((w.rtl, w.glyphs.len(), w.glyphs[0].text.as_str()), (true, 3, "د"));
    let c = best_of("دار", &mask, 1, 60);
    let homes: Vec<usize> = homes(&c, &pieces).iter().map(|h| h.0).collect();
    assert_eq!(homes, [1, 1, 0], "the first letter (د) in the right disc");
}

#[test]
fn a_one_piece_mask_reports_nothing_new() {
    let mask = Mask::builtin("fish", 256).unwrap();
    assert_eq!(mask.pieces().len(), 1);
    let c = best_of("FISH", &mask, 1, 20);
    assert_eq!(c.report.pieces, None);
    // The hull is the one hull over the whole word, as before pieces existed.
    let one = mst::metric::hull_mask_of(c.outlines(), mask.size);
    assert_eq!(mst::metric::hull_mask_in(c.outlines(), &mask), one);
}
