//! How legible a candidate is: the word as a text line a recognizer can
//! take ([`line_image`]).

mod line;

pub use line::{GLYPH_PX, line_image};

