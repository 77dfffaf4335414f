//! The mask: the object's silhouette as a binary square canvas, and its PCA
//! frame.
//!
//! Every source (an uploaded PNG/JPEG/WebP, a file, a built-in shape) goes
//! through one pipeline: binarise, fill holes, keep every piece but specks
//! (module `pieces`), check the object's share of the image, then fit it into
//! the canvas. The canvas
//! is the frame every later stage draws in, so results and `mask.png` line up.
//!
//! Uploads are decoded with bounded memory (module `decode`: the side checked from
//! the header, rows averaged down as they are read, a cap on decodes at once).
//! A service decodes an upload once, at submit, fitting it at every size its
//! levels need ([`Mask::from_bytes_at`]), and keeps those canvases as PNG
//! ([`Mask::to_png`]); every later reader takes them back as they are
//! ([`Mask::from_canvas_png`]), never decoding the upload again.

mod decode;
mod fit;
mod load;
mod morph;
mod pca;
mod pieces;
pub mod shapes;
mod shrink;

pub use pca::PcaFrame;
pub use pieces::PIECE_SHARE;

use morph::Bitmap;
use std::path::Path;

/// Fraction of the canvas left free on each side of the object.
pub const DEFAULT_PADDING: f32 = 0.06;

/// Objects covering less of the source image than this are refused (percent).
const MIN_PERCENT: f32 = 1.0;
/// Objects covering more than this leave no outline to fill (percent).
const MAX_PERCENT: f32 = 95.0;
/// Built-in shapes are rasterised this many times finer than the canvas, so
/// the fit's resampling gives a clean edge.
const BUILTIN_OVERSAMPLE: u32 = 4;

/// A binary silhouette on a square canvas (object = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    /// Width and height of the canvas in pixels.
    pub size: u32,
    /// Row-major, 0 or 1.
    pub data: Vec<u8>,
    /// Number of object pixels.
    pub area: u32,
    /// The object's principal axes, all its pieces together (the global level lays
    /// the word along them, or along each piece's own; see [`Mask::pieces`]).
    pub frame: PcaFrame,
    /// Pieces of the source image dropped as specks (below [`PIECE_SHARE`] of the
    /// object's ink); 0 for a canvas read back with [`Mask::from_canvas_png`],
    /// which holds only what was kept (a service's task carries the count).
    pub dropped_specks: u32,
}

/// Why an image cannot be a mask.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MaskError {
    /// Not PNG, JPEG or WebP, corrupt, or over the side limit.
    #[error("the mask is not an image that can be read (PNG, JPEG or WebP): {reason}")]
    NotAnImage {
        /// What the decoder said.
        reason: String,
    },
    /// One flat colour: nothing to separate from the background.
    #[error("the mask image has no object: it is blank (a single flat colour, or fully transparent)")]
    Empty,
    /// The object is too small to hold a word.
    #[error("the object covers only {percent:.2}% of the mask image; it must cover at least 1%")]
    TooSmall {
        /// The object's share of the image.
        percent: f32,
    },
    /// The object leaves no background to tell its outline by.
    #[error("the object covers {percent:.1}% of the mask image, leaving no background; it must cover at most 95%")]
    TooLarge {
        /// The object's share of the image.
        percent: f32,
    },
    /// No built-in shape has this name or synonym.
    #[error("{}", unknown_shape(name, closest))]
    UnknownShape {
        /// The name asked for.
        name: String,
        /// The closest names, best first.
        closest: Vec<String>,
    },
    /// No built-in shape matches this free-text concept.
    #[error("{}", unknown_concept(concept, closest))]
    UnknownConcept {
        /// The concept asked for.
        concept: String,
        /// The closest names, best first.
        closest: Vec<String>,
    },
    /// A mask file that cannot be read.
    #[error("the mask file '{path}' cannot be read: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// A stored (binarised) mask was asked for at a size it was not stored at.
    #[error("the job's mask was stored at {sizes:?} pixels, not at {size}")]
    NotStored {
        /// The size asked for.
        size: u32,
        /// The sizes stored.
        sizes: Vec<u32>,
    },
}

fn unknown_shape(name: &str, closest: &[String]) -> String {
    if closest.is_empty() {
        format!("unknown shape '{name}'; none of the built-in shapes has a similar name")
    } else {
        format!("unknown shape '{name}'; did you mean: {}", closest.join(", "))
    }
}

fn unknown_concept(concept: &str, closest: &[String]) -> String {
    if closest.is_empty() {
        format!("no built-in shape matches the concept '{concept}' by name or keyword, and none has a similar name")
    } else {
        format!(
            "no built-in shape matches the concept '{concept}' by name or keyword; close names: {}",
            closest.join(", ")
        )
    }
}

impl Mask {
    /// A mask from an encoded image (PNG, JPEG or WebP, guessed from the content).
    ///
    /// ```
    /// # let png = mst::mask::Mask::builtin("fish", 64).unwrap().to_png();
    /// let mask = mst::mask::Mask::from_bytes(&png, 128).unwrap();
    /// assert_eq!(mask.size, 128);
    /// assert!(mask.frame.direction.x >= 0.0);
    /// ```
    pub fn from_bytes(bytes: &[u8], size: u32) -> Result<Mask, MaskError> {
        Ok(Mask::from_bytes_at(bytes, &[size])?.remove(0))
    }

    /// The mask of an encoded image on each of several canvases, decoding it once.
    ///
    /// ```
    /// # let png = mst::mask::Mask::builtin("fish", 64).unwrap().to_png();
    /// let masks = mst::mask::Mask::from_bytes_at(&png, &[64, 128]).unwrap();
    /// assert_eq!(masks.iter().map(|m| m.size).collect::<Vec<_>>(), [64, 128]);
    /// ```
    pub fn from_bytes_at(bytes: &[u8], sizes: &[u32]) -> Result<Vec<Mask>, MaskError> {
        let planes = decode::decode(bytes)?;
        let object = pieces::object(load::binarise(&planes))?;
        drop(planes);
        sizes.iter().map(|&size| pieces::fitted(&object, size)).collect()
    }

    /// A mask from an image file.
    pub fn from_path(path: &Path, size: u32) -> Result<Mask, MaskError> {
        let bytes = std::fs::read(path)
            .map_err(|e| MaskError::Io { path: path.display().to_string(), reason: e.to_string() })?;
        Mask::from_bytes(&bytes, size)
    }

    /// A built-in shape by name or synonym (case-insensitive); see [`shapes::all`].
    pub fn builtin(name: &str, size: u32) -> Result<Mask, MaskError> {
        let shape = shapes::find(name)?;
        Mask::from_bitmap(shapes::rasterise(shape, (size * BUILTIN_OVERSAMPLE).clamp(256, 4096)), size)
    }

    fn from_bitmap(b: Bitmap, size: u32) -> Result<Mask, MaskError> {
        pieces::fitted(&pieces::object(b)?, size)
    }

    /// A canvas as [`Mask::to_png`] wrote it, taken back as it is (no refit): how a
    /// mask binarised once is read by every later stage. The image must be `size`²
    /// (a small grey PNG; anything larger is refused before decoding).
    ///
    /// ```
    /// let mask = mst::mask::Mask::builtin("fish", 64).unwrap();
    /// assert_eq!(mst::mask::Mask::from_canvas_png(&mask.to_png(), 64).unwrap(), mask);
    /// ```
    pub fn from_canvas_png(bytes: &[u8], size: u32) -> Result<Mask, MaskError> {
        let bad = |reason: String| MaskError::NotAnImage { reason };
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes));
        reader.set_format(image::ImageFormat::Png);
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(size);
        limits.max_image_height = Some(size);
        reader.limits(limits);
        let img = reader.decode().map_err(|e| bad(format!("the stored mask: {e}")))?.to_luma8();
        if img.width() != size || img.height() != size {
            return Err(bad(format!("the stored mask is {}×{}, not {size}²", img.width(), img.height())));
        }
        let b = Bitmap { w: size, h: size, data: img.as_raw().iter().map(|&v| (v < 128) as u8).collect() };
        let area = b.count();
        if area == 0 {
            return Err(MaskError::Empty);
        }
        Ok(Mask { size, area, frame: pca::frame(&b), data: b.data, dropped_specks: 0 })
    }

    /// Whether pixel `(x, y)` is object; false outside the canvas.
    pub fn get(&self, x: u32, y: u32) -> bool {
        x < self.size && y < self.size && self.data[(y * self.size + x) as usize] != 0
    }

    /// The object's share of the canvas.
    pub fn fraction(&self) -> f32 {
        self.area as f32 / (self.size as f32 * self.size as f32)
    }

    /// The object cut top to bottom into bands holding `shares` of its area
    /// (in order, normalised), each a mask of its own on the same canvas
    /// (its own area and PCA frame): the rows a word broken over lines is
    /// laid in. A band whose share the rows cannot hold is empty.
    ///
    /// ```
    /// let cat = mst::mask::Mask::builtin("cat", 64).unwrap();
    /// let bands = cat.bands(&[1.0, 1.0]);
    /// assert_eq!(bands[0].area + bands[1].area, cat.area);
    /// assert!(bands[0].frame.centre.y < bands[1].frame.centre.y);
    /// ```
    pub fn bands(&self, shares: &[f32]) -> Vec<Mask> {
        let total: f32 = shares.iter().map(|s| s.max(0.0)).sum::<f32>().max(1e-9);
        let per_row: Vec<u32> =
            (0..self.size).map(|y| (0..self.size).filter(|&x| self.get(x, y)).count() as u32).collect();
        let (mut out, mut y, mut done, mut want) = (Vec::with_capacity(shares.len()), 0u32, 0u32, 0.0f32);
        for (k, s) in shares.iter().enumerate() {
            want += s.max(0.0) / total * self.area as f32;
            let start = y;
            // A row goes to this band while it brings the band nearer its share.
            while y < self.size && (k + 1 == shares.len() || (done as f32 + 0.5 * per_row[y as usize] as f32) < want) {
                done += per_row[y as usize];
                y += 1;
            }
            let mut data = vec![0u8; self.data.len()];
            let rows = (start * self.size) as usize..(y * self.size) as usize;
            data[rows.clone()].copy_from_slice(&self.data[rows]);
            let b = Bitmap { w: self.size, h: self.size, data };
            out.push(Mask { size: self.size, area: b.count(), frame: pca::frame(&b), data: b.data, dropped_specks: 0 });
        }
        out
    }

    /// Black object on white, 8-bit grey PNG (the `mask.png` artifact).
    pub fn to_png(&self) -> Vec<u8> {
        let px: Vec<u8> = self.data.iter().map(|&v| if v != 0 { 0 } else { 255 }).collect();
        let img = image::GrayImage::from_raw(self.size, self.size, px).expect("size² pixels");
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).expect("PNG encoding to memory");
        out.into_inner()
    }
}

#[cfg(test)]
mod tests;
