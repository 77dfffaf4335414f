//! A result as a text line a recognizer can take: black on white, a set
//! line height, vertical words and words over several lines set out left to
//! right.
//!
//! A word laid along a row is read as drawn. Glyphs stay upright in every
//! layout, so a word laid top to bottom is a column of upright characters;
//! line recognizers read rows, so the column's glyphs are set side by side
//! in reading order — what a reader's eye does. A word broken over lines
//! (the next glyph below the last one's box and back against the reading
//! direction) is read the same way: each line as drawn, the lines side by
//! side. (Straight cuts between glyph centres were tried first: deformed
//! glyphs reach past their neighbours' centres and were cut apart.)

use crate::geom::{Outline, Rect, Vec2};
use image::{GrayImage, Luma};
use tiny_skia::{Color, FillRule, Paint, Pixmap, Transform};

/// Mean glyph height in the line image, pixels.
pub const GLYPH_PX: f32 = 64.0;

/// The glyphs (in reading order) as one text line.
pub fn line_image(glyphs: &[&Outline], rtl: bool) -> GrayImage {
    let all_boxes: Vec<Rect> = glyphs.iter().map(|o| o.bbox()).collect();
    let boxes: Vec<Rect> = all_boxes.iter().copied().filter(|b| !b.is_empty()).collect();
    if boxes.is_empty() {
        return GrayImage::from_pixel(1, 1, Luma([255]));
    }
    let mean_h = boxes.iter().map(|b| b.size().y).sum::<f32>() / boxes.len() as f32;
    let k = GLYPH_PX / mean_h.max(1e-3);
    let margin = 0.25 * GLYPH_PX;
    let all = boxes.iter().fold(Rect::EMPTY, |a, b| a.union(*b));
    let to_image = |p: Vec2| (p - all.min) * k + Vec2::splat(margin);
    let word = render(glyphs, to_image, (all.size() * k + Vec2::splat(2.0 * margin)).ceil());
    let Some(groups) = groups(&all_boxes, rtl) else {
        return pad(&crop_to_ink(&word, 0, word.height()), margin as u32);
    };
    // Each line (a column: each glyph) alone, in reading order, left to right.
    let size = (all.size() * k + Vec2::splat(2.0 * margin)).ceil();
    let mut parts: Vec<GrayImage> = groups
        .iter()
        .map(|r| render(&glyphs[r.clone()], to_image, size))
        .map(|img| {
            let h = img.height();
            crop_to_ink(&img, 0, h)
        })
        .collect();
    if rtl {
        parts.reverse();
    }
    pad(&side_by_side(&parts, (0.2 * GLYPH_PX) as u32), margin as u32)
}

/// How the word is set out for reading: `None` when it reads as drawn (one
/// row), else its groups in reading order, each set as drawn and the groups
/// side by side: one glyph each for a column (its first and last glyph
/// farther apart down than across), one line each for a word broken over
/// lines (a break where the next glyph's centre lies below the last one's
/// box and behind its centre in the reading direction: the next line starts
/// back at the margin). Glyphs without ink join the group
/// before them.
fn groups(boxes: &[Rect], rtl: bool) -> Option<Vec<std::ops::Range<usize>>> {
    let inked: Vec<usize> = (0..boxes.len()).filter(|&i| !boxes[i].is_empty()).collect();
    let (&first, &last) = (inked.first()?, inked.last()?);
    let (a, z) = (boxes[first].center(), boxes[last].center());
    if (z.y - a.y).abs() > (z.x - a.x).abs() {
        return Some((0..boxes.len()).map(|i| i..i + 1).collect());
    }
    // Rows: a break goes back across the page (LTR: to the left; RTL: to the right)
    // and down past the last glyph.
    let mut out = Vec::new();
    let mut start = 0;
    for w in inked.windows(2) {
        let (p, q) = (boxes[w[0]], boxes[w[1]]);
        let back = if rtl { q.center().x > p.center().x } else { q.center().x < p.center().x };
        if back && q.center().y > p.max.y {
            out.push(start..w[1]);
            start = w[1];
        }
    }
    if out.is_empty() {
        return None;
    }
    out.push(start..boxes.len());
    Some(out)
}

/// Where [`line_image`] sets each glyph, by the glyphs' boxes (the image
/// crops to the ink, which the boxes hold): glyph i's point p lands at
/// `(p − origin[i]) · scale + offset[i]` in an image of `size`.
#[derive(Clone, Debug, PartialEq)]
pub struct LineLayout {
    pub origin: Vec<Vec2>,
    pub offset: Vec<Vec2>,
    pub scale: f32,
    pub size: Vec2,
}

/// [`line_image`]'s layout for glyphs with boxes `boxes` (reading order).
pub fn line_layout(boxes: &[Rect], rtl: bool) -> LineLayout {
    let inked: Vec<Rect> = boxes.iter().copied().filter(|b| !b.is_empty()).collect();
    let n = boxes.len();
    if inked.is_empty() {
        return LineLayout { origin: vec![Vec2::ZERO; n], offset: vec![Vec2::ZERO; n], scale: 1.0, size: Vec2::ONE };
    }
    let mean_h = inked.iter().map(|b| b.size().y).sum::<f32>() / inked.len() as f32;
    let k = GLYPH_PX / mean_h.max(1e-3);
    let margin = Vec2::splat(0.25 * GLYPH_PX);
    let all = inked.iter().fold(Rect::EMPTY, |a, b| a.union(*b));
    let Some(groups) = groups(boxes, rtl) else {
        return LineLayout {
            origin: vec![all.min; n],
            offset: vec![margin; n],
            scale: k,
            size: all.size() * k + 2.0 * margin,
        };
    };
    // Side by side in reading order, centred on one row.
    let group_box = |r: &std::ops::Range<usize>| {
        boxes[r.clone()].iter().filter(|b| !b.is_empty()).fold(Rect::EMPTY, |a, b| a.union(*b))
    };
    let height = groups.iter().map(|r| group_box(r).size().y * k).fold(0.0, f32::max);
    let gap = 0.2 * GLYPH_PX;
    let mut order = groups;
    if rtl {
        order.reverse();
    }
    let (mut origin, mut offset) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
    let mut x = 0.0;
    for r in order {
        let b = group_box(&r);
        if b.is_empty() {
            continue;
        }
        for i in r {
            origin[i] = b.min;
            offset[i] = margin + Vec2::new(x, (height - b.size().y * k) / 2.0);
        }
        x += b.size().x * k + gap;
    }
    LineLayout { origin, offset, scale: k, size: Vec2::new(x - gap, height) + 2.0 * margin }
}

fn render(glyphs: &[&Outline], to_image: impl Fn(Vec2) -> Vec2 + Copy, size: Vec2) -> GrayImage {
    let (w, h) = (size.x.max(1.0) as u32, size.y.max(1.0) as u32);
    let mut pm = Pixmap::new(w, h).expect("positive size");
    pm.fill(Color::WHITE);
    let mut paint = Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = true;
    for o in glyphs {
        if let Some(path) = o.map(to_image).to_path() {
            pm.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
        }
    }
    GrayImage::from_fn(w, h, |x, y| Luma([pm.pixel(x, y).map_or(255, |p| p.red())]))
}

/// Rows `y0..y1` cropped to the ink in them (a blank band stays 1 pixel).
fn crop_to_ink(img: &GrayImage, y0: u32, y1: u32) -> GrayImage {
    let (mut min, mut max) = ((u32::MAX, u32::MAX), (0, 0));
    for y in y0..y1 {
        for x in 0..img.width() {
            if img.get_pixel(x, y).0[0] < 128 {
                min = (min.0.min(x), min.1.min(y));
                max = (max.0.max(x), max.1.max(y));
            }
        }
    }
    if min.0 == u32::MAX {
        return GrayImage::from_pixel(1, 1, Luma([255]));
    }
    image::imageops::crop_imm(img, min.0, min.1, max.0 - min.0 + 1, max.1 - min.1 + 1).to_image()
}

fn side_by_side(parts: &[GrayImage], gap: u32) -> GrayImage {
    let h = parts.iter().map(|p| p.height()).max().unwrap_or(1);
    let w = parts.iter().map(|p| p.width()).sum::<u32>() + gap * parts.len().saturating_sub(1) as u32;
    let mut out = GrayImage::from_pixel(w.max(1), h, Luma([255]));
    let mut x = 0;
    for p in parts {
        image::imageops::replace(&mut out, p, x as i64, ((h - p.height()) / 2) as i64);
        x += p.width() + gap;
    }
    out
}

fn pad(img: &GrayImage, m: u32) -> GrayImage {
    let mut out = GrayImage::from_pixel(img.width() + 2 * m, img.height() + 2 * m, Luma([255]));
    image::imageops::replace(&mut out, img, m as i64, m as i64);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink_columns(img: &GrayImage) -> Vec<bool> {
        (0..img.width()).map(|x| (0..img.height()).any(|y| img.get_pixel(x, y).0[0] < 128)).collect()
    }

    /// The layout puts each glyph where the image draws it.
    #[test]
    fn the_layout_places_glyphs_where_the_line_image_draws_them() {
        let row = [Outline::square(0.0, 0.0, 10.0), Outline::square(20.0, 2.0, 10.0)];
        let column =
            [Outline::square(10.0, 0.0, 10.0), Outline::square(12.0, 20.0, 6.0), Outline::square(10.0, 40.0, 10.0)];
        for glyphs in [&row[..], &column[..]] {
            let refs: Vec<&Outline> = glyphs.iter().collect();
            let img = line_image(&refs, false);
            let l = line_layout(&glyphs.iter().map(|g| g.bbox()).collect::<Vec<_>>(), false);
            assert!((l.size.x - img.width() as f32).abs() <= 2.0 && (l.size.y - img.height() as f32).abs() <= 2.0);
            for (i, g) in glyphs.iter().enumerate() {
                let c = (g.bbox().center() - l.origin[i]) * l.scale + l.offset[i];
                assert!(img.get_pixel(c.x as u32, c.y as u32).0[0] < 128, "glyph {i}'s centre is ink");
            }
        }
    }

    #[test]
    fn a_column_is_set_out_as_a_row_in_reading_order() {
        // Three glyphs top to bottom, the middle one small.
        let g = [Outline::square(10.0, 0.0, 10.0), Outline::square(12.0, 20.0, 6.0), Outline::square(10.0, 40.0, 10.0)];
        let refs: Vec<&Outline> = g.iter().collect();
        let line = line_image(&refs, false);
        assert!(line.width() > 2 * line.height(), "{}×{}", line.width(), line.height());
        // Three runs of ink, the middle narrower: big, small, big.
        let cols = ink_columns(&line);
        let mut runs = Vec::new();
        let mut n = 0;
        for c in cols.iter().chain([&false]) {
            if *c {
                n += 1;
            } else if n > 0 {
                runs.push(n);
                n = 0;
            }
        }
        assert_eq!(runs.len(), 3, "{runs:?}");
        assert!(runs[1] < runs[0] && runs[1] < runs[2], "{runs:?}");
        // Right to left puts the first glyph last: the same here, by symmetry;
        // a row stays a row.
        let row = [Outline::square(0.0, 0.0, 10.0), Outline::square(20.0, 2.0, 10.0)];
        let refs: Vec<&Outline> = row.iter().collect();
        let img = line_image(&refs, true);
        let expect_w = (30.0 * GLYPH_PX / 10.0) as u32 + 2 * (0.25 * GLYPH_PX) as u32;
        assert!(img.width().abs_diff(expect_w) <= 2, "{} vs {expect_w}", img.width());
    }

    /// A word over two lines (three glyphs, then two below and back at the
    /// left) reads as one line: the first line, then the second to its right.
    #[test]
    fn a_word_over_lines_is_set_out_line_after_line() {
        let g = [
            Outline::square(0.0, 0.0, 10.0),
            Outline::square(12.0, 0.0, 10.0),
            Outline::square(24.0, 0.0, 10.0),
            Outline::square(2.0, 14.0, 10.0),
            Outline::square(14.0, 14.0, 4.0),
        ];
        let refs: Vec<&Outline> = g.iter().collect();
        let boxes: Vec<Rect> = g.iter().map(|o| o.bbox()).collect();
        assert_eq!(groups(&boxes, false), Some(vec![0..3, 3..5]));
        let line = line_image(&refs, false);
        let l = line_layout(&boxes, false);
        assert!((l.size.x - line.width() as f32).abs() <= 2.0 && (l.size.y - line.height() as f32).abs() <= 2.0);
        // One row of glyphs: every centre on the image's middle row, in reading order.
        let centres: Vec<Vec2> = (0..5).map(|i| (boxes[i].center() - l.origin[i]) * l.scale + l.offset[i]).collect();
        for (i, c) in centres.iter().enumerate() {
            assert!(line.get_pixel(c.x as u32, c.y as u32).0[0] < 128, "glyph {i}'s centre is ink");
        }
        assert!(centres.windows(2).all(|w| w[1].x > w[0].x), "{centres:?}");
        assert!(line.width() > 3 * line.height(), "{}×{}", line.width(), line.height());
        // Right to left (the same word mirrored), the first line goes right.
        let mirrored: Vec<Rect> = boxes
            .iter()
            .map(|b| Rect { min: Vec2::new(34.0 - b.max.x, b.min.y), max: Vec2::new(34.0 - b.min.x, b.max.y) })
            .collect();
        assert_eq!(groups(&mirrored, true), Some(vec![0..3, 3..5]));
        let rtl = line_layout(&mirrored, true);
        assert!(rtl.offset[0].x > rtl.offset[3].x);
        // A row, however it waves, stays as drawn.
        let wave: Vec<Rect> =
            (0..5).map(|i| Outline::square(12.0 * i as f32, 6.0 * (i % 2) as f32, 10.0).bbox()).collect();
        assert_eq!(groups(&wave, false), None);
    }

    #[test]
    fn rtl_columns_put_the_first_glyph_on_the_right() {
        let g = [Outline::square(0.0, 0.0, 10.0), Outline::square(2.0, 20.0, 4.0)];
        let refs: Vec<&Outline> = g.iter().collect();
        let line = line_image(&refs, true);
        let cols = ink_columns(&line);
        let first_ink = cols.iter().position(|c| *c).unwrap();
        let ink_h = |x: u32| (0..line.height()).filter(|&y| line.get_pixel(x, y).0[0] < 128).count();
        // The small (second) glyph comes first from the left.
        assert!(ink_h(first_ink as u32 + 1) < 40, "{}", ink_h(first_ink as u32 + 1));
    }
}
