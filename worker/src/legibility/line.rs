//! A result as a text line a recognizer can take: black on white, a set
//! line height, vertical words set out left to right.
//!
//! A word laid along a row is read as drawn. Glyphs stay upright in every
//! layout, so a word laid top to bottom is a column of upright characters;
//! line recognizers read rows, so the column's glyphs are set side by side
//! in reading order — what a reader's eye does. (Straight cuts between
//! glyph centres were tried first: deformed glyphs reach past their
//! neighbours' centres and were cut apart.)

use crate::geom::{Outline, Rect, Vec2};
use image::{GrayImage, Luma};
use tiny_skia::{Color, FillRule, Paint, Pixmap, Transform};

/// Mean glyph height in the line image, pixels.
pub const GLYPH_PX: f32 = 64.0;

/// The glyphs (in reading order) as one text line.
pub fn line_image(glyphs: &[&Outline], rtl: bool) -> GrayImage {
    let boxes: Vec<Rect> = glyphs.iter().map(|o| o.bbox()).filter(|b| !b.is_empty()).collect();
    if boxes.is_empty() {
        return GrayImage::from_pixel(1, 1, Luma([255]));
    }
    let mean_h = boxes.iter().map(|b| b.size().y).sum::<f32>() / boxes.len() as f32;
    let k = GLYPH_PX / mean_h.max(1e-3);
    let margin = 0.25 * GLYPH_PX;
    let all = boxes.iter().fold(Rect::EMPTY, |a, b| a.union(*b));
    let to_image = |p: Vec2| (p - all.min) * k + Vec2::splat(margin);
    let word = render(glyphs, to_image, (all.size() * k + Vec2::splat(2.0 * margin)).ceil());
    let (first, last) = (boxes[0].center(), boxes[boxes.len() - 1].center());
    let vertical = (last.y - first.y).abs() > (last.x - first.x).abs();
    if !vertical {
        return pad(&crop_to_ink(&word, 0, word.height()), margin as u32);
    }
    // Each glyph alone, in reading order (top to bottom), left to right.
    let size = (all.size() * k + Vec2::splat(2.0 * margin)).ceil();
    let mut parts: Vec<GrayImage> = glyphs
        .iter()
        .map(|g| render(std::slice::from_ref(g), to_image, size))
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
    let (first, last) = (inked[0].center(), inked[inked.len() - 1].center());
    if (last.y - first.y).abs() <= (last.x - first.x).abs() {
        return LineLayout {
            origin: vec![all.min; n],
            offset: vec![margin; n],
            scale: k,
            size: all.size() * k + 2.0 * margin,
        };
    }
    // A column: side by side in reading order, centred on one row.
    let height = inked.iter().map(|b| b.size().y * k).fold(0.0, f32::max);
    let gap = 0.2 * GLYPH_PX;
    let mut order: Vec<usize> = (0..n).collect();
    if rtl {
        order.reverse();
    }
    let (mut origin, mut offset) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
    let mut x = 0.0;
    for i in order {
        let b = boxes[i];
        if b.is_empty() {
            continue;
        }
        origin[i] = b.min;
        offset[i] = margin + Vec2::new(x, (height - b.size().y * k) / 2.0);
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
