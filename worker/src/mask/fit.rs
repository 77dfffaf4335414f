//! Placing the object in the square canvas every later stage draws in.

use super::morph::Bitmap;

/// Crops `b` to its object, scales it (aspect kept) to fill the square
/// canvas less `padding` (a fraction of `size`) on each side, centred.
///
/// Each canvas pixel takes the object's coverage from a grid of sub-samples
/// (a box filter when shrinking, smooth edges when enlarging) and is object
/// when that coverage is at least one half, so the edge stays clean.
pub(crate) fn fit(b: &Bitmap, size: u32, padding: f32) -> Bitmap {
    let mut out = Bitmap::new(size, size);
    let Some(t) = Transform::new(b, size, padding) else {
        return out;
    };
    let (w, h) = (t.w, t.h);
    let (scale, ox, oy) = (t.scale, t.ox, t.oy);
    let k = (1.0 / scale).ceil().clamp(3.0, 12.0) as u32;
    let half = (k * k).div_ceil(2);
    let (px0, py0) = (ox.floor().max(0.0) as u32, oy.floor().max(0.0) as u32);
    let (px1, py1) = (((ox + w * scale).ceil() as u32).min(size), ((oy + h * scale).ceil() as u32).min(size));
    for py in py0..py1 {
        for px in px0..px1 {
            let mut hits = 0;
            for sy in 0..k {
                let y = (py as f32 + (sy as f32 + 0.5) / k as f32 - oy) / scale;
                if y < 0.0 || y >= h {
                    continue;
                }
                for sx in 0..k {
                    let x = (px as f32 + (sx as f32 + 0.5) / k as f32 - ox) / scale;
                    if x >= 0.0 && x < w && b.get(t.x0 + x as u32, t.y0 + y as u32) {
                        hits += 1;
                    }
                }
            }
            out.data[(py * size + px) as usize] = (hits >= half) as u8;
        }
    }
    out
}

/// How [`fit`] maps the source onto the canvas: the object's box `(x0, y0)`
/// + `w` × `h` in source pixels, scaled by `scale` and offset by `(ox, oy)`.
pub(crate) struct Transform {
    x0: u32,
    y0: u32,
    w: f32,
    h: f32,
    scale: f32,
    ox: f32,
    oy: f32,
}

impl Transform {
    /// The fit of `b`'s object into a `size`² canvas; `None` when `b` is empty.
    pub(crate) fn new(b: &Bitmap, size: u32, padding: f32) -> Option<Transform> {
        let (x0, y0, x1, y1) = b.bbox()?;
        let (w, h) = ((x1 - x0) as f32, (y1 - y0) as f32);
        let inner = size as f32 * (1.0 - 2.0 * padding);
        let scale = inner / w.max(h);
        let (ox, oy) = ((size as f32 - w * scale) * 0.5, (size as f32 - h * scale) * 0.5);
        Some(Transform { x0, y0, w, h, scale, ox, oy })
    }

    /// The source pixel under canvas pixel `(px, py)`'s centre, if inside the source's box.
    pub(crate) fn source(&self, px: u32, py: u32) -> Option<(u32, u32)> {
        let x = (px as f32 + 0.5 - self.ox) / self.scale;
        let y = (py as f32 + 0.5 - self.oy) / self.scale;
        (x >= 0.0 && y >= 0.0 && x < self.w && y < self.h).then(|| (self.x0 + x as u32, self.y0 + y as u32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wide_bar_fills_the_width_and_is_centred() {
        let mut b = Bitmap::new(50, 40);
        for y in 10..20 {
            for x in 5..45 {
                b.data[y * 50 + x] = 1;
            }
        }
        let f = fit(&b, 100, 0.1);
        assert_eq!(f.bbox(), Some((10, 40, 90, 60)));
        assert_eq!(f.count(), 80 * 20);
    }
}
