//! The whole PP-OCRv6 recognizer, for reading a result back (evaluation):
//! a text-line image in, the text it reads out.
//!
//! The model (`ocr_rec.onnx`, copied from the rapidocr wheel by
//! `deploy/models.sh`) maps `x` [1, 3, 48, W] to CTC scores [1, W/8, C];
//! class 0 is the blank, class i the dictionary's line i − 1 (the dictionary
//! is in the model's metadata key `character`), the last class a space.

use super::{ModelError, models_dir, open_session};
use image::GrayImage;
use image::imageops::FilterType;
use ort::session::Session;
use ort::value::Tensor;
use std::path::Path;

const HEIGHT: u32 = 48;
/// The narrowest input, as rapidocr pads it (its `rec_img_shape` 48×320).
const MIN_WIDTH: u32 = 320;
/// The widest line read at once; wider images are squeezed to it.
const MAX_WIDTH: u32 = 1600;

/// What the recognizer read, and its mean per-character confidence.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    pub text: String,
    pub confidence: f32,
}

pub struct TextRecognizer {
    session: Session,
    /// Class i ↦ its text (index 0, the blank, is empty).
    classes: Vec<String>,
}

impl TextRecognizer {
    /// Loads the recognizer from `$MST_MODELS`.
    pub fn load_default() -> Result<TextRecognizer, ModelError> {
        TextRecognizer::load(&models_dir())
    }

    pub fn load(dir: &Path) -> Result<TextRecognizer, ModelError> {
        let session = open_session(dir, "ocr_rec.onnx")?;
        let dict = session
            .metadata()
            .ok()
            .and_then(|m| m.custom("character"))
            .ok_or_else(|| ModelError::Runtime("ocr_rec.onnx has no `character` dictionary".into()))?;
        let mut classes = vec![String::new()];
        classes.extend(dict.lines().map(str::to_owned));
        classes.push(" ".into());
        Ok(TextRecognizer { session, classes })
    }

    /// Reads one text line: dark text on a light background, any size.
    pub fn read(&mut self, line: &GrayImage) -> Result<Reading, ModelError> {
        let (w, h) = line.dimensions();
        if w == 0 || h == 0 {
            return Ok(Reading { text: String::new(), confidence: 0.0 });
        }
        let resized_w = ((HEIGHT as f32 * w as f32 / h as f32).ceil() as u32).clamp(1, MAX_WIDTH);
        let img = image::imageops::resize(line, resized_w, HEIGHT, FilterType::Triangle);
        let width = resized_w.max(MIN_WIDTH) as usize;
        // (v/255 − 0.5)/0.5 on all three channels; the padding stays 0, as rapidocr pads.
        let plane = HEIGHT as usize * width;
        let mut x = vec![0.0f32; 3 * plane];
        for (px, py, p) in img.enumerate_pixels() {
            let v = p.0[0] as f32 / 127.5 - 1.0;
            for c in 0..3 {
                x[c * plane + py as usize * width + px as usize] = v;
            }
        }
        let rt = |e: ort::Error| ModelError::Runtime(e.to_string());
        let t = Tensor::from_array((vec![1i64, 3, HEIGHT as i64, width as i64], x)).map_err(rt)?;
        let out = self.session.run(ort::inputs![t]).map_err(rt)?;
        let (shape, scores) = out[0].try_extract_tensor::<f32>().map_err(rt)?;
        let classes = *shape.last().unwrap_or(&0) as usize;
        if classes != self.classes.len() {
            return Err(ModelError::Runtime(format!(
                "the recognizer has {classes} classes, its dictionary {}",
                self.classes.len()
            )));
        }
        Ok(ctc_greedy(scores, &self.classes))
    }
}

/// Best class per step, repeats merged, blanks dropped; the confidence is
/// the mean probability of the kept steps.
fn ctc_greedy(scores: &[f32], classes: &[String]) -> Reading {
    let mut text = String::new();
    let (mut sum, mut kept, mut prev) = (0.0f32, 0usize, 0usize);
    for step in scores.chunks_exact(classes.len()) {
        let (best, &top) = step.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("classes > 0");
        if best != 0 && best != prev {
            text.push_str(&classes[best]);
            // The model ends in a softmax; scores are probabilities.
            sum += top;
            kept += 1;
        }
        prev = best;
    }
    Reading { text, confidence: if kept == 0 { 0.0 } else { sum / kept as f32 } }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ctc_merges_repeats_and_drops_blanks() {
        let classes: Vec<String> = ["", "a", "b", " "].iter().map(|s| s.to_string()).collect();
        let step = |k: usize| {
            let mut s = vec![0.0; 4];
            s[k] = 0.9;
            s
        };
        // a a _ a b b → "aab"
        let scores: Vec<f32> = [1, 1, 0, 1, 2, 2].iter().flat_map(|&k| step(k)).collect();
        let r = ctc_greedy(&scores, &classes);
        assert_eq!(r.text, "aab");
        assert!((r.confidence - 0.9).abs() < 1e-6);
        assert_eq!(ctc_greedy(&step(0), &classes).text, "");
    }

    #[test]
    fn missing_recognizer_names_the_setup_script() {
        let e = TextRecognizer::load(Path::new("/nonexistent/models")).err().expect("no models there");
        assert!(e.to_string().contains("deploy/models.sh"), "{e}");
    }
}
