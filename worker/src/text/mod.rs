//! Text: fonts, shaping and glyph outlines.
//!
//! A word becomes a [`ShapedWord`]: one [`Glyph`] per character cluster (per
//! joined run of clusters where the script joins them: Arabic), in reading
//! order, each an [`Outline`] in em units (y down, baseline at y = 0) placed
//! where the shaper typeset it on one line. The outlines are the engine's own contours of cubics: outer contours positive, holes negative,
//! and no two contours of a glyph overlapping.

mod font;
mod invisible;
mod joining;
mod outline;
mod script;
mod shape;
mod union;

pub use font::{FontInfo, FontRef, FontRequest, available_fonts, font_dirs};
pub use script::{Script, detect_script};
pub use shape::shape_word;

use crate::geom::Outline;
use serde::{Deserialize, Serialize};

/// The longest word accepted, in characters after NFC normalisation.
pub const MAX_CHARS: usize = 12;

/// One character cluster of a word (or one joined run of clusters) and its outline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Glyph {
    /// The cluster's characters (a letter with its marks, a syllable, a
    /// ligature), or a joined run's (Arabic letters connected by the script).
    pub text: String,
    /// In em units (1.0 = 1 em), y down, pen offset included.
    pub outline: Outline,
    /// A joined run's letters (clusters) as shaped, in reading order, each
    /// in the run's frame: which part of the run's outline is which letter
    /// (the global level gives each its own lattice and blends them at the
    /// joins). Empty for a single cluster.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub letters: Vec<Outline>,
}

/// A word shaped with one font.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapedWord {
    /// The word as shaped: trimmed and NFC-normalised.
    pub word: String,
    /// The script it was shaped as (given, or guessed from the characters).
    pub script: Script,
    /// Whether the line runs right to left (its glyphs are still in reading order).
    pub rtl: bool,
    /// In reading (logical) order.
    pub glyphs: Vec<Glyph>,
    /// The font it was typeset with.
    pub font: FontRef,
}

impl ShapedWord {
    /// Per glyph, whether it begins a new word of the text: a space (or
    /// other blank) comes between it and the glyph before. All false for a
    /// single word.
    ///
    /// ```
    /// use mst::text::{FontRequest, shape_word};
    /// let w = shape_word("SEA TURTLE", None, &FontRequest::Default).unwrap();
    /// let starts = w.word_starts();
    /// assert_eq!(starts.iter().filter(|s| **s).count(), 1);
    /// assert!(starts[3] && w.glyphs[3].text == "T");
    /// ```
    pub fn word_starts(&self) -> Vec<bool> {
        let mut rest = self.word.as_str();
        self.glyphs
            .iter()
            .map(|g| match rest.find(g.text.as_str()) {
                Some(at) => {
                    let blank = rest[..at].chars().any(char::is_whitespace);
                    rest = &rest[at + g.text.len()..];
                    blank
                }
                None => false,
            })
            .collect()
    }
}

/// Why a word cannot be typeset.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TextError {
    /// Nothing but spaces.
    #[error("the word is empty: give at least one character that is not a space")]
    Empty,
    /// Over [`MAX_CHARS`].
    #[error("the word has {chars} characters, more than the {max} allowed")]
    TooLong {
        /// Its length in characters.
        chars: usize,
        /// The limit.
        max: usize,
    },
    /// A character no font tried can draw.
    #[error(
        "the character '{character}' (U+{:04X}) is not covered by any font tried: {}",
        *character as u32,
        fonts_tried.join(", ")
    )]
    Uncovered {
        /// The first such character.
        character: char,
        /// The fonts tried, in order.
        fonts_tried: Vec<String>,
    },
    /// The font asked for is not installed or cannot be parsed.
    #[error("the font '{path}' cannot be used: {reason}")]
    Font {
        /// Its name or path.
        path: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// Control (Cc) or format (Cf) characters other than ZWJ and ZWNJ, each once.
    #[error(
        "the word carries control or format characters, which are not drawn and are refused, not stripped: {} \
         (of the invisible characters only ZWJ U+200D and ZWNJ U+200C are allowed)",
        invisible::code_points(characters)
    )]
    Invisible {
        /// The characters refused.
        characters: Vec<char>,
    },
    /// Only blank or invisible characters.
    #[error("the word has no character that can be drawn: every character of it is blank or invisible")]
    NothingToDraw,
}

#[cfg(test)]
mod tests;
