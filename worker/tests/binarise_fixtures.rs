//! The masks the engine makes of three small images, committed next to the images in
//! `tests/fixtures/binarise/`. The studio's preview copies the engine's binarisation in
//! JavaScript (`server/studio/mask.js`), and its unit test compares that copy with these
//! same files; this test re-derives them with the engine, so a change to the engine's
//! rule fails here until the fixtures (and then the JS copy) follow.
//!
//! The images are built so that the engine's later steps (fill holes, keep the largest
//! piece, fit into the canvas) change nothing: one solid piece, no holes, already in a
//! 50×50 canvas at the engine's padding (an object 44 = 50·(1 − 2·0.06) pixels wide, with
//! even margins), so the mask is the binarisation itself, pixel for pixel.
//! - `grey-on-white`: opaque, a tinted dark object on a light background whose levels
//!   overlap a fixed threshold of 128 (only Otsu's threshold separates them);
//! - `light-on-dark`: the same inverted (the object is the class off the border);
//! - `alpha`: transparency with edges at alpha 127/128, over stripes that luminance
//!   would take as the object.
//!
//! `MST_BLESS=1 cargo test -p mst-worker --test binarise_fixtures` rewrites the files
//! (images from the code below, masks from the engine).

use std::path::{Path, PathBuf};

use mst::mask::Mask;

const SIZE: u32 = 50;
const NAMES: [&str; 3] = ["grey-on-white", "light-on-dark", "alpha"];

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/binarise")
}

/// A fish with a notch for a mouth (a concavity, not a hole), at pixel centres.
fn fish(x: u32, y: u32) -> bool {
    let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
    let body = ((cx - 19.5) / 16.8).powi(2) + ((cy - 25.0) / 14.6).powi(2) <= 1.0;
    let tail = (33.0..=47.0).contains(&cx) && (cy - 25.0).abs() <= (cx - 33.0) * 0.75 && (cy - 25.0).abs() <= 10.0;
    let mouth = cx < 11.0 && (1.0..=1.0 + (11.0 - cx) * 0.6).contains(&(cy - 25.0));
    (body || tail) && !mouth
}

/// Deterministic noise in `-a..=a`.
fn noise(x: u32, y: u32, a: i32) -> i32 {
    ((x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)) % (2 * a as u32 + 1)) as i32 - a
}

fn level(v: i32) -> u8 {
    v.clamp(0, 255) as u8
}

/// The fixture image `name`, RGBA.
fn image(name: &str) -> image::RgbaImage {
    image::RgbaImage::from_fn(SIZE, SIZE, |x, y| {
        let on = fish(x, y);
        // Object 60…150 brightening left to right, background 175…235 down the image.
        let v = if on {
            60 + (90 * x / SIZE) as i32 + noise(x, y, 10)
        } else {
            175 + (60 * y / SIZE) as i32 + noise(x, y, 8)
        };
        let (dr, dg, db) = if on { (-12, 4, 16) } else { (8, 0, -20) }; // a tint, so the luminance weights matter
        match name {
            "grey-on-white" => image::Rgba([level(v + dr), level(v + dg), level(v + db), 255]),
            "light-on-dark" => image::Rgba([level(255 - v + dr), level(255 - v + dg), level(255 - v + db), 255]),
            _ => {
                let edge = [(0, 1), (2, 1), (1, 0), (1, 2)].iter().any(|&(dx, dy)| {
                    let (nx, ny) = ((x + dx).wrapping_sub(1), (y + dy).wrapping_sub(1));
                    nx < SIZE && ny < SIZE && fish(nx, ny) != on
                });
                let a = match (on, edge) {
                    (true, false) => 255,
                    (true, true) => 128,
                    (false, true) => 127,
                    (false, false) => 0,
                };
                let s = if x % 8 < 4 { 30 } else { 220 };
                image::Rgba([s, s, s, a])
            }
        }
    })
}

fn write_pam(path: &Path, img: &image::RgbaImage) {
    let mut out = format!(
        "P7\nWIDTH {}\nHEIGHT {}\nDEPTH 4\nMAXVAL 255\nTUPLTYPE RGB_ALPHA\nENDHDR\n",
        img.width(),
        img.height()
    )
    .into_bytes();
    out.extend_from_slice(img.as_raw());
    std::fs::write(path, out).unwrap();
}

fn read_pam(path: &Path) -> image::RgbaImage {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let end = b"ENDHDR\n";
    let at = bytes.windows(end.len()).position(|w| w == end).expect("a PAM header") + end.len();
    let header = std::str::from_utf8(&bytes[..at]).unwrap();
    let field = |k: &str| header.lines().find_map(|l| l.strip_prefix(k)).map(str::trim).unwrap();
    let (w, h) = (field("WIDTH ").parse().unwrap(), field("HEIGHT ").parse().unwrap());
    assert_eq!((field("DEPTH "), field("TUPLTYPE ")), ("4", "RGB_ALPHA"));
    image::RgbaImage::from_raw(w, h, bytes[at..].to_vec()).expect("width × height × 4 bytes")
}

/// Plain PBM: `1` is black, the object; one text row per pixel row.
fn to_pbm(size: u32, data: &[u8]) -> String {
    let mut s = format!("P1\n{size} {size}\n");
    for row in data.chunks(size as usize) {
        s.extend(row.iter().map(|&v| if v != 0 { '1' } else { '0' }));
        s.push('\n');
    }
    s
}

/// What the engine makes of the image, through the same door as an upload (PNG bytes).
fn engine_mask(img: &image::RgbaImage) -> Mask {
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png).unwrap();
    Mask::from_bytes(png.get_ref(), SIZE).unwrap()
}

/// With `MST_BLESS` set, rewrites the fixtures, once, before either test reads them
/// (the tests run in parallel).
fn bless() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("MST_BLESS").is_none() {
            return;
        }
        std::fs::create_dir_all(dir()).unwrap();
        for name in NAMES {
            let img = image(name);
            write_pam(&dir().join(format!("{name}.pam")), &img);
            let m = engine_mask(&img);
            std::fs::write(dir().join(format!("{name}.pbm")), to_pbm(m.size, &m.data)).unwrap();
        }
    });
}

#[test]
fn the_committed_masks_are_what_the_engine_makes_of_the_committed_images() {
    bless();
    for name in NAMES {
        let img = read_pam(&dir().join(format!("{name}.pam")));
        let m = engine_mask(&img);
        let want = std::fs::read_to_string(dir().join(format!("{name}.pbm"))).unwrap();
        assert_eq!(
            to_pbm(m.size, &m.data),
            want,
            "{name}: the engine's mask changed (MST_BLESS=1 rewrites the fixtures)"
        );
        // A fixture that lost its object would compare equal and test nothing.
        assert!((0.3..0.7).contains(&m.fraction()), "{name}: object share {}", m.fraction());
    }
}

/// The images are made by the code above: a fixture edited by hand (or a generator
/// changed without re-blessing) is caught before it silently stops meaning what the
/// module docs say.
#[test]
fn the_committed_images_are_the_generated_ones() {
    bless();
    for name in NAMES {
        assert!(read_pam(&dir().join(format!("{name}.pam"))) == image(name), "{name}.pam differs from image({name:?})");
    }
}
