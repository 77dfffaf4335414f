//! Decoding an uploaded image with bounded memory.
//!
//! The side limit is checked from the header before any pixel is decoded. A PNG is
//! then read row by row (the `png` crate's row reader) and each row box-averaged into
//! planes of at most [`DECODE_SIDE`] a side as it arrives ([`super::shrink`]), so an
//! 8192² upload costs a few MB, not the 256 MB of its RGBA pixels. JPEG and WebP are
//! decoded whole by `image` (their decoders have no row reader) and shrunk the same
//! way. At most [`CONCURRENT`] decodes run at once in the process, whatever the number
//! of requests or worker threads.

use std::io::Cursor;
use std::sync::{Condvar, Mutex};

use image::{DynamicImage, ImageFormat, ImageReader, Limits};

use super::MaskError;
use super::shrink::{Planes, Shrink, pixels};

/// Images wider or taller than this are refused before decoding: a mask
/// needs a few hundred pixels, and a huge header must not exhaust memory.
pub(crate) const MAX_SIDE: u32 = 8192;
/// Images are averaged down to at most this a side as they are read: four times the
/// local level's 512² canvas, so an object a quarter of the image's width still fills
/// that canvas at full resolution, and planes of a few MB at most.
pub(crate) const DECODE_SIDE: u32 = 2048;
/// Decodes at once in this process; more wait their turn.
pub(crate) const CONCURRENT: usize = 2;

fn not(reason: impl Into<String>) -> MaskError {
    MaskError::NotAnImage { reason: reason.into() }
}

/// Decodes PNG, JPEG or WebP (the format is guessed from the content) into planes.
pub(crate) fn decode(bytes: &[u8]) -> Result<Planes, MaskError> {
    let format = image::guess_format(bytes).ok();
    let _turn = Turn::wait();
    match format {
        Some(ImageFormat::Png) => png_rows(bytes),
        Some(_) => whole(bytes),
        None => Err(not("its content is not PNG, JPEG or WebP")),
    }
}

fn check_side(w: u32, h: u32) -> Result<(), MaskError> {
    if w == 0 || h == 0 {
        return Err(not("it has no pixels"));
    }
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(not(format!("it is {w}×{h} pixels; the most is {MAX_SIDE} a side")));
    }
    Ok(())
}

/// A PNG, row by row: 8-bit grey, grey + alpha, RGB or RGBA after expansion
/// (palettes, low bit depths and tRNS expanded, 16-bit samples stripped).
fn png_rows(bytes: &[u8]) -> Result<Planes, MaskError> {
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| not(e.to_string()))?;
    let (w, h, interlaced) = {
        let info = reader.info();
        (info.width, info.height, info.interlaced)
    };
    check_side(w, h)?;
    let channels = reader.output_color_type().0.samples();
    let mut shrink = Shrink::new(w, h, DECODE_SIDE, !interlaced);
    let mut passes = Adam7::new(w, h, interlaced);
    while let Some(row) = reader.next_row().map_err(|e| not(e.to_string()))? {
        let Some((y, x0, dx)) = passes.next() else { break };
        shrink.add(y, x0, dx, pixels(row.data(), channels));
    }
    Ok(shrink.finish())
}

/// Where each row the PNG reader returns lies in the image: `(y, x0, dx)`. Plain
/// images give rows top to bottom; Adam7 gives seven passes of sub-sampled rows, in
/// the order the `png` crate walks them (passes with no pixels skipped).
struct Adam7 {
    w: u32,
    h: u32,
    interlaced: bool,
    pass: usize,
    line: u32,
}

/// Adam7's passes: `(x step, x offset, y step, y offset)`.
const PASSES: [(u32, u32, u32, u32); 7] =
    [(8, 0, 8, 0), (8, 4, 8, 0), (4, 0, 8, 4), (4, 2, 4, 0), (2, 0, 4, 2), (2, 1, 2, 0), (1, 0, 2, 1)];

impl Adam7 {
    fn new(w: u32, h: u32, interlaced: bool) -> Adam7 {
        Adam7 { w, h, interlaced, pass: 0, line: 0 }
    }
}

impl Iterator for Adam7 {
    type Item = (u32, u32, u32);

    fn next(&mut self) -> Option<(u32, u32, u32)> {
        if !self.interlaced {
            let y = self.line;
            self.line += 1;
            return (y < self.h).then_some((y, 0, 1));
        }
        while self.pass < PASSES.len() {
            let (dx, x0, dy, y0) = PASSES[self.pass];
            let samples = self.w.saturating_sub(x0).div_ceil(dx);
            let lines = self.h.saturating_sub(y0).div_ceil(dy);
            if self.line < lines && samples > 0 {
                let y = y0 + self.line * dy;
                self.line += 1;
                return Some((y, x0, dx));
            }
            self.pass += 1;
            self.line = 0;
        }
        None
    }
}

/// JPEG and WebP: decoded whole (the side checked from the header first), then shrunk.
fn whole(bytes: &[u8]) -> Result<Planes, MaskError> {
    let mut reader = ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| not(e.to_string()))?;
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(512 << 20);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| not(e.to_string()))?;
    check_side(img.width(), img.height())?;
    let (w, h) = (img.width(), img.height());
    let mut shrink = Shrink::new(w, h, DECODE_SIDE, true);
    let mut feed = |bytes: &[u8], channels: usize| {
        for (y, row) in bytes.chunks_exact(w as usize * channels).enumerate() {
            shrink.add(y as u32, 0, 1, pixels(row, channels));
        }
    };
    match &img {
        DynamicImage::ImageLuma8(i) => feed(i.as_raw(), 1),
        DynamicImage::ImageLumaA8(i) => feed(i.as_raw(), 2),
        DynamicImage::ImageRgb8(i) => feed(i.as_raw(), 3),
        DynamicImage::ImageRgba8(i) => feed(i.as_raw(), 4),
        other => feed(other.to_rgba8().as_raw(), 4),
    }
    Ok(shrink.finish())
}

/// A turn at decoding: at most [`CONCURRENT`] are out at once.
struct Turn;

static TAKEN: Mutex<usize> = Mutex::new(0);
static FREED: Condvar = Condvar::new();

impl Turn {
    fn wait() -> Turn {
        let mut taken = TAKEN.lock().unwrap_or_else(|e| e.into_inner());
        while *taken >= CONCURRENT {
            taken = FREED.wait(taken).unwrap_or_else(|e| e.into_inner());
        }
        *taken += 1;
        Turn
    }
}

impl Drop for Turn {
    fn drop(&mut self) {
        *TAKEN.lock().unwrap_or_else(|e| e.into_inner()) -= 1;
        FREED.notify_one();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/png");

    #[test]
    fn interlaced_and_plain_pngs_decode_alike() {
        // The same 41×33 RGBA picture, written by tests/fixtures/png/make.py.
        let read = |name: &str| std::fs::read(format!("{FIXTURES}/{name}")).unwrap();
        let (plain, adam7) = (read("plain.png"), read("adam7.png"));
        let a = decode(&plain).unwrap();
        assert_eq!(decode(&adam7).unwrap(), a, "Adam7 rows land where they belong");
        assert!(a.transparent);
        let want = image::load_from_memory(&plain).unwrap().to_rgba8();
        let lum: Vec<u8> = want.pixels().map(|p| super::super::shrink::luma(p[0], p[1], p[2])).collect();
        assert_eq!(a.lum, lum, "at this size nothing is averaged");
        assert_eq!(a.alpha, want.pixels().map(|p| p[3]).collect::<Vec<u8>>());
    }

    #[test]
    fn a_side_over_the_limit_is_refused_from_the_header() {
        // A valid header claiming 9000×10: refused before a row is read.
        let img = DynamicImage::ImageLuma8(image::GrayImage::new(9000, 10));
        let mut bytes = Vec::new();
        img.write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png).unwrap();
        let err = decode(&bytes).unwrap_err();
        assert!(err.to_string().contains("9000×10 pixels; the most is 8192 a side"), "{err}");
    }

    #[test]
    fn a_large_image_is_shrunk_as_it_is_read() {
        let img = DynamicImage::ImageLuma8(image::GrayImage::from_fn(4100, 300, |x, _| [(x % 2 * 255) as u8].into()));
        let mut bytes = Vec::new();
        img.write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png).unwrap();
        let p = decode(&bytes).unwrap();
        // Factor 3 (4100 / 2048, rounded up): 1367 × 100 cells, alternating columns averaged.
        assert_eq!((p.w, p.h), (1367, 100));
        assert!(p.lum[..1366].iter().all(|&l| l == 85 || l == 170), "{:?}", &p.lum[..6]);
    }
}
