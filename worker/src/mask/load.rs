//! Decoding an uploaded image and deciding which pixels are the object.

use super::MaskError;
use super::morph::Bitmap;
use image::{ImageReader, Limits};
use std::io::Cursor;

/// Images wider or taller than this are refused before decoding: a mask
/// needs a few hundred pixels, and a huge header must not exhaust memory.
const MAX_SIDE: u32 = 8192;

/// Decodes PNG, JPEG or WebP (the format is guessed from the content).
pub(crate) fn decode(bytes: &[u8]) -> Result<image::RgbaImage, MaskError> {
    let not = |reason: String| MaskError::NotAnImage { reason };
    let mut reader = ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| not(e.to_string()))?;
    if reader.format().is_none() {
        return Err(not("its content is not PNG, JPEG or WebP".into()));
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(512 << 20);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| not(e.to_string()))?;
    if img.width() == 0 || img.height() == 0 {
        return Err(not("it has no pixels".into()));
    }
    Ok(img.to_rgba8())
}

/// The object pixels: alpha > 127 when the image has any transparency;
/// otherwise the Otsu class of luminance that touches the border less
/// (silhouettes are drawn on a background that frames them, dark on light
/// or light on dark).
pub(crate) fn binarise(img: &image::RgbaImage) -> Bitmap {
    let (w, h) = img.dimensions();
    let mut b = Bitmap::new(w, h);
    if img.pixels().any(|p| p[3] < 255) {
        for (v, p) in b.data.iter_mut().zip(img.pixels()) {
            *v = (p[3] > 127) as u8;
        }
        return b;
    }
    let lum: Vec<u8> = img
        .pixels()
        .map(|p| ((299 * p[0] as u32 + 587 * p[1] as u32 + 114 * p[2] as u32 + 500) / 1000) as u8)
        .collect();
    let t = otsu(&lum);
    let dark: Vec<bool> = lum.iter().map(|&l| l <= t).collect();
    let border = |want: bool| {
        let on = |x: u32, y: u32| (dark[(y * w + x) as usize] == want) as u32;
        (0..w).map(|x| on(x, 0) + on(x, h - 1)).sum::<u32>() + (0..h).map(|y| on(0, y) + on(w - 1, y)).sum::<u32>()
    };
    let object_is_dark = border(true) <= border(false);
    for (v, &d) in b.data.iter_mut().zip(&dark) {
        *v = (d == object_is_dark) as u8;
    }
    b
}

/// Otsu's threshold: the level maximising the between-class variance; pixels
/// `<= t` form the dark class. A flat image puts everything in one class.
fn otsu(lum: &[u8]) -> u8 {
    let mut hist = [0u64; 256];
    lum.iter().for_each(|&l| hist[l as usize] += 1);
    let total = lum.len() as f64;
    let sum: f64 = hist.iter().enumerate().map(|(i, &n)| i as f64 * n as f64).sum();
    let (mut w0, mut s0, mut best, mut t) = (0.0, 0.0, -1.0, 255u8);
    for (i, &n) in hist.iter().enumerate() {
        w0 += n as f64;
        s0 += i as f64 * n as f64;
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let (m0, m1) = (s0 / w0, (sum - s0) / w1);
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if between > best {
            (best, t) = (between, i as u8);
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn otsu_splits_two_levels() {
        let mut v = vec![30u8; 100];
        v.extend(vec![200u8; 50]);
        let t = otsu(&v);
        assert!((30..200).contains(&t));
        assert_eq!(otsu(&[7u8; 10]), 255, "flat: one class");
    }
}
