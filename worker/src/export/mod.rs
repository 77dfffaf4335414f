//! Outputs: editable SVG (one path per glyph), PNG previews and contact sheets.

mod label;
mod png;
mod sheet;
mod svg;

pub use label::Label;
pub use png::{png, render, render_colored};
pub use sheet::{SheetEntry, contact_sheet};
pub use svg::svg;
