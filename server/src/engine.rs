//! The one place the server calls the typography engine: validation at submit time,
//! rendering downloads, and the shape and font catalogue.
//!
//! TEMPORARY STUB until `mst::text`/`mst::mask`/`mst::export` land on main.

use std::sync::Arc;

use mst_proto::{ErrorCode, FontView};

use crate::api::error::ApiError;

#[derive(Clone, Default)]
pub struct Engine(Arc<()>);

impl Engine {
    pub fn new() -> Self {
        Engine::default()
    }

    pub fn check_shape(&self, name: &str) -> Result<String, ApiError> {
        match name {
            "shark" | "cat" => Ok(name.to_string()),
            _ => Err(ApiError::new(ErrorCode::UnknownShape, format!("There is no built-in shape '{name}'."))),
        }
    }

    pub fn check_word(&self, word: &str, _script: Option<&str>, _font: Option<&str>) -> Result<(), ApiError> {
        let n = word.chars().count();
        if word.trim().is_empty() {
            return Err(ApiError::new(ErrorCode::WordEmpty, "The word is empty."));
        }
        if n > 12 {
            return Err(ApiError::new(ErrorCode::WordTooLong, "The word has more than 12 characters."));
        }
        Ok(())
    }

    pub fn check_upload(&self, bytes: &[u8], _canvas: u32) -> Result<(), ApiError> {
        if !bytes.starts_with(b"\x89PNG") {
            return Err(ApiError::new(ErrorCode::MaskNotImage, "The mask is not an image."));
        }
        Ok(())
    }

    pub fn mask_png(&self, _shape: Option<&str>, upload: Option<&[u8]>, _canvas: u32) -> Result<Vec<u8>, ApiError> {
        Ok(upload.map(|u| u.to_vec()).unwrap_or_default())
    }

    pub fn svg(&self, _candidate: &str) -> Result<String, ApiError> {
        Ok("<svg xmlns=\"http://www.w3.org/2000/svg\"/>".into())
    }

    pub fn png(&self, _candidate: &str, _size: u32) -> Result<Vec<u8>, ApiError> {
        Ok(vec![])
    }

    pub fn shapes(&self) -> Vec<(String, Vec<String>, Option<String>)> {
        vec![("shark".into(), vec![], Some("🦈".into()))]
    }

    pub fn thumbnail(&self, _name: &str) -> Result<Vec<u8>, ApiError> {
        Ok(vec![])
    }

    pub fn fonts(&self) -> Vec<FontView> {
        vec![]
    }
}
