//! Glyph outlines from the font: ttf-parser's path callbacks become closed
//! contours of cubics in em units, y down, outer contours positive.

use crate::geom::{Contour, Cubic, Outline, Vec2};

/// Segments whose control points all lie this close (in em) are dropped: a
/// zero-length edge has no normal and breaks samplers downstream.
const DEGENERATE: f32 = 1e-6;

/// Collects one glyph's contours, mapping font units to em, y flipped.
pub(crate) struct Builder {
    scale: f32,
    offset: Vec2,
    contours: Vec<Contour>,
    current: Vec<Cubic>,
    start: Vec2,
    pen: Vec2,
}

impl Builder {
    /// `offset` is the glyph's pen position in em (y down).
    pub(crate) fn new(units_per_em: f32, offset: Vec2) -> Self {
        Builder {
            scale: 1.0 / units_per_em,
            offset,
            contours: Vec::new(),
            current: Vec::new(),
            start: Vec2::ZERO,
            pen: Vec2::ZERO,
        }
    }

    fn map(&self, x: f32, y: f32) -> Vec2 {
        self.offset + Vec2::new(x, -y) * self.scale
    }

    fn push(&mut self, c: Cubic) {
        let [a, ..] = c.0;
        if c.0.iter().all(|p| p.distance(a) <= DEGENERATE) {
            return;
        }
        self.current.push(c);
        self.pen = c.end();
    }

    /// The contours collected so far (degenerate ones dropped), before
    /// orientation is normalised.
    pub(crate) fn finish(mut self) -> Vec<Contour> {
        self.flush();
        self.contours
    }

    fn flush(&mut self) {
        if !self.current.is_empty() {
            if self.pen.distance(self.start) > DEGENERATE {
                let (pen, start) = (self.pen, self.start);
                self.push(Cubic::line(pen, start));
            }
            // Snap the seam so the contour closes exactly.
            let start = self.current[0].start();
            self.current.last_mut().expect("non-empty").0[3] = start;
            let c = Contour { segments: std::mem::take(&mut self.current) };
            if c.area().abs() > 1e-9 {
                self.contours.push(c);
            }
        }
        self.current.clear();
    }
}

impl ttf_parser::OutlineBuilder for Builder {
    fn move_to(&mut self, x: f32, y: f32) {
        self.flush();
        self.start = self.map(x, y);
        self.pen = self.start;
    }

    fn line_to(&mut self, x: f32, y: f32) {
        let p = self.map(x, y);
        self.push(Cubic::line(self.pen, p));
    }

    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        let (c, p) = (self.map(x1, y1), self.map(x, y));
        self.push(Cubic::quad(self.pen, c, p));
    }

    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        let (a, b, p) = (self.map(x1, y1), self.map(x2, y2), self.map(x, y));
        self.push(Cubic([self.pen, a, b, p]));
    }

    fn close(&mut self) {
        self.flush();
    }
}

/// The contour traversed backwards (same curve, opposite orientation).
pub(crate) fn reversed(c: &Contour) -> Contour {
    Contour {
        segments: c
            .segments
            .iter()
            .rev()
            .map(|s| {
                let [a, b, c, d] = s.0;
                Cubic([d, c, b, a])
            })
            .collect(),
    }
}

/// Flips every contour when the font's convention makes the glyph's total
/// area negative (TrueType outers turn the other way from CFF's), so outer
/// contours are positive and holes negative.
pub(crate) fn normalise_orientation(contours: Vec<Contour>) -> Outline {
    let total: f32 = contours.iter().map(Contour::area).sum();
    let contours = if total < 0.0 { contours.iter().map(reversed).collect() } else { contours };
    Outline { contours }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ttf_parser::OutlineBuilder;

    #[test]
    fn closes_drops_degenerate_and_orients() {
        let mut b = Builder::new(1000.0, Vec2::new(1.0, 0.0));
        // A y-up clockwise square in font units (the TrueType direction for outers).
        b.move_to(0.0, 0.0);
        b.line_to(0.0, 0.0); // zero length: dropped
        b.line_to(0.0, 1000.0);
        b.quad_to(500.0, 1000.0, 1000.0, 1000.0);
        b.line_to(1000.0, 0.0);
        b.close(); // implicit closing edge added
        b.move_to(5.0, 5.0);
        b.close(); // empty: dropped
        let contours = b.finish();
        assert_eq!(contours.len(), 1);
        assert_eq!(contours[0].segments.len(), 4);
        let o = normalise_orientation(contours);
        assert!((o.area() - 1.0).abs() < 1e-5, "area {}", o.area());
        let bb = o.bbox();
        assert_eq!((bb.min, bb.max), (Vec2::new(1.0, -1.0), Vec2::new(2.0, 0.0)));
        let flipped = normalise_orientation(vec![reversed(&o.contours[0])]);
        assert!(flipped.area() > 0.0);
    }
}
