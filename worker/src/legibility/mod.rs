//! How legible a candidate is: the word as a text line a recognizer can
//! take ([`line_image`]), read by the recognizer the pipeline ranks with,
//! and its glyphs' proportions against the font's ([`widest`]), which no
//! recognizer is needed for.

mod line;
mod proportion;

pub use line::{GLYPH_PX, LineLayout, line_image, line_layout};
pub use proportion::widest;

use crate::candidate::Candidate;
use crate::geom::Outline;
use crate::models::TextRecognizer;
use crate::text::ShapedWord;
use std::sync::{Mutex, OnceLock};

/// The recognizer, loaded once per process; None when its model is not
/// installed (then nothing is measured and ranking is by shape alone).
fn recognizer() -> &'static Mutex<Option<TextRecognizer>> {
    static SHARED: OnceLock<Mutex<Option<TextRecognizer>>> = OnceLock::new();
    SHARED.get_or_init(|| Mutex::new(TextRecognizer::load_default().ok()))
}

/// How likely the recognizer reads `word` on the candidate's text line
/// (per character, 0 to 1); None where it cannot read the script or is not
/// installed.
pub fn measure(c: &Candidate, word: &ShapedWord) -> Option<f32> {
    let glyphs: Vec<&Outline> = c.outlines().collect();
    measure_glyphs(&glyphs, &word.word, word.rtl)
}

/// [`measure`] of glyphs in reading order, for a state of an optimisation
/// that is not a candidate yet (its checkpoints).
pub fn measure_glyphs(glyphs: &[&Outline], word: &str, rtl: bool) -> Option<f32> {
    let mut guard = recognizer().lock().unwrap_or_else(|e| e.into_inner());
    let rec = guard.as_mut()?;
    let text: String = word.chars().filter(|ch| !ch.is_whitespace()).collect();
    let labels = rec.labels(&text)?;
    rec.likelihood(&line_image(glyphs, rtl), &labels).ok()
}

/// The word's characters as the recognizer's classes; None where it cannot
/// read them (or is not installed).
pub fn word_labels(word: &ShapedWord) -> Option<Vec<usize>> {
    let guard = recognizer().lock().unwrap_or_else(|e| e.into_inner());
    let text: String = word.word.chars().filter(|ch| !ch.is_whitespace()).collect();
    guard.as_ref()?.labels(&text).filter(|l| !l.is_empty())
}
