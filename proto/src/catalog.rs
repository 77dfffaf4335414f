//! What the server can draw with: built-in shapes and installed fonts.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One built-in silhouette (`GET /v1/shapes`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ShapeInfo {
    /// What `shape` takes in a job (so do the synonyms and the emoji).
    pub name: String,
    #[serde(default)]
    pub synonyms: Vec<String>,
    #[serde(default)]
    pub emoji: Option<String>,
    /// URL of a PNG thumbnail.
    pub thumbnail: String,
    /// The Unicode CLDR name by language (en, zh, ja, ko, ar), where the data has one.
    #[serde(default)]
    pub names: BTreeMap<String, String>,
    /// The CLDR keywords by language.
    #[serde(default)]
    pub keywords: BTreeMap<String, Vec<String>>,
    /// With `q`: how this shape matched, best first: `name` (its name, emoji or a CLDR
    /// name), `synonym`, `keyword`, `prefix` (a word starts with `q`), `partial`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matched: Option<String>,
}

/// One installed font (`GET /v1/fonts`). Clients name fonts; they never send paths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FontView {
    pub name: String,
    pub face_index: u32,
    /// Scripts it covers (lowercase names: latin, chinese, japanese, korean, arabic, other).
    pub scripts: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ShapeList {
    pub shapes: Vec<ShapeInfo>,
    /// How many shapes match (all of them without `q`), over every page.
    #[serde(default)]
    pub total: u32,
    /// Pass as `cursor` for the next page; absent on the last.
    #[serde(default)]
    pub next_cursor: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FontList {
    pub fonts: Vec<FontView>,
}
