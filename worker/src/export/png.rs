//! PNG previews: black glyphs on white, at any size.

use crate::candidate::Candidate;
use tiny_skia::{Color, FillRule, Paint, Pixmap, Transform};

/// Renders `c` into a `size`×`size` pixmap, optionally over a tinted mask.
pub fn render(c: &Candidate, size: u32, mask: Option<&[u8]>) -> Pixmap {
    let mut pm = Pixmap::new(size, size).expect("positive size");
    pm.fill(Color::WHITE);
    let k = size as f32 / c.canvas as f32;
    if let Some(m) = mask {
        let mut paint = Paint::default();
        paint.set_color_rgba8(255, 205, 160, 255);
        for y in 0..c.canvas {
            for x in 0..c.canvas {
                if m[(y * c.canvas + x) as usize] != 0
                    && let Some(r) = tiny_skia::Rect::from_xywh(x as f32 * k, y as f32 * k, k, k)
                {
                    pm.fill_rect(r, &paint, Transform::identity(), None);
                }
            }
        }
    }
    let mut paint = Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = true;
    for g in &c.glyphs {
        if let Some(path) = g.outline.to_path() {
            pm.fill_path(&path, &paint, FillRule::Winding, Transform::from_scale(k, k), None);
        }
    }
    pm
}

/// Like [`render`], each glyph in its own colour: shows which glyph went where.
pub fn render_colored(c: &Candidate, size: u32) -> Pixmap {
    const HUES: [[u8; 3]; 6] =
        [[214, 39, 40], [31, 119, 180], [44, 160, 44], [148, 103, 189], [255, 127, 14], [23, 190, 207]];
    let mut pm = Pixmap::new(size, size).expect("positive size");
    pm.fill(Color::WHITE);
    let k = size as f32 / c.canvas as f32;
    for (i, g) in c.glyphs.iter().enumerate() {
        let [r, gg, b] = HUES[i % HUES.len()];
        let mut paint = Paint::default();
        paint.set_color_rgba8(r, gg, b, 200);
        paint.anti_alias = true;
        if let Some(path) = g.outline.to_path() {
            pm.fill_path(&path, &paint, FillRule::Winding, Transform::from_scale(k, k), None);
        }
    }
    pm
}

/// The candidate as a `size`² PNG, black on white.
pub fn png(c: &Candidate, size: u32) -> Vec<u8> {
    render(c, size, None).encode_png().unwrap_or_default()
}
