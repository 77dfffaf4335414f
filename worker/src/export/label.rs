//! Short labels on contact sheets, drawn with the embedded Latin font.

use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Transform};

static FONT: &[u8] = include_bytes!("../../assets/fonts/LeagueSpartan-Black.otf");

/// The sheets' label painter (one embedded font, no text layout beyond kerning-free advances).
pub struct Label;

impl Label {
    /// How wide `text` is at `px` pixels per em.
    pub fn width(text: &str, px: f32) -> f32 {
        let Ok(face) = ttf_parser::Face::parse(FONT, 0) else { return 0.0 };
        placed(&face, text, px).last().map_or(0.0, |(_, pen, advance)| pen + advance)
    }

    /// Draws `text` with its baseline-left at `(x, y)`, `px` pixels per em.
    pub fn draw(pm: &mut Pixmap, text: &str, x: f32, y: f32, px: f32, rgb: [u8; 3]) {
        let Ok(face) = ttf_parser::Face::parse(FONT, 0) else { return };
        let k = px / face.units_per_em() as f32;
        let mut paint = Paint::default();
        paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
        paint.anti_alias = true;
        for (id, pen, _) in placed(&face, text, px) {
            let mut b = Builder(PathBuilder::new());
            face.outline_glyph(id, &mut b);
            if let Some(path) = b.0.finish() {
                let t = Transform::from_row(k, 0.0, 0.0, -k, x + pen, y);
                pm.fill_path(&path, &paint, FillRule::Winding, t, None);
            }
        }
    }

    /// [`Label::draw`], set smaller where `text` would be wider than `room`.
    pub fn draw_within(pm: &mut Pixmap, text: &str, x: f32, y: f32, px: f32, room: f32, rgb: [u8; 3]) {
        let wide = Label::width(text, px);
        let px = if wide > room { px * room / wide } else { px };
        Label::draw(pm, text, x, y, px, rgb);
    }
}

/// Each glyph of `text` the font has, with its pen position and advance at
/// `px` pixels per em (kerning-free).
fn placed<'f>(
    face: &'f ttf_parser::Face<'f>,
    text: &'f str,
    px: f32,
) -> impl Iterator<Item = (ttf_parser::GlyphId, f32, f32)> + 'f {
    let k = px / face.units_per_em() as f32;
    let mut pen = 0.0;
    text.chars().filter_map(|ch| face.glyph_index(ch)).map(move |id| {
        let (at, advance) = (pen, face.glyph_hor_advance(id).unwrap_or(0) as f32 * k);
        pen += advance;
        (id, at, advance)
    })
}

struct Builder(PathBuilder);

impl ttf_parser::OutlineBuilder for Builder {
    fn move_to(&mut self, x: f32, y: f32) {
        self.0.move_to(x, y);
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.0.line_to(x, y);
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        self.0.quad_to(x1, y1, x, y);
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        self.0.cubic_to(x1, y1, x2, y2, x, y);
    }
    fn close(&mut self) {
        self.0.close();
    }
}
