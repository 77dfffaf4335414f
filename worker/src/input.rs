//! One job's input, checked once. Every front end (the CLI's flags, a suite
//! entry, an API payload leased by a worker) builds a [`JobInput`], and
//! [`JobInput::validate`] is the one check: the word shaped as every stage
//! will shape it, the mask loaded as every stage will load it. What it
//! returns, a [`ValidInput`], is what the pipeline takes.

use crate::mask::{Mask, MaskError, shapes};
use crate::text::{FontRequest, Script, ShapedWord, TextError, shape_word};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

/// Where a job's mask comes from. Kept by source, not as pixels: each level
/// loads it at its own resolution (a clean edge, not an upscaled one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MaskSource {
    /// A built-in silhouette, by name or synonym.
    Shape(String),
    /// An image file on this machine.
    Path(PathBuf),
    /// An uploaded image's bytes.
    #[serde(skip)]
    Upload(Arc<[u8]>),
    /// An upload as binarised once, at submit, on each canvas size the levels need
    /// (what a service stores and its workers read: the upload is never decoded again).
    #[serde(skip)]
    Binarised(Arc<[Mask]>),
}

impl MaskSource {
    /// The mask on a `size`² canvas.
    pub fn load(&self, size: u32) -> Result<Mask, MaskError> {
        match self {
            MaskSource::Shape(name) => Mask::builtin(name, size),
            MaskSource::Path(p) => Mask::from_path(p, size),
            MaskSource::Upload(bytes) => Mask::from_bytes(bytes, size),
            MaskSource::Binarised(masks) => masks
                .iter()
                .find(|m| m.size == size)
                .cloned()
                .ok_or_else(|| MaskError::NotStored { size, sizes: masks.iter().map(|m| m.size).collect() }),
        }
    }
}

/// The word to typeset: its text, and the script and font when given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WordInput {
    /// The text as given (normalised when shaped).
    pub word: String,
    /// `None`: guessed from the characters.
    pub script: Option<Script>,
    /// The font asked for.
    pub font: FontRequest,
}

impl WordInput {
    /// The word, its script and an installed font, by name as an API client
    /// spells them (a name, never a path: clients do not pick server files).
    pub fn parse(word: &str, script: Option<&str>, font: Option<&str>) -> Result<WordInput, InputError> {
        let script = script.map(|s| s.parse::<Script>().map_err(InputError::Script)).transpose()?;
        let font = font.map_or(FontRequest::Default, |f| FontRequest::Named(f.to_string()));
        Ok(WordInput { word: word.to_string(), script, font })
    }

    /// The word shaped exactly as every stage shapes it.
    pub fn shape(&self) -> Result<ShapedWord, TextError> {
        shape_word(&self.word, self.script, &self.font)
    }
}

/// A job's whole input, as a front end received it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobInput {
    /// The word to typeset.
    pub word: WordInput,
    /// Where the silhouette comes from.
    pub mask: MaskSource,
}

/// A checked input: the shaped word and the mask on the global canvas.
#[derive(Clone, Debug)]
pub struct ValidInput {
    /// The input as checked (a built-in shape under its canonical name).
    pub input: JobInput,
    /// The word shaped into glyph outlines.
    pub word: ShapedWord,
    /// The mask on the canvas the global level renders at.
    pub mask: Mask,
}

/// Why an input cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A script name that is not one of [`Script::ALL`].
    #[error("{0}")]
    Script(String),
    /// The word cannot be shaped.
    #[error(transparent)]
    Text(#[from] TextError),
    /// The mask cannot be loaded.
    #[error(transparent)]
    Mask(#[from] MaskError),
}

impl JobInput {
    /// Shapes the word and loads the mask on a `canvas`² canvas.
    ///
    /// ```
    /// use mst::input::{JobInput, MaskSource, WordInput};
    /// let input = JobInput {
    ///     word: WordInput::parse("SHARK", Some("Latin"), None).unwrap(),
    ///     mask: MaskSource::Shape("Shark".into()),
    /// };
    /// let valid = input.validate(128).unwrap();
    /// assert_eq!(valid.word.glyphs.len(), 5);
    /// assert_eq!(valid.input.mask, MaskSource::Shape("shark".into()));
    /// assert_eq!(valid.mask.size, 128);
    /// ```
    pub fn validate(self, canvas: u32) -> Result<ValidInput, InputError> {
        let word = self.word.shape()?;
        let mask = match self.mask {
            MaskSource::Shape(name) => MaskSource::Shape(shapes::find(&name)?.name.to_string()),
            other => other,
        };
        let loaded = mask.load(canvas)?;
        Ok(ValidInput { input: JobInput { word: self.word, mask }, word, mask: loaded })
    }
}

impl ValidInput {
    /// The mask again at another resolution (the local level's).
    pub fn mask_at(&self, size: u32) -> Result<Mask, MaskError> {
        if size == self.mask.size { Ok(self.mask.clone()) } else { self.input.mask.load(size) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_parse_in_any_case_and_unknown_ones_are_named() {
        for s in ["latin", "Latin", "LATIN", " latin "] {
            assert_eq!(WordInput::parse("A", Some(s), None).unwrap().script, Some(Script::Latin), "{s}");
        }
        let e = WordInput::parse("A", Some("klingon"), None).unwrap_err();
        assert!(e.to_string().contains("klingon"), "{e}");
    }

    #[test]
    fn a_bad_word_or_mask_is_refused_with_its_reason() {
        let bad_word =
            JobInput { word: WordInput::parse("", None, None).unwrap(), mask: MaskSource::Shape("fish".into()) };
        assert!(matches!(bad_word.validate(64), Err(InputError::Text(TextError::Empty))));
        let bad_mask =
            JobInput { word: WordInput::parse("FISH", None, None).unwrap(), mask: MaskSource::Shape("fsh".into()) };
        assert!(matches!(bad_mask.validate(64), Err(InputError::Mask(MaskError::UnknownShape { .. }))));
        let junk = JobInput {
            word: WordInput::parse("FISH", None, None).unwrap(),
            mask: MaskSource::Upload(Arc::from(&b"not an image"[..])),
        };
        assert!(matches!(junk.validate(64), Err(InputError::Mask(MaskError::NotAnImage { .. }))));
    }

    #[test]
    fn the_mask_is_reloaded_at_another_resolution() {
        let v =
            JobInput { word: WordInput::parse("FISH", None, None).unwrap(), mask: MaskSource::Shape("fish".into()) }
                .validate(64)
                .unwrap();
        assert_eq!(v.mask_at(64).unwrap(), v.mask);
        assert_eq!(v.mask_at(128).unwrap().size, 128);
    }
}
