//! Forward rendering with tiny-skia: one coverage layer per glyph plus their union.

use crate::geom::{Outline, Rect};
use tiny_skia::{FillRule, Mask, Transform};

/// A pixel rectangle `[x0, x1) × [y0, y1)`, clipped to the canvas.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelBox {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl PixelBox {
    pub fn of(rect: Rect, size: u32) -> PixelBox {
        if rect.is_empty() {
            return PixelBox::default();
        }
        let clamp = |v: f32| v.clamp(0.0, size as f32) as u32;
        PixelBox {
            x0: clamp(rect.min.x.floor() - 1.0),
            y0: clamp(rect.min.y.floor() - 1.0),
            x1: clamp(rect.max.x.ceil() + 1.0),
            y1: clamp(rect.max.y.ceil() + 1.0),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    pub fn union(self, o: PixelBox) -> PixelBox {
        if self.is_empty() {
            return o;
        }
        if o.is_empty() {
            return self;
        }
        PixelBox { x0: self.x0.min(o.x0), y0: self.y0.min(o.y0), x1: self.x1.max(o.x1), y1: self.y1.max(o.y1) }
    }

    pub fn intersect(self, o: PixelBox) -> PixelBox {
        let b = PixelBox { x0: self.x0.max(o.x0), y0: self.y0.max(o.y0), x1: self.x1.min(o.x1), y1: self.y1.min(o.y1) };
        if b.is_empty() { PixelBox::default() } else { b }
    }
}

struct Layer {
    mask: Mask,
    bbox: PixelBox,
}

/// Per-glyph coverage layers and their union on a square canvas.
pub struct Raster {
    size: u32,
    layers: Vec<Layer>,
    union: Vec<f32>,
    union_box: PixelBox,
}

impl Raster {
    pub fn new(size: u32, glyphs: usize) -> Raster {
        let layers = (0..glyphs)
            .map(|_| Layer { mask: Mask::new(size, size).expect("canvas size is positive"), bbox: PixelBox::default() })
            .collect();
        Raster { size, layers, union: vec![0.0; (size * size) as usize], union_box: PixelBox::default() }
    }

    pub fn size(&self) -> u32 {
        self.size
    }

    pub fn glyph_count(&self) -> usize {
        self.layers.len()
    }

    /// Renders every glyph (anti-aliased, non-zero rule) and their union.
    /// Only the pixels touched last time are cleared, so the cost follows
    /// the glyphs' size rather than the canvas.
    pub fn draw(&mut self, outlines: &[Outline]) {
        assert_eq!(outlines.len(), self.layers.len());
        let size = self.size;
        for (layer, outline) in self.layers.iter_mut().zip(outlines) {
            clear(layer.mask.data_mut(), size, layer.bbox);
            layer.bbox = PixelBox::of(outline.bbox(), size);
            if layer.bbox.is_empty() {
                continue;
            }
            if let Some(path) = outline.to_path() {
                layer.mask.fill_path(&path, FillRule::Winding, true, Transform::identity());
            }
        }
        // X = 1 − Π(1 − xᵢ) over the glyphs' boxes; zero elsewhere.
        for y in self.union_box.y0..self.union_box.y1 {
            let row = (y * size) as usize;
            self.union[row + self.union_box.x0 as usize..row + self.union_box.x1 as usize].fill(0.0);
        }
        self.union_box = self.layers.iter().fold(PixelBox::default(), |b, l| b.union(l.bbox));
        let ub = self.union_box;
        for y in ub.y0..ub.y1 {
            let row = (y * size) as usize;
            self.union[row + ub.x0 as usize..row + ub.x1 as usize].fill(1.0);
        }
        for layer in &self.layers {
            let b = layer.bbox;
            let data = layer.mask.data();
            for y in b.y0..b.y1 {
                let row = (y * size) as usize;
                for x in b.x0 as usize..b.x1 as usize {
                    let c = data[row + x];
                    if c != 0 {
                        self.union[row + x] *= 1.0 - c as f32 * (1.0 / 255.0);
                    }
                }
            }
        }
        for y in ub.y0..ub.y1 {
            let row = (y * size) as usize;
            for v in &mut self.union[row + ub.x0 as usize..row + ub.x1 as usize] {
                *v = 1.0 - *v;
            }
        }
    }

    /// The union coverage `X`, row-major, in `[0, 1]`.
    pub fn coverage(&self) -> &[f32] {
        &self.union
    }

    /// Glyph `i`'s coverage layer (row-major u8) and the box it occupies.
    pub fn layer(&self, i: usize) -> (&[u8], PixelBox) {
        (self.layers[i].mask.data(), self.layers[i].bbox)
    }

    /// Glyph `i`'s coverage at pixel `(x, y)`.
    #[inline]
    pub fn glyph_at(&self, i: usize, x: u32, y: u32) -> f32 {
        let l = &self.layers[i];
        if !l.bbox.contains(x, y) {
            return 0.0;
        }
        l.mask.data()[(y * self.size + x) as usize] as f32 * (1.0 / 255.0)
    }

    /// `Π_{k≠i}(1 − x_k)` at pixel `(x, y)`: how much of a change in glyph `i`
    /// reaches the union there.
    #[inline]
    pub fn exposure(&self, i: usize, x: u32, y: u32) -> f32 {
        let mut e = 1.0;
        for k in 0..self.layers.len() {
            if k != i {
                e *= 1.0 - self.glyph_at(k, x, y);
            }
        }
        e
    }

    /// Takes glyph `i`'s layer from another renderer: `data` is the whole
    /// canvas (row-major u8), zero outside `bbox`.
    pub(crate) fn load_layer(&mut self, i: usize, bbox: PixelBox, data: &[u8]) {
        let size = self.size;
        let layer = &mut self.layers[i];
        clear(layer.mask.data_mut(), size, layer.bbox);
        layer.bbox = bbox;
        let dst = layer.mask.data_mut();
        for y in bbox.y0..bbox.y1 {
            let row = (y * size) as usize;
            let r = row + bbox.x0 as usize..row + bbox.x1 as usize;
            dst[r.clone()].copy_from_slice(&data[r]);
        }
    }

    /// Takes the union from another renderer (the whole canvas), after the
    /// layers are loaded.
    pub(crate) fn load_union(&mut self, union: &[f32]) {
        self.union.copy_from_slice(union);
        self.union_box = self.layers.iter().fold(PixelBox::default(), |b, l| b.union(l.bbox));
    }

    /// `Σ xᵢ` over the canvas: glyph `i`'s rendered area in pixels.
    pub fn glyph_area(&self, i: usize) -> f32 {
        let (data, b) = self.layer(i);
        let mut s = 0u64;
        for y in b.y0..b.y1 {
            let row = (y * self.size) as usize;
            s += data[row + b.x0 as usize..row + b.x1 as usize].iter().map(|&c| c as u64).sum::<u64>();
        }
        s as f32 / 255.0
    }
}

fn clear(data: &mut [u8], size: u32, b: PixelBox) {
    for y in b.y0..b.y1 {
        let row = (y * size) as usize;
        data[row + b.x0 as usize..row + b.x1 as usize].fill(0);
    }
}
