//! Closed contours of cubics and the outlines (one per glyph) made of them.

use super::Cubic;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned rectangle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    pub min: Vec2,
    pub max: Vec2,
}

impl Rect {
    pub const EMPTY: Rect = Rect { min: Vec2::splat(f32::INFINITY), max: Vec2::splat(f32::NEG_INFINITY) };

    pub fn include(&mut self, p: Vec2) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(self, o: Rect) -> Rect {
        Rect { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    pub fn size(&self) -> Vec2 {
        (self.max - self.min).max(Vec2::ZERO)
    }

    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }

    /// The scale along each axis that lays this box onto `to`.
    pub fn scale_onto(&self, to: Rect) -> Vec2 {
        to.size() / self.size().max(Vec2::splat(1e-6))
    }

    /// The map that lays this box onto `to`, stretched along each axis.
    ///
    /// ```
    /// use mst::geom::{Rect, Vec2};
    /// let from = Rect { min: Vec2::new(10.0, 0.0), max: Vec2::new(20.0, 40.0) };
    /// let to = Rect { min: Vec2::ZERO, max: Vec2::splat(20.0) };
    /// assert_eq!(from.onto(to)(Vec2::new(15.0, 40.0)), Vec2::new(10.0, 20.0));
    /// ```
    pub fn onto(self, to: Rect) -> impl Fn(Vec2) -> Vec2 + Copy {
        let k = self.scale_onto(to);
        move |p| to.min + (p - self.min) * k
    }

    pub fn is_empty(&self) -> bool {
        !(self.max.x > self.min.x && self.max.y > self.min.y)
    }

    pub fn intersects(&self, o: &Rect) -> bool {
        self.min.x < o.max.x && o.min.x < self.max.x && self.min.y < o.max.y && o.min.y < self.max.y
    }
}

/// A closed contour: `segments[i].end() == segments[i + 1].start()`, and the
/// last segment ends where the first starts.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Contour {
    pub segments: Vec<Cubic>,
}

impl Contour {
    /// A closed polygon, each edge raised to a cubic.
    pub fn from_polygon(points: &[Vec2]) -> Contour {
        let n = points.len();
        Contour { segments: (0..n).map(|i| Cubic::line(points[i], points[(i + 1) % n])).collect() }
    }

    /// Signed enclosed area (see [`Cubic::area_term`] for the sign).
    pub fn area(&self) -> f32 {
        self.segments.iter().map(Cubic::area_term).sum()
    }

    /// Points along the contour, `per_segment` per cubic (start included, end excluded).
    pub fn sample(&self, per_segment: usize) -> Vec<Vec2> {
        let mut out = Vec::with_capacity(self.segments.len() * per_segment);
        for s in &self.segments {
            for k in 0..per_segment {
                out.push(s.eval(k as f32 / per_segment as f32));
            }
        }
        out
    }

    /// Points along the contour about `spacing` apart (by each segment's
    /// control-polygon length), so the same curve gives the same density
    /// however finely it is split.
    pub fn sample_spaced(&self, spacing: f32) -> Vec<Vec2> {
        let mut out = Vec::new();
        for s in &self.segments {
            let n = (s.hull_length() / spacing.max(1e-3)).ceil().clamp(1.0, 64.0) as usize;
            out.extend((0..n).map(|k| s.eval(k as f32 / n as f32)));
        }
        out
    }

    /// Splits every segment longer than `max_len` into equal halves until none is.
    pub fn subdivided(&self, max_len: f32) -> Contour {
        let mut out = Vec::with_capacity(self.segments.len());
        for s in &self.segments {
            let pieces = (s.hull_length() / max_len).ceil().max(1.0) as usize;
            let mut rest = *s;
            for k in 0..pieces {
                if k + 1 == pieces {
                    out.push(rest);
                } else {
                    let (a, b) = rest.split(1.0 / (pieces - k) as f32);
                    out.push(a);
                    rest = b;
                }
            }
        }
        Contour { segments: out }
    }
}

/// A glyph's outline: closed contours filled with the non-zero rule.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outline {
    pub contours: Vec<Contour>,
}

impl Outline {
    pub fn segment_count(&self) -> usize {
        self.contours.iter().map(|c| c.segments.len()).sum()
    }

    /// Every control point, in contour and segment order.
    pub fn points(&self) -> impl Iterator<Item = Vec2> + '_ {
        self.contours.iter().flat_map(|c| c.segments.iter().flat_map(|s| s.0))
    }

    /// Bounding box of the control points (contains the curves).
    pub fn bbox(&self) -> Rect {
        let mut r = Rect::EMPTY;
        for p in self.points() {
            r.include(p);
        }
        r
    }

    /// The square of side `s` whose top-left corner is (`x`, `y`), one
    /// contour of positive area: the shape tests and examples lay out.
    pub fn square(x: f32, y: f32, s: f32) -> Outline {
        let pts = [Vec2::new(x, y), Vec2::new(x + s, y), Vec2::new(x + s, y + s), Vec2::new(x, y + s)];
        Outline { contours: vec![Contour::from_polygon(&pts)] }
    }

    /// Signed area, holes subtracted.
    pub fn area(&self) -> f32 {
        self.contours.iter().map(Contour::area).sum()
    }

    pub fn map(&self, f: impl Fn(Vec2) -> Vec2 + Copy) -> Outline {
        Outline {
            contours: self
                .contours
                .iter()
                .map(|c| Contour { segments: c.segments.iter().map(|s| s.map(f)).collect() })
                .collect(),
        }
    }

    pub fn subdivided(&self, max_len: f32) -> Outline {
        Outline { contours: self.contours.iter().map(|c| c.subdivided(max_len)).collect() }
    }

    /// The outline as a tiny-skia path (None when it has no segments).
    pub fn to_path(&self) -> Option<tiny_skia::Path> {
        let mut pb = tiny_skia::PathBuilder::new();
        for c in &self.contours {
            let Some(first) = c.segments.first() else { continue };
            pb.move_to(first.0[0].x, first.0[0].y);
            for s in &c.segments {
                let [_, a, b, e] = s.0;
                pb.cubic_to(a.x, a.y, b.x, b.y, e.x, e.y);
            }
            pb.close();
        }
        pb.finish()
    }

    /// The outline as SVG path data.
    pub fn to_svg_path(&self) -> String {
        use std::fmt::Write;
        let mut d = String::new();
        for c in &self.contours {
            let Some(first) = c.segments.first() else { continue };
            let _ = write!(d, "M{:.2} {:.2}", first.0[0].x, first.0[0].y);
            for s in &c.segments {
                let [_, a, b, e] = s.0;
                let _ = write!(d, "C{:.2} {:.2} {:.2} {:.2} {:.2} {:.2}", a.x, a.y, b.x, b.y, e.x, e.y);
            }
            d.push('Z');
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f32, y: f32, s: f32) -> Contour {
        Contour::from_polygon(&[Vec2::new(x, y), Vec2::new(x + s, y), Vec2::new(x + s, y + s), Vec2::new(x, y + s)])
    }

    #[test]
    fn subdivision_keeps_area_and_shortens_segments() {
        let c = square(0.0, 0.0, 10.0);
        let d = c.subdivided(3.0);
        assert!((c.area() - d.area()).abs() < 1e-3);
        assert!(d.segments.iter().all(|s| s.hull_length() <= 3.0 + 1e-4));
        assert_eq!(d.segments.len(), 16);
    }

    #[test]
    fn hole_subtracts() {
        let outer = square(0.0, 0.0, 10.0);
        let mut inner = square(2.0, 2.0, 4.0);
        inner.segments.reverse();
        for s in &mut inner.segments {
            s.0.reverse();
        }
        let o = Outline { contours: vec![outer, inner] };
        assert!((o.area().abs() - 84.0).abs() < 1e-3);
    }
}
