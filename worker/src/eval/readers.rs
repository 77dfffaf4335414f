//! The two independent recognizers a result is read back with, and the
//! recognizer-feature distance to the undeformed glyphs.
//!
//! PP-OCRv6 runs in-process through ONNX Runtime (Latin, Chinese,
//! Japanese); tesseract 5 runs as the Debian command with each script's
//! language pack (all five). Neither is differentiable here: they judge,
//! they never steer.

use super::Language;
use crate::geom::Outline;
use crate::local::OcrCrops;
use crate::models::{ModelError, OcrModel, TextRecognizer};
use image::GrayImage;
use std::io::Write;
use std::process::{Command, Stdio};
use unicode_normalization::UnicodeNormalization;

/// Tesseract as installed (`deploy/setup.sh` installs it and the packs).
pub struct Tesseract {
    langs: Vec<String>,
}

impl Tesseract {
    pub fn find() -> Result<Tesseract, String> {
        let out = Command::new("tesseract")
            .arg("--list-langs")
            .output()
            .map_err(|e| format!("tesseract cannot be run ({e}): install it with deploy/setup.sh"))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let langs: Vec<String> = text.lines().skip(1).map(|l| l.trim().to_owned()).collect();
        let missing: Vec<&str> =
            Language::ALL.iter().map(|l| l.tesseract()).filter(|l| !langs.iter().any(|x| x == l)).collect();
        if !missing.is_empty() {
            return Err(format!(
                "tesseract lacks the language packs {}: install them with deploy/setup.sh",
                missing.join(", ")
            ));
        }
        Ok(Tesseract { langs })
    }

    /// Reads one line (page segmentation mode 7) in `lang`.
    pub fn read(&self, line: &GrayImage, lang: Language) -> Result<String, String> {
        if !self.langs.iter().any(|l| l == lang.tesseract()) {
            return Err(format!("tesseract has no pack for {}", lang.name()));
        }
        let mut png = Vec::new();
        line.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(|e| e.to_string())?;
        let mut child = Command::new("tesseract")
            .args(["stdin", "stdout", "-l", lang.tesseract(), "--psm", "7"])
            // One thread: the evaluation runs entries side by side.
            .env("OMP_THREAD_LIMIT", "1")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("tesseract cannot be run: {e}"))?;
        child.stdin.take().expect("piped").write_all(&png).map_err(|e| format!("tesseract: {e}"))?;
        let out = child.wait_with_output().map_err(|e| format!("tesseract: {e}"))?;
        if !out.status.success() {
            return Err(format!("tesseract failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
        }
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    }

    /// Reads `line` at each of [`SCALES`] (Lanczos-resampled; at 1 as it is),
    /// one answer per scale. The reads run side by side: each is its own
    /// single-threaded tesseract process.
    pub fn read_scaled(&self, line: &GrayImage, lang: Language) -> Result<Vec<String>, String> {
        std::thread::scope(|scope| {
            let reads: Vec<_> = SCALES
                .iter()
                .map(|&s| {
                    scope.spawn(move || {
                        if s == 1.0 {
                            return self.read(line, lang);
                        }
                        let (w, h) =
                            ((line.width() as f32 * s).round() as u32, (line.height() as f32 * s).round() as u32);
                        let scaled =
                            image::imageops::resize(line, w.max(8), h.max(8), image::imageops::FilterType::Lanczos3);
                        self.read(&scaled, lang)
                    })
                })
                .collect();
            reads.into_iter().map(|r| r.join().map_err(|_| "a tesseract read panicked".to_owned())?).collect()
        })
    }
}

/// The sizes a line is read at, as factors of its own (1: as drawn): tesseract's
/// answer flips between crops a pixel apart (one read of a final 1.00, of the
/// same picture moved a few pixels 0), so the mean over sizes is the steadier
/// figure to compare runs by.
pub const SCALES: [f32; 5] = [0.6, 0.8, 1.0, 1.2, 1.4];

/// One reader's answers for one result at each of [`SCALES`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScaledRead {
    pub texts: Vec<String>,
    /// Share of the sizes read exactly.
    pub exact: f32,
    /// Mean character accuracy over the sizes.
    pub char_accuracy: f32,
}

impl ScaledRead {
    /// ```
    /// use mst::eval::ScaledRead;
    /// let r = ScaledRead::of(&["SHARK".into(), "SHARX".into()], "SHARK");
    /// assert_eq!((r.exact, r.char_accuracy), (0.5, 0.9));
    /// ```
    pub fn of(reads: &[String], truth: &str) -> ScaledRead {
        let each: Vec<Read> = reads.iter().map(|r| Read::of(r, truth)).collect();
        let n = each.len().max(1) as f32;
        ScaledRead {
            texts: each.iter().map(|r| r.text.clone()).collect(),
            exact: each.iter().filter(|r| r.exact).count() as f32 / n,
            char_accuracy: each.iter().map(|r| r.char_accuracy).sum::<f32>() / n,
        }
    }
}

/// What one recognizer made of one result.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Read {
    pub text: String,
    pub exact: bool,
    /// 1 − edit distance / the longer length, on normalised text.
    pub char_accuracy: f32,
}

impl Read {
    pub fn of(read: &str, truth: &str) -> Read {
        let (r, t) = (normalise(read), normalise(truth));
        Read { text: read.trim().to_owned(), exact: r == t, char_accuracy: char_accuracy(&r, &t) }
    }
}

/// NFKC (tesseract may answer in Arabic presentation forms), no white
/// space (CJK readers space their characters), upper case, no tatweel.
pub fn normalise(s: &str) -> String {
    s.nfkc().filter(|c| !c.is_whitespace() && *c != '\u{0640}').flat_map(char::to_uppercase).collect()
}

/// `1 − levenshtein(a, b) / max(|a|, |b|)` over characters; 1 for two empty strings.
///
/// ```
/// use mst::eval::char_accuracy;
/// assert_eq!(char_accuracy("SHARK", "SHARK"), 1.0);
/// assert_eq!(char_accuracy("SHARX", "SHARK"), 0.8);
/// assert_eq!(char_accuracy("", "猫咪"), 0.0);
/// ```
pub fn char_accuracy(a: &str, b: &str) -> f32 {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let longest = a.len().max(b.len());
    if longest == 0 {
        return 1.0;
    }
    1.0 - strsim::generic_levenshtein(&a, &b) as f32 / longest as f32
}

/// The readers and the feature model, loaded once for a whole suite.
pub struct Readers {
    pub ppocr: TextRecognizer,
    pub tesseract: Tesseract,
    features: OcrCrops,
}

impl Readers {
    /// Everything `mst eval` reads with, or what is missing and how to install it.
    pub fn load() -> Result<Readers, String> {
        let ppocr = TextRecognizer::load_default().map_err(|e| e.to_string())?;
        let features = OcrCrops::new(OcrModel::pooled_default().map_err(|e| e.to_string())?);
        Ok(Readers { ppocr, tesseract: Tesseract::find()?, features })
    }

    /// PP-OCR's reading (None where it cannot read the script) and tesseract's.
    pub fn read(&mut self, line: &GrayImage, lang: Language, truth: &str) -> Result<(Option<Read>, Read), String> {
        Ok((self.ppocr_read(line, lang, truth)?, Read::of(&self.tesseract.read(line, lang)?, truth)))
    }

    /// As [`Readers::read`], and tesseract's reads at each of [`SCALES`] too
    /// (the line as drawn is one of them, read once).
    pub fn read_scaled(
        &mut self,
        line: &GrayImage,
        lang: Language,
        truth: &str,
    ) -> Result<(Option<Read>, Read, ScaledRead), String> {
        let texts = self.tesseract.read_scaled(line, lang)?;
        let as_drawn = SCALES.iter().position(|&s| s == 1.0).expect("1 is a scale");
        Ok((self.ppocr_read(line, lang, truth)?, Read::of(&texts[as_drawn], truth), ScaledRead::of(&texts, truth)))
    }

    fn ppocr_read(&mut self, line: &GrayImage, lang: Language, truth: &str) -> Result<Option<Read>, String> {
        if !lang.ppocr_reads() {
            return Ok(None);
        }
        Ok(Some(Read::of(&self.ppocr.read(line).map_err(|e| e.to_string())?.text, truth)))
    }

    /// Mean over glyphs of the cosine distance between the recognizer's
    /// encoder features of each glyph and of the same glyph undeformed
    /// (each crop framed by its own glyph's box).
    pub fn feature_distance(&mut self, glyphs: &[&Outline], undeformed: &[&Outline]) -> Result<f32, ModelError> {
        let a = self.features.glyph_features(glyphs)?;
        let b = self.features.glyph_features(undeformed)?;
        let n = a.len().min(b.len()).max(1);
        Ok(a.iter().zip(&b).map(|(x, y)| cosine_distance(x, y)).sum::<f32>() / n as f32)
    }
}

/// `1 − cos(a, b)`; 1 when either is zero.
pub fn cosine_distance(a: &[f32], b: &[f32]) -> f32 {
    let (mut ab, mut aa, mut bb) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        ab += (*x as f64) * (*y as f64);
        aa += (*x as f64).powi(2);
        bb += (*y as f64).powi(2);
    }
    if aa == 0.0 || bb == 0.0 { 1.0 } else { (1.0 - ab / (aa.sqrt() * bb.sqrt())) as f32 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalising_drops_spacing_case_and_presentation_forms() {
        assert_eq!(normalise(" Sh ark\n"), "SHARK");
        assert_eq!(normalise("猫 咪"), "猫咪");
        // ﺟﻤﻞ in presentation forms is جمل.
        assert_eq!(normalise("\u{FE9F}\u{FEE4}\u{FEDE}"), "جمل");
        assert!(Read::of("shark", "SHARK").exact);
        assert!(!Read::of("SHARX", "SHARK").exact);
    }

    #[test]
    fn cosine_distance_of_parallel_and_orthogonal() {
        assert!(cosine_distance(&[1.0, 2.0], &[2.0, 4.0]).abs() < 1e-6);
        assert!((cosine_distance(&[1.0, 0.0], &[0.0, 3.0]) - 1.0).abs() < 1e-6);
        assert_eq!(cosine_distance(&[0.0, 0.0], &[1.0, 0.0]), 1.0);
    }
}
