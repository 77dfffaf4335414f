//! The MSTypography engine: plain functions over plain data, no network, no database.
//!
//! Modules form layers, each using only those above it in this list:
//!
//! - [`text`]: fonts, shaping and glyph outlines (one glyph per character cluster);
//! - [`mask`]: the object's silhouette (files or the built-in library) and its PCA frame;
//! - [`geom`]: the vocabulary: cubic Béziers, contours, the Coons lattice, the glyph mesh,
//!   exact crossing counts;
//! - [`render`]: anti-aliased coverage forward, edge-sampled gradients backward;
//! - [`loss`]: one file per loss term, each with its analytic gradient;
//! - [`optim`]: Adam, with a learning rate per parameter, and its schedule;
//! - [`candidate`]: the engine's vocabulary: candidates, their reports, progress;
//! - [`metric`]: concave-hull and pixel IoU of outlines with the mask;
//! - [`spacing`]: the gaps between neighbouring glyphs;
//! - [`input`]: a job's input (word, script, font, mask source), checked once;
//! - [`legibility`]: the word as a text line, and how well a recognizer reads it;
//! - [`global`]: the global level (layout, lattice deformation) producing candidates;
//! - [`cull`]: the one ranking key every stage sorts candidates by;
//! - [`local`]: the local level, refining the best candidates' control points;
//! - [`pipeline`]: each stage as a function of one candidate, and global → cull → local
//!   for one job on one machine;
//! - [`eval`]: the benchmark suite, reading results back, the report;
//! - [`models`]: installed models (OCR gradient graph) found through `MST_MODELS`;
//! - [`export`]: SVG, PNG and contact sheets.

#[warn(missing_docs)]
pub mod candidate;
pub mod cull;
pub mod eval;
#[warn(missing_docs)]
pub mod export;
pub mod geom;
pub mod global;
#[warn(missing_docs)]
pub mod input;
pub mod legibility;
pub mod local;
pub mod loss;
#[warn(missing_docs)]
pub mod mask;
pub mod metric;
pub mod models;
pub mod optim;
pub mod pipeline;
pub mod render;
pub mod spacing;
#[warn(missing_docs)]
pub mod text;

/// Test helpers: a test needing models, fonts or tesseract skips loudly, or fails under CI.
#[doc(hidden)]
pub mod testing;

/// The worker process loop (lease, heartbeat, run, report); off in a lean engine build.
#[cfg(feature = "service")]
#[warn(missing_docs)]
pub mod service;
