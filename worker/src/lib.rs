//! The MSTypography engine: plain functions over plain data, no network, no database.
//!
//! Data flows through the modules in this order:
//!
//! - [`text`]: fonts, shaping and glyph outlines (one glyph per character cluster);
//! - [`mask`]: the object's silhouette (files or the built-in library) and its PCA frame;
//! - [`geom`]: the vocabulary: cubic Béziers, contours, the Coons lattice, the glyph mesh;
//! - [`render`]: anti-aliased coverage forward, edge-sampled gradients backward;
//! - [`loss`]: one file per loss term, each with its analytic gradient;
//! - [`optim`]: Adam, with a learning rate per parameter;
//! - [`global`]: the global level (layout, lattice deformation) producing candidates;
//! - [`cull`]: concave-hull IoU ranking of candidates;
//! - [`local`]: the local level, refining the best candidates' control points;
//! - [`pipeline`]: global → cull → local for one job on one machine;
//! - [`eval`]: the benchmark suite, reading results back, the report;
//! - [`models`]: installed models (OCR gradient graph) found through `MST_MODELS`;
//! - [`export`]: SVG, PNG and contact sheets.

pub mod candidate;
pub mod cull;
pub mod eval;
pub mod export;
pub mod geom;
pub mod global;
pub mod local;
pub mod loss;
pub mod mask;
pub mod models;
pub mod optim;
pub mod pipeline;
pub mod render;
pub mod text;

/// Test helpers: a test needing models, fonts or tesseract skips loudly, or fails under CI.
#[doc(hidden)]
pub mod testing;

/// The worker process loop (lease, heartbeat, run, report); off in a lean engine build.
#[cfg(feature = "service")]
pub mod service;
