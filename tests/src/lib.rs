//! The end-to-end harness: starts the REAL `mst-server` and `mst-worker` binaries on
//! loopback (free ports, temporary data directories) and talks plain HTTP/1.1 to them
//! over `std::net::TcpStream` — no client library between the test and the wire, so
//! tests can send exactly the malformed bytes they mean to.
//!
//! The binaries are found beside the test executable (target/debug): `cargo test
//! --workspace` builds them (both packages have integration tests); for `cargo test -p
//! mst-tests` alone, run `cargo build -p mst-server -p mst-worker` first, or point
//! `MST_BIN_DIR` at a folder holding them.
//!
//! - [`http`]: the raw client;
//! - [`procs`]: server and worker processes;
//! - [`postgres`]: a real PostgreSQL for the suites that run on both backends.

pub mod http;
pub mod postgres;
pub mod procs;

pub use http::{Response, multipart};
pub use procs::{Server, ServerOpts, Worker};

/// The engine's candidate JSON for one square glyph, its left edge at `x`
/// on a 256² canvas: what a worker that did not run the engine could send.
pub fn square_candidate(x: f64) -> serde_json::Value {
    let line = |a: [f64; 2], b: [f64; 2]| {
        let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        serde_json::json!([a, at(1.0 / 3.0), at(2.0 / 3.0), b])
    };
    let (p, q, r, t) = ([x, 10.0], [x + 20.0, 10.0], [x + 20.0, 30.0], [x, 30.0]);
    serde_json::json!({
        "seed": 0,
        "canvas": 256,
        "glyphs": [{ "text": "O", "outline": { "contours": [{ "segments": [line(p, q), line(q, r), line(r, t), line(t, p)] }] } }],
        "report": {
            "hull_iou": 0.5, "pixel_iou": 0.5, "area_ratios": [1.0], "overlaps": [0.0], "losses": [], "iterations": 0,
            "timings": { "render_ms": 0, "backward_ms": 0, "losses_ms": 0, "optimise_ms": 0, "cull_ms": 0 }
        }
    })
}

/// A PNG mask: a filled ellipse (the object) on black, `size`×`size`.
pub fn ellipse_png(size: u32) -> Vec<u8> {
    let mut img = image::GrayImage::new(size, size);
    let c = size as f32 / 2.0;
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (dx, dy) = ((x as f32 - c) / (0.45 * size as f32), (y as f32 - c) / (0.25 * size as f32));
        p.0[0] = if dx * dx + dy * dy <= 1.0 { 255 } else { 0 };
    }
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).expect("encode png");
    out.into_inner()
}

/// Polls `f` every 100 ms until it returns `Some`, or panics after `secs`.
pub fn wait_for<T>(secs: f64, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let end = std::time::Instant::now() + std::time::Duration::from_secs_f64(secs);
    loop {
        if let Some(v) = f() {
            return v;
        }
        if std::time::Instant::now() > end {
            panic!("timed out after {secs}s waiting for {what}");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}
