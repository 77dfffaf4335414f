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
use crate::models::{Pool, TextRecognizer};
use crate::text::ShapedWord;

/// The recognizer, one per caller at once (candidates on different cores
/// read in parallel); none when its model is not installed (then nothing is
/// measured and ranking is by shape alone).
static RECOGNIZERS: Pool<TextRecognizer> = Pool::new(|| TextRecognizer::load_default().ok());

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
    let text: String = word.chars().filter(|ch| !ch.is_whitespace()).collect();
    let labels = RECOGNIZERS.with(|rec| rec.labels(&text))?;
    let line = line_image(glyphs, rtl);
    RECOGNIZERS.with(|rec| rec.likelihood(&line, &labels).ok())
}

/// The word's characters as the recognizer's classes; None where it cannot
/// read them (or is not installed).
pub fn word_labels(word: &ShapedWord) -> Option<Vec<usize>> {
    let text: String = word.word.chars().filter(|ch| !ch.is_whitespace()).collect();
    RECOGNIZERS.with(|rec| rec.labels(&text)).filter(|l| !l.is_empty())
}
