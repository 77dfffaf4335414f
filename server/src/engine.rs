//! The one place the server calls the typography engine: validation at submit time
//! (so bad input is a 4xx at once, never a failed job later), rendering downloads from
//! stored candidates, and the shape and font catalogue.
//!
//! Validation results are cached per (word, script, font): shaping is cheap but not
//! free, and a busy service sees the same words again and again.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use mst::candidate::Candidate;
use mst::input::WordInput;
use mst::mask::{Mask, MaskError, shapes};
use mst::service::codes::{mask_code, text_code};
use mst::text::TextError;
use mst_proto::{ErrorCode, FontView, ShapeInfo};
use serde::Deserialize;

use crate::api::error::ApiError;

const CACHE_MAX: usize = 10_000;
const THUMBNAIL: u32 = 128;

/// An upload binarised at submit: `(size, PNG)` per canvas, what is stored and every later
/// reader takes as it is, and how many specks were dropped (the canvases keep only the
/// pieces, so the count is kept beside them).
#[derive(Clone, Debug, Default)]
pub struct PreparedUpload {
    pub canvases: Vec<(u32, Vec<u8>)>,
    pub dropped_specks: u32,
}

#[derive(Clone, Default)]
pub struct Engine(Arc<Inner>);

/// A checked word: the word, its script and its font as requested.
type WordKey = (String, Option<String>, Option<String>);

#[derive(Default)]
struct Inner {
    words: Mutex<HashMap<WordKey, Result<(), ApiError>>>,
    thumbs: Mutex<HashMap<String, Vec<u8>>>,
}

/// The engine's messages are lowercase clauses; the API's are sentences.
fn sentence(s: impl std::fmt::Display) -> String {
    let s = s.to_string();
    let mut c = s.chars();
    let mut out: String = c.next().map(|f| f.to_uppercase().collect()).unwrap_or_default();
    out.push_str(c.as_str());
    if !out.ends_with('.') {
        out.push('.');
    }
    out
}

fn text_error(e: TextError) -> ApiError {
    ApiError::new(text_code(&e), sentence(e))
}

fn mask_error(e: MaskError) -> ApiError {
    ApiError::new(mask_code(&e), sentence(e))
}

fn font_names() -> &'static [String] {
    static NAMES: OnceLock<Vec<String>> = OnceLock::new();
    NAMES.get_or_init(|| mst::text::available_fonts().into_iter().map(|f| f.name).collect())
}

/// A shape as the catalogue lists it.
fn shape_info(s: &shapes::Shape, matched: Option<shapes::Match>) -> ShapeInfo {
    ShapeInfo {
        name: s.name.to_string(),
        synonyms: s.synonyms.iter().map(|x| x.to_string()).collect(),
        emoji: Some(s.emoji.to_string()),
        thumbnail: format!("/v1/shapes/{}.png", s.name.replace(' ', "%20").replace('\'', "%27")),
        names: s.labels.iter().filter(|l| !l.name.is_empty()).map(|l| (l.lang.into(), l.name.into())).collect(),
        keywords: s
            .labels
            .iter()
            .map(|l| (l.lang.into(), l.keywords.iter().map(|k| k.to_string()).collect()))
            .collect(),
        matched: matched.map(|m| m.as_str().to_string()),
    }
}

impl Engine {
    pub fn new() -> Self {
        Engine::default()
    }

    /// The canonical name of a built-in shape (accepts synonyms, any case).
    pub fn check_shape(&self, name: &str) -> Result<String, ApiError> {
        shapes::find(name).map(|s| s.name.to_string()).map_err(mask_error)
    }

    /// The built-in shape a free-text concept names best (see `mst::mask::shapes::concept`).
    pub fn concept_shape(&self, concept: &str) -> Result<String, ApiError> {
        shapes::concept(concept).map(|h| h.shape.name.to_string()).map_err(mask_error)
    }

    /// The cached verdict on a word, if it was checked before (no thread hop needed).
    pub fn cached_word(&self, word: &str, script: Option<&str>, font: Option<&str>) -> Option<Result<(), ApiError>> {
        if word.len() > 64 {
            return None;
        }
        let key = (word.to_string(), script.map(String::from), font.map(String::from));
        self.0.words.lock().unwrap().get(&key).cloned()
    }

    /// Shapes the word exactly as a worker will, with the same font choice.
    pub fn check_word(&self, word: &str, script: Option<&str>, font: Option<&str>) -> Result<(), ApiError> {
        let cacheable = word.len() <= 64;
        let key = (word.to_string(), script.map(String::from), font.map(String::from));
        if cacheable && let Some(r) = self.0.words.lock().unwrap().get(&key) {
            return r.clone();
        }
        let r = self.shape(word, script, font);
        if cacheable {
            let mut cache = self.0.words.lock().unwrap();
            if cache.len() >= CACHE_MAX {
                cache.clear();
            }
            cache.insert(key, r.clone());
        }
        r
    }

    fn shape(&self, word: &str, script: Option<&str>, font: Option<&str>) -> Result<(), ApiError> {
        let word = WordInput::parse(word, script, font).map_err(|_| {
            ApiError::field("'script' must be one of latin, chinese, japanese, korean, arabic, other (any case).")
        })?;
        if let Some(name) = font
            && !font_names().iter().any(|n| n == name)
        {
            let some: Vec<&str> = font_names().iter().take(6).map(String::as_str).collect();
            return Err(ApiError::new(
                ErrorCode::UnknownFont,
                format!("No installed font is named '{name}'; see /v1/fonts (for example: {}).", some.join(", ")),
            ));
        }
        word.shape().map(|_| ()).map_err(text_error)
    }

    /// Decodes an upload once (bounded in memory) and binarises it on each canvas
    /// size (see [`PreparedUpload`]).
    pub fn prepare_upload(&self, bytes: &[u8], sizes: &[u32]) -> Result<PreparedUpload, ApiError> {
        let masks = Mask::from_bytes_at(bytes, sizes).map_err(mask_error)?;
        let dropped_specks = masks.first().map_or(0, |m| m.dropped_specks);
        Ok(PreparedUpload { canvases: masks.into_iter().map(|m| (m.size, m.to_png())).collect(), dropped_specks })
    }

    /// A built-in shape's mask as used, as PNG.
    pub fn shape_png(&self, name: &str, canvas: u32) -> Result<Vec<u8>, ApiError> {
        Ok(Mask::builtin(name, canvas).map_err(mask_error)?.to_png())
    }

    fn candidate(json: &str) -> Result<Candidate, ApiError> {
        serde_json::from_str(json).map_err(|e| {
            tracing::error!("stored candidate unreadable: {e}");
            ApiError::new(ErrorCode::Internal, "The stored candidate could not be read.")
        })
    }

    /// Checks a worker's candidate before it is stored: it must be the
    /// engine's `Candidate`, with glyphs, a sane canvas and finite control
    /// points near it (a malformed one would make every download of it fail).
    pub fn check_candidate(value: &serde_json::Value) -> Result<(), ApiError> {
        let bad = |why: String| ApiError::new(ErrorCode::InvalidField, format!("The candidate is not valid: {why}."));
        let c = Candidate::deserialize(value).map_err(|e| bad(e.to_string()))?;
        if !(16..=4096).contains(&c.canvas) {
            return Err(bad(format!("its canvas is {} pixels (16 to 4096)", c.canvas)));
        }
        if c.glyphs.is_empty() || c.glyphs.len() > mst::text::MAX_CHARS {
            return Err(bad(format!("it has {} glyphs (1 to {})", c.glyphs.len(), mst::text::MAX_CHARS)));
        }
        let reach = 2.0 * c.canvas as f32;
        let far =
            c.outlines().flat_map(|o| o.points()).any(|p| !p.is_finite() || p.x.abs() > reach || p.y.abs() > reach);
        if far {
            return Err(bad("a control point is not a finite number near the canvas".into()));
        }
        Ok(())
    }

    pub fn svg(&self, candidate: &str) -> Result<String, ApiError> {
        Ok(mst::export::svg(&Self::candidate(candidate)?))
    }

    pub fn png(&self, candidate: &str, size: u32) -> Result<Vec<u8>, ApiError> {
        Ok(mst::export::png(&Self::candidate(candidate)?, size))
    }

    /// One page of the shapes `query` finds, ranked (all of them in the library's order
    /// without a query), and how many there are over every page.
    pub fn shapes(&self, query: Option<&str>, offset: usize, limit: usize) -> (Vec<ShapeInfo>, usize) {
        let hits: Vec<(&shapes::Shape, Option<shapes::Match>)> = match query {
            Some(q) => shapes::search(q).into_iter().map(|h| (h.shape, Some(h.matched))).collect(),
            None => shapes::all().iter().map(|s| (s, None)).collect(),
        };
        let page = hits.iter().skip(offset).take(limit).map(|&(s, m)| shape_info(s, m)).collect();
        (page, hits.len())
    }

    pub fn thumbnail(&self, name: &str) -> Result<Vec<u8>, ApiError> {
        if let Some(png) = self.0.thumbs.lock().unwrap().get(name) {
            return Ok(png.clone());
        }
        let shape = shapes::find(name).map_err(|e| ApiError::new(ErrorCode::NotFound, sentence(e)))?;
        let png = shapes::thumbnail_png(shape.name, THUMBNAIL).map_err(mask_error)?;
        self.0.thumbs.lock().unwrap().insert(name.to_string(), png.clone());
        Ok(png)
    }

    pub fn fonts(&self) -> Vec<FontView> {
        mst::text::available_fonts()
            .into_iter()
            .map(|f| FontView {
                name: f.name,
                face_index: f.face_index,
                scripts: f.scripts.iter().map(|s| s.name().to_string()).collect(),
            })
            .collect()
    }
}
