//! SVG in the mask's canvas frame: one `<path>` per glyph, carrying the
//! character it came from, so designers can keep editing the curves.

use crate::candidate::Candidate;
use std::fmt::Write;

/// The candidate as an SVG document.
pub fn svg(c: &Candidate) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {0} {0}" width="{0}" height="{0}">"#,
        c.canvas
    );
    let _ = writeln!(s, r#"  <rect width="{0}" height="{0}" fill="white"/>"#, c.canvas);
    for (i, g) in c.glyphs.iter().enumerate() {
        let _ = writeln!(
            s,
            r#"  <path id="glyph-{i}" data-char="{}" fill="black" fill-rule="nonzero" d="{}"><title>{}</title></path>"#,
            escape(&g.text),
            g.outline.to_svg_path(),
            escape(&g.text)
        );
    }
    s.push_str("</svg>\n");
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
