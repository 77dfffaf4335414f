//! Decoding an uploaded image with bounded memory.
//!
//! The side limit is checked from the header before any pixel is decoded. A PNG is
//! then read row by row (the `png` crate's row reader) and each row box-averaged into
//! planes of at most [`DECODE_SIDE`] a side as it arrives ([`super::shrink`]), so an
//! 8192² upload costs a few MB, not the 256 MB of its RGBA pixels. A JPEG has its DCT
//! undone at the smallest of 1/8, 1/4, 1/2 or 1 of its size that still covers
//! [`DECODE_SIDE`] (`jpeg-decoder`'s scaled IDCT), so an 8192² baseline JPEG costs its
//! 2048² pixels; a progressive JPEG keeps every coefficient until its last scan, so it
//! is read up to [`MAX_PROGRESSIVE_SIDE`]. WebP has no scaled or row decoder: it is
//! decoded whole, up to [`MAX_WEBP_SIDE`]. At most [`CONCURRENT`] decodes run at once
//! in the process, whatever the number of requests or worker threads.

use std::io::Cursor;
use std::sync::{Condvar, Mutex};

use image::{DynamicImage, ImageFormat, ImageReader, Limits};
use jpeg_decoder::{CodingProcess, PixelFormat};

use super::MaskError;
use super::shrink::{Planes, Shrink, pixels};

/// Images wider or taller than this are refused before decoding: a mask
/// needs a few hundred pixels, and a huge header must not exhaust memory.
pub(crate) const MAX_SIDE: u32 = 8192;
/// Images are averaged down to at most this a side as they are read: four times the
/// local level's 512² canvas, so an object a quarter of the image's width still fills
/// that canvas at full resolution, and planes of a few MB at most.
pub(crate) const DECODE_SIDE: u32 = 2048;
/// The largest progressive JPEG, a side: its coefficients (2 bytes a sample, up to
/// three full-size components) are held whole, 100 MB at most at this side.
pub(crate) const MAX_PROGRESSIVE_SIDE: u32 = 4096;
/// The largest WebP, a side: decoded whole, 64 MB of RGBA at most at this side.
pub(crate) const MAX_WEBP_SIDE: u32 = 4096;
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
        Some(ImageFormat::Jpeg) => jpeg_scaled(bytes),
        Some(ImageFormat::WebP) => webp_whole(bytes),
        Some(other) => Err(not(format!("it is {other:?}, not PNG, JPEG or WebP"))),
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

/// A JPEG, its DCT undone at the smallest scale that still covers [`DECODE_SIDE`] on
/// its long side, then averaged down like any other image.
fn jpeg_scaled(bytes: &[u8]) -> Result<Planes, MaskError> {
    let mut decoder = jpeg_decoder::Decoder::new(Cursor::new(bytes));
    decoder.read_info().map_err(|e| not(e.to_string()))?;
    let info = decoder.info().ok_or_else(|| not("its JPEG header is incomplete"))?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    check_side(w, h)?;
    if info.coding_process == CodingProcess::DctProgressive && w.max(h) > MAX_PROGRESSIVE_SIDE {
        return Err(not(format!(
            "it is a progressive JPEG of {w}×{h} pixels; progressive JPEGs are read up to \
             {MAX_PROGRESSIVE_SIDE} a side (baseline JPEG and PNG up to {MAX_SIDE}): save it as a baseline \
             JPEG or a PNG, or smaller"
        )));
    }
    // The long side asked for is DECODE_SIDE; the scale chosen covers it.
    let long = w.max(h);
    let want = |side: u32| (u64::from(side) * u64::from(DECODE_SIDE.min(long)) / u64::from(long)).max(1) as u16;
    let (sw, sh) = decoder.scale(want(w), want(h)).map_err(|e| not(e.to_string()))?;
    let (sw, sh) = (u32::from(sw), u32::from(sh));
    // The scaled pixels and nothing larger (4 bytes a pixel for CMYK).
    decoder.set_max_decoding_buffer_size(sw as usize * sh as usize * 4);
    let data = decoder.decode().map_err(|e| not(e.to_string()))?;
    let mut shrink = Shrink::new(sw, sh, DECODE_SIDE, true);
    let width = sw as usize;
    match info.pixel_format {
        PixelFormat::L8 => feed_rows(&mut shrink, &data, width, 1),
        PixelFormat::RGB24 => feed_rows(&mut shrink, &data, width, 3),
        // Big-endian 16-bit grey: the high byte is the 8-bit value.
        PixelFormat::L16 => {
            let grey: Vec<u8> = data.chunks_exact(2).map(|p| p[0]).collect();
            feed_rows(&mut shrink, &grey, width, 1)
        }
        PixelFormat::CMYK32 => {
            let rgb: Vec<u8> = data.chunks_exact(4).flat_map(cmyk_to_rgb).collect();
            feed_rows(&mut shrink, &rgb, width, 3)
        }
    }
    Ok(shrink.finish())
}

/// CMYK as `jpeg-decoder` returns it (0: no ink) to RGB: (1 − c)(1 − k).
fn cmyk_to_rgb(p: &[u8]) -> [u8; 3] {
    let k = 255 - u16::from(p[3]);
    [p[0], p[1], p[2]].map(|c| ((255 - u16::from(c)) * k / 255) as u8)
}

/// A WebP, decoded whole (the side checked from the header first), then shrunk.
fn webp_whole(bytes: &[u8]) -> Result<Planes, MaskError> {
    let open = || ImageReader::with_format(Cursor::new(bytes), ImageFormat::WebP);
    let (w, h) = open().into_dimensions().map_err(|e| not(e.to_string()))?;
    check_side(w, h)?;
    if w.max(h) > MAX_WEBP_SIDE {
        return Err(not(format!(
            "it is a WebP of {w}×{h} pixels; WebP is read up to {MAX_WEBP_SIDE} a side (PNG and baseline JPEG \
             up to {MAX_SIDE}): save it as a PNG, or smaller"
        )));
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_WEBP_SIDE);
    limits.max_image_height = Some(MAX_WEBP_SIDE);
    limits.max_alloc = Some(u64::from(MAX_WEBP_SIDE).pow(2) * 4 + (1 << 20));
    let mut reader = open();
    reader.limits(limits);
    let img = reader.decode().map_err(|e| not(e.to_string()))?;
    let (w, h) = (img.width(), img.height());
    let mut shrink = Shrink::new(w, h, DECODE_SIDE, true);
    match &img {
        DynamicImage::ImageLuma8(i) => feed_rows(&mut shrink, i.as_raw(), w as usize, 1),
        DynamicImage::ImageLumaA8(i) => feed_rows(&mut shrink, i.as_raw(), w as usize, 2),
        DynamicImage::ImageRgb8(i) => feed_rows(&mut shrink, i.as_raw(), w as usize, 3),
        DynamicImage::ImageRgba8(i) => feed_rows(&mut shrink, i.as_raw(), w as usize, 4),
        other => feed_rows(&mut shrink, other.to_rgba8().as_raw(), w as usize, 4),
    }
    Ok(shrink.finish())
}

/// Whole rows, top to bottom, into the accumulator.
fn feed_rows(shrink: &mut Shrink, data: &[u8], width: usize, channels: usize) {
    for (y, row) in data.chunks_exact(width * channels).enumerate() {
        shrink.add(y as u32, 0, 1, pixels(row, channels));
    }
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

    const JPEGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/jpeg");

    fn encoded(img: DynamicImage, format: ImageFormat) -> Vec<u8> {
        let mut bytes = Vec::new();
        img.write_to(&mut Cursor::new(&mut bytes), format).unwrap();
        bytes
    }

    /// Left half black, right half white.
    fn halves(w: u32, h: u32) -> DynamicImage {
        DynamicImage::ImageRgb8(image::RgbImage::from_fn(w, h, |x, _| [if x < w / 2 { 0 } else { 255 }; 3].into()))
    }

    #[test]
    fn a_large_jpeg_is_decoded_at_a_quarter_of_its_size() {
        // 8192 wide: the DCT is undone at 1/4 (2048 covers DECODE_SIDE), not at full size.
        let p = decode(&encoded(halves(8192, 64), ImageFormat::Jpeg)).unwrap();
        assert_eq!((p.w, p.h), (2048, 16));
        assert!(p.lum[..1000].iter().all(|&l| l < 16) && p.lum[1048..2048].iter().all(|&l| l > 239));
        // A small one is decoded at full size, like the old whole decode.
        let p = decode(&encoded(halves(300, 20), ImageFormat::Jpeg)).unwrap();
        assert_eq!((p.w, p.h), (300, 20));
    }

    #[test]
    fn a_progressive_jpeg_is_read_up_to_its_side_limit() {
        let read = |name: &str| std::fs::read(format!("{JPEGS}/{name}")).unwrap();
        let err = decode(&read("progressive-4100.jpg")).unwrap_err().to_string();
        assert!(err.contains("progressive JPEG of 4100×16 pixels") && err.contains("up to 4096 a side"), "{err}");
        let p = decode(&read("progressive-64.jpg")).unwrap();
        assert_eq!((p.w, p.h), (64, 48));
        let at = |x: usize, y: usize| p.lum[y * 64 + x];
        assert!(at(32, 24) < 40 && at(2, 2) > 215, "the disc and the background: {} {}", at(32, 24), at(2, 2));
    }

    #[test]
    fn a_webp_is_read_up_to_its_side_limit() {
        let err = decode(&encoded(halves(4100, 8), ImageFormat::WebP)).unwrap_err().to_string();
        assert!(err.contains("WebP of 4100×8 pixels") && err.contains("up to 4096 a side"), "{err}");
        let p = decode(&encoded(halves(4096, 8), ImageFormat::WebP)).unwrap();
        assert_eq!((p.w, p.h), (2048, 4), "decoded whole, then averaged down");
        assert!(p.lum[0] == 0 && p.lum[2047] == 255);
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
