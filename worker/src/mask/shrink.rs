//! Box-averaging an image down while its rows arrive, so a large upload never exists
//! in memory at full size: only the planes at the decode resolution (and, for rows
//! that arrive in order, one output row of sums) are ever held.

/// Luminance and alpha of an image, at most [`super::decode::DECODE_SIDE`] a side.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Planes {
    pub w: u32,
    pub h: u32,
    /// Row-major, 0..=255 (Rec. 601 luma of the pixels each cell averages).
    pub lum: Vec<u8>,
    /// Row-major, 0..=255.
    pub alpha: Vec<u8>,
    /// Whether any source pixel (at full resolution) is not fully opaque.
    pub transparent: bool,
}

/// The luma the binarisation thresholds, from 8-bit RGB.
pub(crate) fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((299 * r as u32 + 587 * g as u32 + 114 * b as u32 + 500) / 1000) as u8
}

/// `(luma, alpha)` of the 8-bit pixels of one row with `channels` samples each
/// (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA).
pub(crate) fn pixels(row: &[u8], channels: usize) -> impl Iterator<Item = (u8, u8)> + '_ {
    row.chunks_exact(channels).map(move |p| match channels {
        1 => (p[0], 255),
        2 => (p[0], p[1]),
        3 => (luma(p[0], p[1], p[2]), 255),
        _ => (luma(p[0], p[1], p[2]), p[3]),
    })
}

/// The accumulator: source pixels in, averaged cells out.
pub(crate) struct Shrink {
    src_w: u32,
    src_h: u32,
    /// Source pixels per cell side.
    f: u32,
    w: u32,
    h: u32,
    lum: Vec<u8>,
    alpha: Vec<u8>,
    sum_l: Vec<u32>,
    sum_a: Vec<u32>,
    /// Rows in order: the output row whose sums are held (one row of sums). `None`:
    /// rows arrive in any order (interlaced), every cell's sums are held.
    band: Option<u32>,
    transparent: bool,
}

impl Shrink {
    /// For a `src_w` × `src_h` image, shrunk by a whole factor to at most `max_side`
    /// a side; `in_order` when rows arrive top to bottom, each once.
    pub(crate) fn new(src_w: u32, src_h: u32, max_side: u32, in_order: bool) -> Shrink {
        let f = src_w.max(src_h).div_ceil(max_side.max(1)).max(1);
        let (w, h) = (src_w.div_ceil(f), src_h.div_ceil(f));
        let held = if in_order { w } else { w * h } as usize;
        Shrink {
            src_w,
            src_h,
            f,
            w,
            h,
            lum: vec![0; (w * h) as usize],
            alpha: vec![0; (w * h) as usize],
            sum_l: vec![0; held],
            sum_a: vec![0; held],
            band: in_order.then_some(0),
            transparent: false,
        }
    }

    /// The pixels of source row `y` at `x0`, `x0 + dx`, `x0 + 2 dx`, …
    pub(crate) fn add(&mut self, y: u32, x0: u32, dx: u32, px: impl Iterator<Item = (u8, u8)>) {
        if y >= self.src_h {
            return;
        }
        let cy = y / self.f;
        let base = match self.band {
            Some(band) => {
                if cy != band {
                    self.flush(band);
                    self.band = Some(cy);
                }
                0
            }
            None => (cy * self.w) as usize,
        };
        for (x, (l, a)) in (x0..self.src_w).step_by(dx.max(1) as usize).zip(px) {
            let i = base + (x / self.f) as usize;
            self.sum_l[i] += l as u32;
            self.sum_a[i] += a as u32;
            self.transparent |= a < 255;
        }
    }

    /// Source pixels in cell `(cx, cy)` (the last row and column may be partial).
    fn count(&self, cx: u32, cy: u32) -> u32 {
        self.f.min(self.src_w - cx * self.f) * self.f.min(self.src_h - cy * self.f)
    }

    /// Writes output row `cy` from the band's sums, and clears them.
    fn flush(&mut self, cy: u32) {
        for cx in 0..self.w {
            let n = self.count(cx, cy);
            let i = cx as usize;
            let o = (cy * self.w + cx) as usize;
            self.lum[o] = ((self.sum_l[i] + n / 2) / n) as u8;
            self.alpha[o] = ((self.sum_a[i] + n / 2) / n) as u8;
            self.sum_l[i] = 0;
            self.sum_a[i] = 0;
        }
    }

    pub(crate) fn finish(mut self) -> Planes {
        match self.band {
            Some(band) => self.flush(band),
            None => {
                for cy in 0..self.h {
                    for cx in 0..self.w {
                        let (n, o) = (self.count(cx, cy), (cy * self.w + cx) as usize);
                        self.lum[o] = ((self.sum_l[o] + n / 2) / n) as u8;
                        self.alpha[o] = ((self.sum_a[o] + n / 2) / n) as u8;
                    }
                }
            }
        }
        Planes { w: self.w, h: self.h, lum: self.lum, alpha: self.alpha, transparent: self.transparent }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey_rows(w: u32, h: u32, at: impl Fn(u32, u32) -> u8) -> Vec<Vec<(u8, u8)>> {
        (0..h).map(|y| (0..w).map(|x| (at(x, y), 255)).collect()).collect()
    }

    #[test]
    fn a_small_image_passes_through_unchanged() {
        let rows = grey_rows(5, 3, |x, y| (x * 40 + y) as u8);
        let mut s = Shrink::new(5, 3, 16, true);
        for (y, r) in rows.iter().enumerate() {
            s.add(y as u32, 0, 1, r.iter().copied());
        }
        let p = s.finish();
        assert_eq!((p.w, p.h), (5, 3));
        assert_eq!(p.lum, rows.concat().iter().map(|(l, _)| *l).collect::<Vec<_>>());
        assert!(!p.transparent);
    }

    #[test]
    fn cells_average_their_pixels_partial_edges_included() {
        // 5×3 to at most 2 a side: factor 3, 2×1 cells; the right cell is 2 wide.
        let rows = grey_rows(5, 3, |x, _| if x < 3 { 0 } else { 200 });
        let mut s = Shrink::new(5, 3, 2, true);
        for (y, r) in rows.iter().enumerate() {
            s.add(y as u32, 0, 1, r.iter().copied());
        }
        let p = s.finish();
        assert_eq!((p.w, p.h, p.lum.clone()), (2, 1, vec![0, 200]));
    }

    #[test]
    fn interlaced_rows_in_any_order_give_the_same_planes() {
        let rows = grey_rows(9, 7, |x, y| ((x * 31 + y * 17) % 256) as u8);
        let mut ordered = Shrink::new(9, 7, 4, true);
        for (y, r) in rows.iter().enumerate() {
            ordered.add(y as u32, 0, 1, r.iter().copied());
        }
        let mut any = Shrink::new(9, 7, 4, false);
        // Even columns of every row bottom-up, then the odd columns.
        for (x0, y) in (0..7).rev().map(|y| (0, y)).chain((0..7).map(|y| (1, y))) {
            let r = &rows[y as usize];
            any.add(y, x0, 2, r.iter().skip(x0 as usize).step_by(2).copied());
        }
        assert_eq!(ordered.finish(), any.finish());
    }
}
