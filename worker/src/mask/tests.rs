//! Mask pipeline tests on synthetic images and the built-in library.

use super::*;
use glam::Vec2;
use image::{Rgba, RgbaImage};

fn png(img: &RgbaImage) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// An ellipse with semi-axes `a` (along `angle`) and `b`, centred in a
/// `w` × `h` image, `fg` inside and `bg` outside.
fn ellipse(w: u32, h: u32, a: f32, b: f32, angle: f32, fg: Rgba<u8>, bg: Rgba<u8>) -> RgbaImage {
    let (c, s) = (angle.cos(), angle.sin());
    RgbaImage::from_fn(w, h, |x, y| {
        let p = Vec2::new(x as f32 + 0.5 - w as f32 / 2.0, y as f32 + 0.5 - h as f32 / 2.0);
        let (u, v) = (p.x * c + p.y * s, -p.x * s + p.y * c);
        if (u / a).powi(2) + (v / b).powi(2) <= 1.0 { fg } else { bg }
    })
}

const BLACK: Rgba<u8> = Rgba([20, 20, 20, 255]);
const WHITE: Rgba<u8> = Rgba([240, 240, 240, 255]);
const CLEAR: Rgba<u8> = Rgba([0, 0, 0, 0]);

#[test]
fn a_circle_fills_the_padded_canvas() {
    // Filled circle: its box fits the canvas less padding, so the fraction is π/4 · (1 − 2p)².
    let want = std::f32::consts::FRAC_PI_4 * (1.0 - 2.0 * DEFAULT_PADDING).powi(2);
    let cases = [
        ellipse(300, 200, 60.0, 60.0, 0.0, BLACK, WHITE),
        ellipse(300, 200, 60.0, 60.0, 0.0, WHITE, BLACK),
        ellipse(300, 200, 60.0, 60.0, 0.0, Rgba([200, 30, 30, 255]), CLEAR),
    ];
    for (k, img) in cases.iter().enumerate() {
        let m = Mask::from_bytes(&png(img), 128).unwrap();
        assert_eq!(m.size, 128);
        assert_eq!(m.data.len(), 128 * 128);
        assert!((m.fraction() - want).abs() < 0.02, "case {k}: fraction {}", m.fraction());
        assert!((m.frame.centre - Vec2::splat(64.0)).length() < 1.0, "case {k}: {:?}", m.frame.centre);
        assert!(m.get(64, 64) && !m.get(2, 2) && !m.get(500, 0));
    }
}

#[test]
fn an_ellipse_gives_its_major_axis() {
    let angle = 0.5f32; // about 29° below the x axis on screen (y down)
    let img = ellipse(400, 400, 150.0, 50.0, angle, BLACK, WHITE);
    let m = Mask::from_bytes(&png(&img), 200).unwrap();
    let f = m.frame;
    assert!(f.direction.angle_to(Vec2::new(angle.cos(), angle.sin())).abs() < 0.02, "{:?}", f.direction);
    assert!(f.direction.x >= 0.0 && (f.direction.length() - 1.0).abs() < 1e-5);
    assert!(f.normal.dot(f.direction).abs() < 1e-5);
    let (along, across) = (f.along.1 - f.along.0, f.across.1 - f.across.0);
    assert!((along / across - 3.0).abs() < 0.15, "along {along}, across {across}");
    // Steeper than 90°: the axis is flipped to point right.
    let img = ellipse(400, 400, 150.0, 50.0, 2.5, BLACK, WHITE);
    let f = Mask::from_bytes(&png(&img), 200).unwrap().frame;
    assert!(f.direction.x >= 0.0);
    assert!(
        f.direction
            .angle_to(Vec2::new((2.5f32 - std::f32::consts::PI).cos(), (2.5f32 - std::f32::consts::PI).sin()))
            .abs()
            < 0.02
    );
}

#[test]
fn holes_are_filled_and_specks_are_dropped_and_counted() {
    // A ring (with a hole) and three small separate blobs, each under 2% of the ink.
    let img = RgbaImage::from_fn(200, 200, |x, y| {
        let d = Vec2::new(x as f32 - 80.0, y as f32 - 100.0).length();
        let blob = [(175.0, 30.0), (175.0, 170.0), (20.0, 190.0)]
            .iter()
            .any(|&(bx, by)| Vec2::new(x as f32 - bx, y as f32 - by).length() < 6.0);
        if (30.0..=60.0).contains(&d) || blob { BLACK } else { WHITE }
    });
    let m = Mask::from_bytes(&png(&img), 100).unwrap();
    assert!(m.get(50, 50), "the ring's hole is filled");
    let want = std::f32::consts::FRAC_PI_4 * (1.0 - 2.0 * DEFAULT_PADDING).powi(2);
    assert!((m.fraction() - want).abs() < 0.02, "the blobs are dropped: {}", m.fraction());
    assert!((m.frame.centre - Vec2::splat(50.0)).length() < 1.0);
    assert_eq!((m.dropped_specks, m.pieces().len()), (3, 1));
    // Exactly the mask of the ring alone.
    let ring = RgbaImage::from_fn(200, 200, |x, y| {
        let d = Vec2::new(x as f32 - 80.0, y as f32 - 100.0).length();
        if (30.0..=60.0).contains(&d) { BLACK } else { WHITE }
    });
    let alone = Mask::from_bytes(&png(&ring), 100).unwrap();
    assert_eq!((alone.data == m.data, alone.dropped_specks), (true, 0));
}

/// Filled discs `(cx, cy, r)` on white.
fn discs(w: u32, h: u32, discs: &[(f32, f32, f32)]) -> RgbaImage {
    RgbaImage::from_fn(w, h, |x, y| {
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        if discs.iter().any(|&(cx, cy, r)| p.distance(Vec2::new(cx, cy)) < r) { BLACK } else { WHITE }
    })
}

#[test]
fn every_piece_above_the_share_is_kept() {
    // Two discs, and a third just above 2% of the ink.
    let m = Mask::from_bytes(
        &png(&discs(400, 200, &[(100.0, 100.0, 60.0), (290.0, 100.0, 60.0), (380.0, 20.0, 13.0)])),
        128,
    )
    .unwrap();
    let pieces = m.pieces();
    assert_eq!((pieces.len(), m.dropped_specks), (3, 0));
    assert_eq!(pieces.iter().map(|p| p.area).sum::<u32>(), m.area);
    assert!(pieces[0].area.abs_diff(pieces[1].area) < pieces[0].area / 50, "the discs are alike");
    assert!(pieces[2].area < pieces[1].area / 10, "largest first");
    // Each piece's frame is its own: the discs' centres, left and right of the canvas's.
    let xs = [pieces[0].frame.centre.x, pieces[1].frame.centre.x];
    assert!(xs.iter().any(|&x| x < 45.0) && xs.iter().any(|&x| x > 80.0), "{xs:?}");
}

#[test]
fn the_size_checks_apply_to_the_kept_union() {
    // Two discs of 0.6% each: together over the 1% floor (the largest alone is not).
    let r = (0.006f32 * 500.0 * 500.0 / std::f32::consts::PI).sqrt();
    let img = discs(500, 500, &[(120.0, 250.0, r), (380.0, 250.0, r)]);
    let m = Mask::from_bytes(&png(&img), 128).unwrap();
    assert_eq!(m.pieces().len(), 2);
    let one = discs(500, 500, &[(120.0, 250.0, r)]);
    assert!(matches!(Mask::from_bytes(&png(&one), 128), Err(MaskError::TooSmall { .. })));
}

#[test]
fn a_thin_part_cut_loose_by_resampling_is_no_new_piece() {
    // A disc with a 1-pixel thread out to a knob: one piece at the source, but the
    // thread vanishes on a small canvas and the knob would come loose.
    let thread = |img: &mut RgbaImage, y: u32, x0: u32, x1: u32| {
        for x in x0..x1 {
            img.put_pixel(x, y, BLACK);
        }
    };
    let mut one = discs(600, 300, &[(150.0, 150.0, 100.0), (520.0, 150.0, 30.0)]);
    thread(&mut one, 150, 240, 500);
    let m = Mask::from_bytes(&png(&one), 64).unwrap();
    assert_eq!((m.pieces().len(), m.dropped_specks), (1, 0), "one source piece, one canvas piece");
    // The same next to a second, separate disc: two pieces, not three.
    let mut two = discs(900, 300, &[(150.0, 150.0, 100.0), (520.0, 150.0, 30.0), (760.0, 150.0, 100.0)]);
    thread(&mut two, 150, 240, 500);
    let m = Mask::from_bytes(&png(&two), 64).unwrap();
    assert_eq!(m.pieces().len(), 2);
    assert!(!m.get(36, 31) && !m.get(36, 32), "the knob (at x≈36 of 64) is dropped as a sliver");
    // Without the thread the knob is a piece of its own at the source, and stays one.
    let three = discs(900, 300, &[(150.0, 150.0, 100.0), (520.0, 150.0, 30.0), (760.0, 150.0, 100.0)]);
    let m = Mask::from_bytes(&png(&three), 64).unwrap();
    assert_eq!(m.pieces().len(), 3);
    assert!(m.get(36, 31) || m.get(36, 32), "the knob is on the canvas");
}

#[test]
fn jpeg_and_webp_are_read() {
    let img = image::DynamicImage::ImageRgba8(ellipse(120, 120, 40.0, 20.0, 0.0, BLACK, WHITE)).to_rgb8();
    for fmt in [image::ImageFormat::Jpeg, image::ImageFormat::WebP] {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, fmt).unwrap();
        let m = Mask::from_bytes(&out.into_inner(), 64).unwrap();
        assert!(m.frame.direction.x > 0.99, "{fmt:?}: {:?}", m.frame.direction);
    }
}

#[test]
fn bad_images_are_refused_with_reasons() {
    let flat = RgbaImage::from_pixel(50, 50, WHITE);
    assert_eq!(Mask::from_bytes(&png(&flat), 64), Err(MaskError::Empty));
    assert_eq!(Mask::from_bytes(&png(&RgbaImage::from_pixel(50, 50, CLEAR)), 64), Err(MaskError::Empty));

    let tiny = ellipse(400, 400, 10.0, 10.0, 0.0, BLACK, WHITE); // 0.2% of the image
    let err = Mask::from_bytes(&png(&tiny), 64).unwrap_err();
    let MaskError::TooSmall { percent } = err else { panic!("{err}") };
    assert!((percent - 0.196).abs() < 0.02, "{percent}");
    assert!(err.to_string().starts_with("the object covers only 0.2"), "{err}");

    let full = RgbaImage::from_fn(100, 100, |x, y| if x == 0 || y == 0 { CLEAR } else { Rgba([0, 0, 0, 200]) });
    let err = Mask::from_bytes(&png(&full), 64).unwrap_err();
    assert!(matches!(err, MaskError::TooLarge { percent } if percent > 97.0), "{err}");
    let framed = RgbaImage::from_fn(100, 100, |x, y| if x < 1 || y < 1 { WHITE } else { BLACK });
    assert!(matches!(Mask::from_bytes(&png(&framed), 64), Err(MaskError::TooLarge { .. })));

    let err = Mask::from_bytes(b"hello, I am text", 64).unwrap_err();
    assert!(matches!(err, MaskError::NotAnImage { .. }));
    assert!(err.to_string().starts_with("the mask is not an image that can be read"), "{err}");
    let mut truncated = png(&tiny);
    truncated.truncate(60);
    assert!(matches!(Mask::from_bytes(&truncated, 64), Err(MaskError::NotAnImage { .. })));

    let err = Mask::from_path(Path::new("/no/such/mask.png"), 64).unwrap_err();
    assert!(matches!(err, MaskError::Io { .. }) && err.to_string().contains("/no/such/mask.png"), "{err}");
}

#[test]
fn png_round_trip() {
    let m = Mask::builtin("shark", 96).unwrap();
    let back = Mask::from_bytes(&m.to_png(), 96).unwrap();
    let same = m.data.iter().zip(&back.data).filter(|(a, b)| a == b).count();
    assert!(same as f32 > 0.98 * m.data.len() as f32);
}

#[test]
fn every_builtin_shape_loads() {
    use rayon::prelude::*;
    shapes::all().par_iter().for_each(|s| {
        let m = Mask::builtin(s.name, 256).unwrap_or_else(|e| panic!("{}: {e}", s.name));
        assert!((0.10..=0.80).contains(&m.fraction()), "{}: fraction {}", s.name, m.fraction());
        for syn in &s.synonyms {
            assert_eq!(shapes::find(syn).unwrap().name, s.name, "synonym {syn} is ambiguous");
        }
        assert_eq!(shapes::find(s.name).unwrap().name, s.name, "names are unique");
        assert_eq!(shapes::find(s.emoji).unwrap().name, s.name, "{} finds its shape", s.emoji);
    });
    assert!(shapes::all().len() >= 1000, "{} shapes", shapes::all().len());
}

#[test]
fn shape_names_are_forgiving_and_unknown_ones_get_suggestions() {
    assert_eq!(shapes::find("  SHARK ").unwrap().name, "shark");
    assert_eq!(shapes::find("sharks").unwrap().name, "shark");
    assert_eq!(shapes::find("🐈").unwrap().name, "cat");
    assert_eq!(shapes::find("Palm-Tree").unwrap().name, "palm tree");
    let err = Mask::builtin("sharc", 64).unwrap_err();
    let MaskError::UnknownShape { name, closest } = &err else { panic!("{err}") };
    assert_eq!(name, "sharc");
    assert_eq!(closest[0], "shark");
    assert!(closest.len() <= 5);
    assert_eq!(
        shapes::find("elefant").unwrap_err().to_string().split(": ").nth(1).unwrap().split(", ").next(),
        Some("elephant")
    );
    let MaskError::UnknownShape { closest, .. } = shapes::find("great white shark").unwrap_err() else { panic!() };
    assert_eq!(closest[0], "shark");
    let err = shapes::find("qqqqzzzz").unwrap_err();
    assert!(err.to_string().contains("none of the built-in shapes"), "{err}");
}

/// Draws every built-in shape into one contact sheet, for a person to look at:
/// `cargo test -p mst-worker --lib contact_sheet -- --ignored` writes /tmp/shapes.png.
#[test]
#[ignore]
fn contact_sheet() {
    // MST_SHAPES=name,name… draws only those, larger.
    let only: Option<Vec<&shapes::Shape>> =
        std::env::var("MST_SHAPES").ok().map(|v| v.split(',').map(|n| shapes::find(n).unwrap()).collect());
    let all: Vec<&shapes::Shape> = only.clone().unwrap_or_else(|| shapes::all().iter().collect());
    let (cell, cols) = if only.is_some() { (256u32, 4u32) } else { (128, 10) };
    let rows = (all.len() as u32).div_ceil(cols);
    let mut sheet = image::GrayImage::from_pixel(cols * cell, rows * cell, image::Luma([255]));
    for (i, s) in all.iter().enumerate() {
        let m = Mask::builtin(s.name, cell).unwrap();
        let (ox, oy) = ((i as u32 % cols) * cell, (i as u32 / cols) * cell);
        for y in 0..cell {
            for x in 0..cell {
                let border = x == 0 || y == 0;
                if m.get(x, y) || border {
                    sheet.put_pixel(ox + x, oy + y, image::Luma([if border { 180 } else { 0 }]));
                }
            }
        }
    }
    sheet.save("/tmp/shapes.png").unwrap();
    for (i, s) in all.iter().enumerate() {
        eprintln!("{:2} row {} col {}: {}", i, i as u32 / cols, i as u32 % cols, s.name);
    }
}

/// FNV-1a of a mask's pixels: a fingerprint that changes with any pixel.
fn fingerprint(m: &Mask) -> u64 {
    m.data.iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

/// The hand-picked shapes' masks at 256 (the suite's resolution) as they were before the
/// library grew past them (measured on the 108-shape font, see `curated-masks.txt`): the
/// evaluation's figures depend on every pixel.
#[test]
fn the_hand_picked_shapes_keep_their_emoji_and_masks() {
    use rayon::prelude::*;
    let table = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/mask/curated-masks.txt")).unwrap();
    let want: Vec<(&str, &str, u64)> = table
        .lines()
        .map(|l| {
            let mut p = l.split('\t');
            let (name, emoji, hash) = (p.next().unwrap(), p.next().unwrap(), p.next().unwrap());
            (name, emoji, u64::from_str_radix(hash, 16).unwrap())
        })
        .collect();
    assert_eq!(want.len(), 108);
    want.par_iter().enumerate().for_each(|(i, &(name, emoji, hash))| {
        let s = &shapes::all()[i];
        assert_eq!((s.name, s.emoji), (name, emoji), "shape {i}");
        assert_eq!(fingerprint(&Mask::builtin(name, 256).unwrap()), hash, "{name}'s mask changed");
    });
    assert_eq!(shapes::find("camel").unwrap().emoji, "🐫");
}

/// One-off measurement (run by hand, `--ignored`): every built-in shape's fingerprint at
/// the canvases the levels use, written to `$MST_FINGERPRINTS`, to diff before and after
/// a change to the mask pipeline.
#[test]
#[ignore]
fn dump_every_builtin_fingerprint() {
    use rayon::prelude::*;
    let out = std::env::var("MST_FINGERPRINTS").expect("MST_FINGERPRINTS names the output file");
    let lines: Vec<String> = shapes::all()
        .par_iter()
        .map(|s| {
            let hashes: Vec<String> = [64, 256, 512]
                .iter()
                .map(|&n| format!("{:016x}", fingerprint(&Mask::builtin(s.name, n).unwrap())))
                .collect();
            format!("{}\t{}", s.name, hashes.join("\t"))
        })
        .collect();
    std::fs::write(out, lines.join("\n") + "\n").unwrap();
}
