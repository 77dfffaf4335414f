//! Contact sheets: candidates side by side, ranked, each over its mask and
//! labelled with its rank and score.

use super::{Label, render};
use crate::candidate::Candidate;
use tiny_skia::{Color, Paint, Pixmap, PixmapPaint, Rect, Transform};

/// One cell of a sheet.
pub struct SheetEntry<'a> {
    /// What the cell draws.
    pub candidate: &'a Candidate,
    /// The caption under it.
    pub label: String,
    /// Drawn with a coloured frame (e.g. the culled top N).
    pub highlight: bool,
}

/// A grid of `cell`-pixel tiles, `columns` wide, the mask tinted behind each.
pub fn contact_sheet(entries: &[SheetEntry], mask: &[u8], cell: u32, columns: u32) -> Vec<u8> {
    let columns = columns.max(1);
    let rows = (entries.len() as u32).div_ceil(columns).max(1);
    let label_h = (cell / 8).max(14);
    let pad = 6;
    let w = columns * (cell + pad) + pad;
    let h = rows * (cell + label_h + pad) + pad;
    let Some(mut sheet) = Pixmap::new(w, h) else { return Vec::new() };
    sheet.fill(Color::from_rgba8(238, 238, 238, 255));
    for (i, e) in entries.iter().enumerate() {
        let (col, row) = (i as u32 % columns, i as u32 / columns);
        let x = pad + col * (cell + pad);
        let y = pad + row * (cell + label_h + pad);
        if e.highlight {
            let mut p = Paint::default();
            p.set_color_rgba8(30, 120, 230, 255);
            if let Some(r) =
                Rect::from_xywh(x as f32 - 3.0, y as f32 - 3.0, cell as f32 + 6.0, (cell + label_h) as f32 + 6.0)
            {
                sheet.fill_rect(r, &p, Transform::identity(), None);
            }
        }
        let tile = render(e.candidate, cell, Some(mask));
        sheet.draw_pixmap(x as i32, y as i32, tile.as_ref(), &PixmapPaint::default(), Transform::identity(), None);
        let mut p = Paint::default();
        p.set_color_rgba8(255, 255, 255, 255);
        if let Some(r) = Rect::from_xywh(x as f32, (y + cell) as f32, cell as f32, label_h as f32) {
            sheet.fill_rect(r, &p, Transform::identity(), None);
        }
        // A long caption is set smaller to fit its cell, never cut off by the next one.
        Label::draw_within(
            &mut sheet,
            &e.label,
            x as f32 + 4.0,
            (y + cell + label_h) as f32 - label_h as f32 * 0.25,
            label_h as f32 * 0.8,
            cell as f32 - 8.0,
            [20, 20, 20],
        );
    }
    sheet.encode_png().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::candidate::CandidateReport;

    /// A caption longer than its cell is set smaller: nothing of it spills
    /// into the gap before the next cell.
    #[test]
    fn long_captions_stay_in_their_cell() {
        let c = Candidate { seed: 0, canvas: 64, glyphs: Vec::new(), report: CandidateReport::default() };
        let long = "#12 IoU 0.80 read 0.58 and a good deal more besides".to_string();
        let entries = [
            SheetEntry { candidate: &c, label: long.clone(), highlight: false },
            SheetEntry { candidate: &c, label: "#13".into(), highlight: false },
        ];
        let cell = 96;
        assert!(Label::width(&long, cell as f32 / 8.0 * 0.8) > cell as f32, "the caption is longer than the cell");
        let png = contact_sheet(&entries, &vec![0u8; 64 * 64], cell, 2);
        let img = image::load_from_memory(&png).unwrap().to_luma8();
        let (pad, label_h) = (6, cell / 8);
        // The gap between the two cells, along the caption's row.
        let inked = (pad + cell..2 * pad + cell)
            .flat_map(|x| (pad + cell..pad + cell + label_h).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 200)
            .count();
        assert_eq!(inked, 0, "caption ink in the gap");
        // The caption is still drawn.
        let drawn = (pad..pad + cell)
            .flat_map(|x| (pad + cell..pad + cell + label_h).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 128)
            .count();
        assert!(drawn > 50, "{drawn} dark pixels");
    }
}
