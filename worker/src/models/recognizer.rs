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
use std::collections::HashMap;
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
    /// A class's text ↦ its first index (for [`TextRecognizer::labels`]).
    index: HashMap<String, usize>,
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
        let mut index = HashMap::with_capacity(classes.len());
        for (i, c) in classes.iter().enumerate().skip(1) {
            index.entry(c.clone()).or_insert(i);
        }
        Ok(TextRecognizer { session, classes, index })
    }

    /// Reads one text line: dark text on a light background, any size.
    pub fn read(&mut self, line: &GrayImage) -> Result<Reading, ModelError> {
        match self.scores(line)? {
            None => Ok(Reading { text: String::new(), confidence: 0.0 }),
            Some(scores) => Ok(ctc_greedy(&scores, &self.classes)),
        }
    }

    /// The class indices of `text`'s characters, or None when the dictionary
    /// lacks one (the recognizer cannot read that script).
    pub fn labels(&self, text: &str) -> Option<Vec<usize>> {
        text.chars().map(|c| self.index.get(c.encode_utf8(&mut [0u8; 4]) as &str).copied()).collect()
    }

    /// How likely the recognizer finds `labels` on `line`: `p(labels | line)`
    /// under its CTC output, as the geometric mean per character (0 to 1).
    /// Smooth where exact reading is all or nothing, so it can rank
    /// candidates that are all slightly misread.
    pub fn likelihood(&mut self, line: &GrayImage, labels: &[usize]) -> Result<f32, ModelError> {
        if labels.is_empty() {
            return Ok(0.0);
        }
        let Some(scores) = self.scores(line)? else { return Ok(0.0) };
        let logp = ctc_log_likelihood(&scores, self.classes.len(), labels);
        Ok((logp / labels.len() as f64).exp() as f32)
    }

    /// The CTC probabilities [steps × classes] for a line, None for an empty image.
    fn scores(&mut self, line: &GrayImage) -> Result<Option<Vec<f32>>, ModelError> {
        let (w, h) = line.dimensions();
        if w == 0 || h == 0 {
            return Ok(None);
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
        Ok(Some(scores.to_vec()))
    }
}

/// `log p(labels | scores)` by the CTC forward recursion (Graves 2006) over
/// the labels interleaved with blanks (class 0); `scores` are per-step
/// probabilities [steps × classes]. −∞ when the line is too short for them.
pub(crate) fn ctc_log_likelihood(scores: &[f32], classes: usize, labels: &[usize]) -> f64 {
    let ext: Vec<usize> = std::iter::once(0).chain(labels.iter().flat_map(|&l| [l, 0])).collect();
    let n = ext.len();
    let lp = |step: &[f32], k: usize| (step[k].max(1e-30) as f64).ln();
    let add = |a: f64, b: f64| {
        if a == f64::NEG_INFINITY {
            b
        } else if b == f64::NEG_INFINITY {
            a
        } else {
            a.max(b) + (-(a - b).abs()).exp().ln_1p()
        }
    };
    let mut alpha = vec![f64::NEG_INFINITY; n];
    let mut steps = scores.chunks_exact(classes);
    let Some(first) = steps.next() else { return f64::NEG_INFINITY };
    alpha[0] = lp(first, ext[0]);
    if n > 1 {
        alpha[1] = lp(first, ext[1]);
    }
    for step in steps {
        let mut next = vec![f64::NEG_INFINITY; n];
        for s in 0..n {
            let mut a = alpha[s];
            if s >= 1 {
                a = add(a, alpha[s - 1]);
            }
            // Skipping the blank between two different labels.
            if s >= 2 && ext[s] != 0 && ext[s] != ext[s - 2] {
                a = add(a, alpha[s - 2]);
            }
            next[s] = if a == f64::NEG_INFINITY { a } else { a + lp(step, ext[s]) };
        }
        alpha = next;
    }
    if n > 1 { add(alpha[n - 1], alpha[n - 2]) } else { alpha[0] }
}

/// `−log p(labels | scores)` and its gradient on the logits the scores are
/// the softmax of, `p − γ` (γ: each class's posterior occupancy per step by
/// the CTC forward–backward recursion), as [steps × classes]. None when the
/// steps cannot hold the labels.
pub(crate) fn ctc_logit_gradient(scores: &[f32], classes: usize, labels: &[usize]) -> Option<(f64, Vec<f32>)> {
    let ext: Vec<usize> = std::iter::once(0).chain(labels.iter().flat_map(|&l| [l, 0])).collect();
    let (n, steps) = (ext.len(), scores.len() / classes.max(1));
    if steps == 0 {
        return None;
    }
    let lp = |t: usize, s: usize| (scores[t * classes + ext[s]].max(1e-30) as f64).ln();
    let add = |a: f64, b: f64| {
        if a == f64::NEG_INFINITY {
            b
        } else if b == f64::NEG_INFINITY {
            a
        } else {
            a.max(b) + (-(a - b).abs()).exp().ln_1p()
        }
    };
    // May state s follow s − 2 directly (no blank between different labels)?
    let skip = |s: usize| s >= 2 && ext[s] != 0 && ext[s] != ext[s - 2];
    let ninf = f64::NEG_INFINITY;
    let mut alpha = vec![ninf; steps * n];
    let mut beta = vec![ninf; steps * n];
    alpha[0] = lp(0, 0);
    if n > 1 {
        alpha[1] = lp(0, 1);
    }
    for t in 1..steps {
        for s in 0..n {
            let (prev, mut a) = ((t - 1) * n, alpha[(t - 1) * n + s]);
            if s >= 1 {
                a = add(a, alpha[prev + s - 1]);
            }
            if skip(s) {
                a = add(a, alpha[prev + s - 2]);
            }
            alpha[t * n + s] = if a == ninf { a } else { a + lp(t, s) };
        }
    }
    let last = (steps - 1) * n;
    beta[last + n - 1] = lp(steps - 1, n - 1);
    if n > 1 {
        beta[last + n - 2] = lp(steps - 1, n - 2);
    }
    for t in (0..steps - 1).rev() {
        for s in 0..n {
            let next = (t + 1) * n;
            let mut b = beta[next + s];
            if s + 1 < n {
                b = add(b, beta[next + s + 1]);
            }
            if s + 2 < n && skip(s + 2) {
                b = add(b, beta[next + s + 2]);
            }
            beta[t * n + s] = if b == ninf { b } else { b + lp(t, s) };
        }
    }
    let logp = if n > 1 { add(alpha[last + n - 1], alpha[last + n - 2]) } else { alpha[last] };
    if logp == ninf {
        return None;
    }
    let mut grad: Vec<f32> = scores[..steps * classes].to_vec();
    for t in 0..steps {
        for s in 0..n {
            let (a, b) = (alpha[t * n + s], beta[t * n + s]);
            if a > ninf && b > ninf {
                grad[t * classes + ext[s]] -= (a + b - lp(t, s) - logp).exp() as f32;
            }
        }
    }
    Some((-logp, grad))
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

    /// Every path of `steps` steps that collapses to `labels`, by enumeration.
    fn brute_force(scores: &[f32], classes: usize, labels: &[usize]) -> f64 {
        let steps = scores.len() / classes;
        let mut total = 0.0f64;
        for code in 0..classes.pow(steps as u32) {
            let path: Vec<usize> = (0..steps).map(|t| code / classes.pow(t as u32) % classes).collect();
            let mut collapsed = Vec::new();
            let mut prev = usize::MAX;
            for &k in &path {
                if k != prev && k != 0 {
                    collapsed.push(k);
                }
                prev = k;
            }
            if collapsed == labels {
                total += path.iter().enumerate().map(|(t, &k)| scores[t * classes + k] as f64).product::<f64>();
            }
        }
        total
    }

    #[test]
    fn ctc_likelihood_sums_every_path_that_reads_the_labels() {
        // 5 steps, 3 classes, pseudo-random distributions.
        let mut scores = Vec::new();
        for t in 0..5 {
            let raw: Vec<f32> = (0..3).map(|k| 1.0 + ((t * 7 + k * 3) % 5) as f32).collect();
            let sum: f32 = raw.iter().sum();
            scores.extend(raw.iter().map(|v| v / sum));
        }
        for labels in [vec![1], vec![1, 2], vec![2, 2], vec![1, 2, 1]] {
            let want = brute_force(&scores, 3, &labels);
            let got = ctc_log_likelihood(&scores, 3, &labels).exp();
            assert!((got - want).abs() < 1e-9 * want.max(1e-12) + 1e-12, "{labels:?}: {got} vs {want}");
        }
        // Two equal labels need a blank between them: not in 2 steps.
        assert_eq!(ctc_log_likelihood(&scores[..6], 3, &[2, 2]), f64::NEG_INFINITY);
    }

    #[test]
    fn ctc_logit_gradient_matches_finite_differences() {
        let (steps, classes) = (5, 4);
        let logits: Vec<f64> = (0..steps * classes).map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.4).collect();
        let softmax = |z: &[f64]| -> Vec<f32> {
            z.chunks(classes)
                .flat_map(|row| {
                    let m = row.iter().cloned().fold(f64::MIN, f64::max);
                    let e: Vec<f64> = row.iter().map(|v| (v - m).exp()).collect();
                    let sum: f64 = e.iter().sum();
                    e.into_iter().map(move |v| (v / sum) as f32)
                })
                .collect()
        };
        for labels in [vec![2], vec![1, 3], vec![2, 2]] {
            let (loss, grad) = ctc_logit_gradient(&softmax(&logits), classes, &labels).expect("steps hold the labels");
            let nll = -ctc_log_likelihood(&softmax(&logits), classes, &labels);
            assert!((loss - nll).abs() < 1e-6, "{labels:?}: {loss} vs {nll}");
            for i in 0..logits.len() {
                let h = 1e-3;
                let at = |d: f64| {
                    let mut z = logits.clone();
                    z[i] += d;
                    -ctc_log_likelihood(&softmax(&z), classes, &labels)
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                assert!((fd - grad[i] as f64).abs() < 1e-3, "{labels:?} logit {i}: {fd} vs {}", grad[i]);
            }
        }
        assert!(ctc_logit_gradient(&softmax(&logits[..classes]), classes, &[1, 1]).is_none());
    }

    #[test]
    fn missing_recognizer_names_the_setup_script() {
        let e = TextRecognizer::load(Path::new("/nonexistent/models")).err().expect("no models there");
        assert!(e.to_string().contains("deploy/models.sh"), "{e}");
    }
}
