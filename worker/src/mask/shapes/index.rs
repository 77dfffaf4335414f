//! Reading the library's index, `assets/silhouettes/shapes.tsv`, written by
//! `deploy/assets/make-silhouettes.py`: one line per shape, its glyph in the
//! silhouette font, its emoji, name and synonyms, then the CLDR name and
//! keywords in each of [`LANGUAGES`]. The strings are borrowed from the
//! embedded file, so the library costs a few vectors, not a copy.

use super::{Label, Shape};

/// The languages of the index's columns, in their order (BCP 47 codes).
pub const LANGUAGES: [&str; 5] = ["en", "zh", "ja", "ko", "ar"];

static INDEX: &str = include_str!("../../../assets/silhouettes/shapes.tsv");

/// Every line of the index as a shape, in the index's order. Panics on a
/// malformed line: the file is generated and checked in, so that is a build bug.
pub(super) fn parse() -> Vec<Shape> {
    INDEX.lines().filter(|l| !l.starts_with('#') && !l.is_empty()).map(line).collect()
}

fn line(l: &'static str) -> Shape {
    let cols: Vec<&'static str> = l.split('\t').collect();
    assert_eq!(cols.len(), 4 + 2 * LANGUAGES.len(), "shapes.tsv: malformed line {l:?}");
    let list = |s: &'static str, sep: char| s.split(sep).filter(|w| !w.is_empty()).collect::<Vec<_>>();
    let labels = LANGUAGES
        .iter()
        .enumerate()
        .filter_map(|(i, &lang)| {
            let (name, keywords) = (cols[4 + 2 * i], list(cols[5 + 2 * i], '|'));
            (!name.is_empty() || !keywords.is_empty()).then_some(Label { lang, name, keywords })
        })
        .collect();
    Shape {
        glyph: cols[0].parse().unwrap_or_else(|_| panic!("shapes.tsv: bad glyph id in {l:?}")),
        emoji: cols[1],
        name: cols[2],
        synonyms: list(cols[3], ','),
        labels,
    }
}
