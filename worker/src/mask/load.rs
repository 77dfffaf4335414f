//! Deciding which pixels of a decoded image are the object.

use super::morph::Bitmap;
use super::shrink::Planes;

/// The object pixels: alpha > 127 when the image has any transparency;
/// otherwise the Otsu class of luminance that touches the border less
/// (silhouettes are drawn on a background that frames them, dark on light
/// or light on dark).
pub(crate) fn binarise(img: &Planes) -> Bitmap {
    let (w, h) = (img.w, img.h);
    let mut b = Bitmap::new(w, h);
    if img.transparent {
        for (v, &a) in b.data.iter_mut().zip(&img.alpha) {
            *v = (a > 127) as u8;
        }
        return b;
    }
    let lum = &img.lum;
    let t = otsu(lum);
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
