//! Binary-image morphology: the few operations that turn a thresholded
//! picture into solid pieces.

/// A binary image, row-major, one byte per pixel (0 or 1).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Bitmap {
    pub w: u32,
    pub h: u32,
    pub data: Vec<u8>,
}

impl Bitmap {
    pub(crate) fn new(w: u32, h: u32) -> Bitmap {
        Bitmap { w, h, data: vec![0; (w * h) as usize] }
    }

    pub(crate) fn get(&self, x: u32, y: u32) -> bool {
        self.data[(y * self.w + x) as usize] != 0
    }

    pub(crate) fn count(&self) -> u32 {
        self.data.iter().map(|&v| v as u32).sum()
    }

    /// The object's bounding box `(x0, y0, x1, y1)`, exclusive max; `None` when empty.
    pub(crate) fn bbox(&self) -> Option<(u32, u32, u32, u32)> {
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
        for y in 0..self.h {
            for x in 0..self.w {
                if self.get(x, y) {
                    (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
                }
            }
        }
        (x1 > 0).then_some((x0, y0, x1, y1))
    }
}

/// Background that cannot be reached from the border becomes object: an
/// eye or a window inside a silhouette is not a hole in it.
///
/// The background is flooded 4-connected, the dual of the object's
/// 8-connectivity, so a diagonal gap does not leak.
pub(crate) fn fill_holes(b: &mut Bitmap) {
    let (w, h) = (b.w as usize, b.h as usize);
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = Vec::new();
    let seed = |i: usize, stack: &mut Vec<usize>, outside: &mut [bool]| {
        if b.data[i] == 0 && !outside[i] {
            outside[i] = true;
            stack.push(i);
        }
    };
    for x in 0..w {
        seed(x, &mut stack, &mut outside);
        seed((h - 1) * w + x, &mut stack, &mut outside);
    }
    for y in 0..h {
        seed(y * w, &mut stack, &mut outside);
        seed(y * w + w - 1, &mut stack, &mut outside);
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        if x > 0 {
            seed(i - 1, &mut stack, &mut outside);
        }
        if x + 1 < w {
            seed(i + 1, &mut stack, &mut outside);
        }
        if y > 0 {
            seed(i - w, &mut stack, &mut outside);
        }
        if y + 1 < h {
            seed(i + w, &mut stack, &mut outside);
        }
    }
    for (v, o) in b.data.iter_mut().zip(outside) {
        *v = (!o) as u8;
    }
}

/// The object's 8-connected pieces: a label per pixel (0 = background, `k` =
/// the `k`-th piece found in row-major scan order) and each piece's pixel count
/// (`sizes[k - 1]`).
pub(crate) fn components(b: &Bitmap) -> (Vec<u32>, Vec<u32>) {
    let (w, h) = (b.w as i64, b.h as i64);
    let mut label = vec![0u32; b.data.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..b.data.len() {
        if b.data[start] == 0 || label[start] != 0 {
            continue;
        }
        let next = sizes.len() as u32 + 1;
        label[start] = next;
        stack.push(start);
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = (i as i64 % w, i as i64 / w);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    let j = (ny * w + nx) as usize;
                    if b.data[j] != 0 && label[j] == 0 {
                        label[j] = next;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(size);
    }
    (label, sizes)
}

/// The pixels whose label `keep` accepts, as a bitmap.
pub(crate) fn select(b: &Bitmap, labels: &[u32], keep: impl Fn(u32) -> bool) -> Bitmap {
    Bitmap { w: b.w, h: b.h, data: labels.iter().map(|&l| (l != 0 && keep(l)) as u8).collect() }
}

/// The label of the largest piece in `sizes` (the first found among equals); 0 when empty.
pub(crate) fn largest(sizes: &[u32]) -> u32 {
    let mut best = (0u32, 0u32);
    for (k, &size) in sizes.iter().enumerate() {
        if size > best.1 {
            best = (k as u32 + 1, size);
        }
    }
    best.0
}

/// Only the largest 8-connected piece of the object survives (the first found
/// among equals).
pub(crate) fn largest_component(b: &Bitmap) -> Bitmap {
    let (labels, sizes) = components(b);
    let best = largest(&sizes);
    select(b, &labels, |l| l == best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_rows(rows: &[&str]) -> Bitmap {
        let mut b = Bitmap::new(rows[0].len() as u32, rows.len() as u32);
        for (y, r) in rows.iter().enumerate() {
            for (x, c) in r.chars().enumerate() {
                b.data[y * r.len() + x] = (c == '#') as u8;
            }
        }
        b
    }

    #[test]
    fn ring_is_filled_but_a_bay_is_not() {
        let mut b = from_rows(&["......", ".####.", ".#..#.", ".####.", "......"]);
        fill_holes(&mut b);
        assert_eq!(b.count(), 12);
        let mut bay = from_rows(&["......", ".####.", ".#....", ".####.", "......"]);
        let before = bay.clone();
        fill_holes(&mut bay);
        assert_eq!(bay, before);
    }

    #[test]
    fn largest_piece_wins_diagonals_connect() {
        let b = from_rows(&["##...#", "##..#.", "...#..", "..#...", ".#...."]);
        let l = largest_component(&b);
        assert_eq!(l.count(), 5, "the diagonal of five beats the 2x2 block");
        assert!(l.get(4, 1) && !l.get(0, 0));
        assert_eq!(l.bbox(), Some((1, 0, 6, 5)));
        assert_eq!(Bitmap::new(3, 3).bbox(), None);
    }
}
