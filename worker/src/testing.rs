//! For tests that need what the repository does not hold: the models of
//! `deploy/models.sh`, the Debian fonts and tesseract of `deploy/setup.sh`.
//!
//! One rule for all of them ([`needs`]): where the thing is missing, a test
//! under CI (the `CI` environment variable set, as CI services and `.ci/run`
//! do) fails, naming what is missing and the script that installs it;
//! anywhere else it prints a `SKIPPED:` line to stderr and returns without
//! testing anything. A test that tests nothing never passes silently in CI.
//!
//! Not part of the engine's API (always compiled, so that the integration
//! tests under `worker/tests/` can use it too).

use crate::mask::Mask;
use std::path::PathBuf;

/// The pixels of a `w`×`h` image where `inside` holds, as a mask at `size`:
/// drawn black on white and loaded through the PNG decoder, as a user's
/// upload is.
pub fn mask_where(w: u32, h: u32, size: u32, inside: impl Fn(u32, u32) -> bool) -> Mask {
    let img = image::GrayImage::from_fn(w, h, |x, y| image::Luma([if inside(x, y) { 0 } else { 255 }]));
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png).expect("a PNG in memory");
    Mask::from_bytes(png.get_ref(), size).expect("a drawn mask decodes")
}

/// Whether this process runs under CI: `CI` is set to anything but empty,
/// `0` or `false`.
pub fn on_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !(v.is_empty() || v == "0" || v.eq_ignore_ascii_case("false")))
}

/// `found` when a test's outside requirement is there; else (`Err` says what
/// is missing and how to install it) panics under CI, or prints a loud skip
/// line and returns None so the test can return.
pub fn needs<T>(found: Result<T, String>) -> Option<T> {
    let why = match found {
        Ok(v) => return Some(v),
        Err(why) => why,
    };
    // libtest names each test's thread after the test.
    let name = std::thread::current().name().filter(|n| *n != "main").unwrap_or("this test").to_owned();
    if on_ci() {
        panic!("{name} cannot run: {why} (CI is set, so a missing requirement fails instead of skipping)");
    }
    eprintln!("SKIPPED: {name}: {why}");
    None
}

/// The files `deploy/models.sh` installs that the tests use (the OCR graphs
/// for each batch size of its manifest).
const MODEL_FILES: [&str; 14] = [
    "manifest.json",
    "libonnxruntime.so",
    "ocr_rec.onnx",
    "ocr_features_b2.onnx",
    "ocr_grad_b2.onnx",
    "ocr_features_b3.onnx",
    "ocr_grad_b3.onnx",
    "ocr_features_b4.onnx",
    "ocr_grad_b4.onnx",
    "ocr_features_b6.onnx",
    "ocr_grad_b6.onnx",
    "ocr_head_adj.onnx",
    "ocr_line_features.onnx",
    "ocr_line_grad.onnx",
];

/// The models folder for tests: `$MST_MODELS`, else the repository's
/// `models/` (where `deploy/models.sh` puts them), when every model file is
/// there; see [`needs`] for what happens when one is not.
pub fn models() -> Option<PathBuf> {
    let dir = std::env::var_os("MST_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")));
    let missing: Vec<&str> = MODEL_FILES.iter().copied().filter(|f| !dir.join(f).exists()).collect();
    needs(if missing.is_empty() {
        Ok(dir)
    } else {
        Err(format!(
            "models not installed: {} missing in {} (run deploy/models.sh, or set MST_MODELS to where they are)",
            missing.join(", "),
            dir.display()
        ))
    })
}

/// A system font file the tests read, installed by `deploy/setup.sh`.
pub fn system_font(path: &str) -> Option<PathBuf> {
    let p = PathBuf::from(path);
    needs(if p.exists() { Ok(p) } else { Err(format!("the font {path} is not installed (run deploy/setup.sh)")) })
}

/// The process's wgpu device on any adapter, a software one included
/// (`deploy/setup.sh` installs lavapipe); see [`needs`] when there is none.
pub fn wgpu_device() -> Option<std::sync::Arc<crate::render::gpu::Gpu>> {
    needs(
        crate::render::gpu::Gpu::shared(crate::render::Backend::Wgpu).map_err(|e| {
            format!("{e} (run deploy/setup.sh for lavapipe, Debian's mesa-vulkan-drivers and libvulkan1)")
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn present_requirements_pass_through() {
        assert_eq!(needs::<u8>(Ok(3)), Some(3));
    }

    #[test]
    fn a_missing_requirement_skips_outside_ci_and_fails_under_it() {
        let r = std::panic::catch_unwind(|| needs::<()>(Err("the widget is missing (run deploy/widget.sh)".into())));
        if on_ci() {
            let e = r.expect_err("fails under CI");
            let msg = e.downcast_ref::<String>().cloned().unwrap_or_default();
            assert!(msg.contains("the widget is missing (run deploy/widget.sh)"), "{msg}");
            assert!(msg.contains("a_missing_requirement_skips_outside_ci_and_fails_under_it"), "{msg}");
        } else {
            assert_eq!(r.ok(), Some(None));
        }
    }
}
