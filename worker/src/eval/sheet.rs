//! One contact sheet per language: a row per entry, its mask, then the
//! baseline, the best global and the best final result over the mask, each
//! labelled with its hull IoU and what the readers made of it.

use super::{EntryResult, Scores};
use crate::export::{Label, render};
use tiny_skia::{Color, Paint, Pixmap, PixmapPaint, Rect, Transform};

const COLUMNS: u32 = 4;

/// The sheet as PNG (entries without kept results are skipped).
pub fn language_sheet(results: &[&EntryResult], cell: u32) -> Vec<u8> {
    let rows: Vec<_> = results.iter().filter_map(|r| r.results.as_ref().map(|k| (*r, k))).collect();
    let label_h = (cell / 9).max(12);
    let pad = 6;
    let w = COLUMNS * (cell + pad) + pad;
    let h = rows.len().max(1) as u32 * (cell + label_h + pad) + pad;
    let Some(mut sheet) = Pixmap::new(w, h) else { return Vec::new() };
    sheet.fill(Color::from_rgba8(238, 238, 238, 255));
    for (row, (r, kept)) in rows.iter().enumerate() {
        let y = pad + row as u32 * (cell + label_h + pad);
        let mask_tile = mask_tile(&kept.mask.data, kept.mask.size, cell);
        let tiles = [
            (mask_tile, format!("{} mask", r.entry.concept)),
            (render(&kept.baseline, cell, Some(&kept.mask.data)), label("baseline", &r.baseline)),
            (render(&kept.global, cell, Some(&kept.mask.data)), label("global", &r.global)),
            (render(&kept.refined, cell, Some(&kept.mask.data)), label("final", &r.refined)),
        ];
        for (col, (tile, text)) in tiles.iter().enumerate() {
            let x = pad + col as u32 * (cell + pad);
            sheet.draw_pixmap(x as i32, y as i32, tile.as_ref(), &PixmapPaint::default(), Transform::identity(), None);
            let mut p = Paint::default();
            p.set_color_rgba8(255, 255, 255, 255);
            if let Some(rect) = Rect::from_xywh(x as f32, (y + cell) as f32, cell as f32, label_h as f32) {
                sheet.fill_rect(rect, &p, Transform::identity(), None);
            }
            let baseline_y = (y + cell + label_h) as f32 - label_h as f32 * 0.22;
            Label::draw(&mut sheet, text, x as f32 + 3.0, baseline_y, label_h as f32 * 0.78, [20, 20, 20]);
        }
    }
    sheet.encode_png().unwrap_or_default()
}

/// Every entry's final result beside its mask, `pairs` pairs a row: the
/// picture of what the engine makes by default (the README's examples).
pub fn finals_sheet(results: &[EntryResult], cell: u32, pairs: u32) -> Vec<u8> {
    let kept: Vec<_> = results.iter().filter_map(|r| r.results.as_ref().map(|k| (r, k))).collect();
    let label_h = (cell / 8).max(12);
    let pad = 6;
    let rows = (kept.len() as u32).div_ceil(pairs.max(1)).max(1);
    let w = pairs * (2 * cell + 3 * pad) + pad;
    let h = rows * (cell + label_h + pad) + pad;
    let Some(mut sheet) = Pixmap::new(w, h) else { return Vec::new() };
    sheet.fill(Color::from_rgba8(238, 238, 238, 255));
    for (i, (r, k)) in kept.iter().enumerate() {
        let (col, row) = (i as u32 % pairs, i as u32 / pairs);
        let x = pad + col * (2 * cell + 3 * pad);
        let y = pad + row * (cell + label_h + pad);
        let tiles = [mask_tile(&k.mask.data, k.mask.size, cell), render(&k.refined, cell, None)];
        for (j, tile) in tiles.iter().enumerate() {
            let tx = x + j as u32 * (cell + pad);
            sheet.draw_pixmap(tx as i32, y as i32, tile.as_ref(), &PixmapPaint::default(), Transform::identity(), None);
        }
        let mut p = Paint::default();
        p.set_color_rgba8(255, 255, 255, 255);
        if let Some(rect) = Rect::from_xywh(x as f32, (y + cell) as f32, (2 * cell + pad) as f32, label_h as f32) {
            sheet.fill_rect(rect, &p, Transform::identity(), None);
        }
        // The label font is Latin: name the concept and language, not the word.
        let text = format!("{} {} · IoU {:.2}", r.entry.language.name(), r.entry.concept, r.refined.hull_iou);
        let baseline_y = (y + cell + label_h) as f32 - label_h as f32 * 0.22;
        Label::draw(&mut sheet, &text, x as f32 + 3.0, baseline_y, label_h as f32 * 0.78, [20, 20, 20]);
    }
    sheet.encode_png().unwrap_or_default()
}

/// "final IoU 0.78 P+ T-": hull IoU, then PP-OCR (P) and tesseract (T)
/// exact (+) or not (−); no P where PP-OCR does not read the script.
fn label(kind: &str, s: &Scores) -> String {
    let mark = |ok: bool| if ok { '+' } else { '-' };
    let pp = s.ppocr.as_ref().map_or(String::new(), |r| format!(" P{}", mark(r.exact)));
    format!("{kind} IoU {:.2}{pp} T{}", s.hull_iou, mark(s.tesseract.exact))
}

fn mask_tile(mask: &[u8], size: u32, cell: u32) -> Pixmap {
    let mut pm = Pixmap::new(cell, cell).expect("positive size");
    pm.fill(Color::WHITE);
    let k = cell as f32 / size as f32;
    let mut paint = Paint::default();
    paint.set_color_rgba8(60, 60, 60, 255);
    for y in 0..size {
        for x in 0..size {
            if mask[(y * size + x) as usize] != 0
                && let Some(r) = Rect::from_xywh(x as f32 * k, y as f32 * k, k.max(1.0), k.max(1.0))
            {
                pm.fill_rect(r, &paint, Transform::identity(), None);
            }
        }
    }
    pm
}
