//! A silhouette in several pieces (two animals, a butterfly whose wings do not
//! touch, a logo): every piece large enough to carry a glyph is kept, specks are
//! dropped and counted, and the fit into the canvas keeps a source piece one piece.

use super::fit::{self, Transform};
use super::morph::{self, Bitmap};
use super::{DEFAULT_PADDING, MAX_PERCENT, MIN_PERCENT, Mask, MaskError, pca};

/// A piece whose share of the object's ink (holes filled) is below this is a
/// speck (a stray mark, a caption's dot, scanner dust) and is dropped. At 2%
/// a 10-letter word's glyph would still get a piece of about a fifth of its
/// share; smaller specks could not hold a legible glyph.
pub const PIECE_SHARE: f32 = 0.02;

/// The object of a binarised image: its kept pieces, labelled.
pub(super) struct Object {
    pub bitmap: Bitmap,
    /// Per pixel: 0 background, `k` the `k`-th kept piece (row-major scan order).
    labels: Vec<u32>,
    pieces: u32,
    pub dropped_specks: u32,
    /// The kept pieces' share of the image, in percent.
    pub percent: f32,
}

/// Holes filled, the pieces of at least [`PIECE_SHARE`] of the ink kept (the
/// largest always), the kept union's share of the image checked.
pub(super) fn object(mut b: Bitmap) -> Result<Object, MaskError> {
    let total = b.data.len() as f32;
    morph::fill_holes(&mut b);
    let (labels, sizes) = morph::components(&b);
    let ink: u32 = sizes.iter().sum();
    if ink == 0 {
        return Err(MaskError::Empty);
    }
    let largest = morph::largest(&sizes);
    // Old label → new label (0: dropped), kept pieces renumbered in scan order.
    let mut renumber = vec![0u32; sizes.len() + 1];
    let mut pieces = 0;
    for (k, &size) in sizes.iter().enumerate() {
        let label = k as u32 + 1;
        if label == largest || size as f32 >= PIECE_SHARE * ink as f32 {
            pieces += 1;
            renumber[label as usize] = pieces;
        }
    }
    let labels: Vec<u32> = labels.iter().map(|&l| renumber[l as usize]).collect();
    let bitmap = morph::select(&b, &labels, |_| true);
    let area = bitmap.count();
    let percent = 100.0 * area as f32 / total;
    if percent < MIN_PERCENT {
        return Err(MaskError::TooSmall { percent });
    }
    if percent > MAX_PERCENT {
        return Err(MaskError::TooLarge { percent });
    }
    Ok(Object { bitmap, labels, pieces, dropped_specks: sizes.len() as u32 - pieces, percent })
}

/// The object fitted into a `size`² canvas.
///
/// Resampling can open a pinhole or cut a thread-thin part loose (a tail tip, a
/// whisker): such slivers are dropped, as they always were. A canvas piece is a
/// sliver when it is not the largest canvas piece of the source piece its pixels
/// come from, so a source piece stays one piece and a one-piece object is fitted
/// exactly as before.
pub(super) fn fitted(o: &Object, size: u32) -> Result<Mask, MaskError> {
    let size = size.max(1);
    let mut c = fit::fit(&o.bitmap, size, DEFAULT_PADDING);
    morph::fill_holes(&mut c);
    let c = if o.pieces <= 1 { morph::largest_component(&c) } else { without_slivers(o, &c) };
    let area = c.count();
    if area == 0 {
        return Err(MaskError::TooSmall { percent: o.percent });
    }
    Ok(Mask { size, area, frame: pca::frame(&c), data: c.data, dropped_specks: o.dropped_specks })
}

/// The canvas `c` with only the largest canvas piece of each source piece.
fn without_slivers(o: &Object, c: &Bitmap) -> Bitmap {
    let (labels, sizes) = morph::components(c);
    let Some(t) = Transform::new(&o.bitmap, c.w, DEFAULT_PADDING) else {
        return morph::largest_component(c);
    };
    // votes[canvas piece][source piece]: its pixels whose centre lies on that source piece.
    let mut votes = vec![vec![0u32; o.pieces as usize + 1]; sizes.len() + 1];
    for py in 0..c.h {
        for px in 0..c.w {
            let l = labels[(py * c.w + px) as usize];
            if l == 0 {
                continue;
            }
            if let Some((x, y)) = t.source(px, py) {
                votes[l as usize][o.labels[(y * o.bitmap.w + x) as usize] as usize] += 1;
            }
        }
    }
    // Each source piece's largest canvas piece (the first found among equals).
    let mut best = vec![(0u32, 0u32); o.pieces as usize + 1];
    for (k, &size) in sizes.iter().enumerate() {
        let v = &votes[k + 1];
        let source = (1..v.len()).max_by_key(|&s| (v[s], std::cmp::Reverse(s))).filter(|&s| v[s] > 0);
        if let Some(s) = source
            && size > best[s].1
        {
            best[s] = (k as u32 + 1, size);
        }
    }
    let kept: Vec<u32> = best.iter().map(|b| b.0).filter(|&l| l != 0).collect();
    if kept.is_empty() {
        return morph::largest_component(c);
    }
    morph::select(c, &labels, |l| kept.contains(&l))
}

impl Mask {
    /// The mask's pieces, each as a mask of its own on the same canvas (its own
    /// area and PCA frame), largest first. A one-piece mask is its only piece.
    ///
    /// ```
    /// let fish = mst::mask::Mask::builtin("fish", 64).unwrap();
    /// assert_eq!(fish.pieces(), vec![fish.clone()]);
    /// ```
    pub fn pieces(&self) -> Vec<Mask> {
        let b = Bitmap { w: self.size, h: self.size, data: self.data.clone() };
        let (labels, sizes) = morph::components(&b);
        if sizes.len() <= 1 {
            return vec![self.clone()];
        }
        let mut order: Vec<usize> = (0..sizes.len()).collect();
        order.sort_by_key(|&k| std::cmp::Reverse(sizes[k]));
        order
            .into_iter()
            .map(|k| {
                let p = morph::select(&b, &labels, |l| l == k as u32 + 1);
                Mask { size: self.size, area: sizes[k], frame: pca::frame(&p), data: p.data, dropped_specks: 0 }
            })
            .collect()
    }
}
