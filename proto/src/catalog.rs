//! What the server can draw with: built-in shapes and installed fonts.

use serde::{Deserialize, Serialize};

/// One built-in silhouette (`GET /v1/shapes`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ShapeInfo {
    pub name: String,
    #[serde(default)]
    pub synonyms: Vec<String>,
    #[serde(default)]
    pub emoji: Option<String>,
    /// URL of a PNG thumbnail.
    pub thumbnail: String,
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
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FontList {
    pub fonts: Vec<FontView>,
}
