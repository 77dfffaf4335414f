//! Shaping a word into one outline per character cluster (per joined run
//! for cursive scripts), in reading order.

use super::font::{Choice, LoadedFont, choose};
use super::invisible;
use super::joining::joined_runs;
use super::outline::{Builder, normalise_orientation};
use super::union::resolve_overlaps;
use super::{FontRequest, Glyph, MAX_CHARS, Script, ShapedWord, TextError, detect_script};
use crate::geom::{Contour, Vec2};
use rustybuzz::{Direction, Feature, UnicodeBuffer};
use unicode_normalization::UnicodeNormalization;

/// Shapes `word` (NFC-normalised, trimmed) with the requested font, falling
/// back to the script's defaults when that font lacks a character.
///
/// Each [`Glyph`] is one character cluster (a letter with its marks, a Hangul
/// syllable, a ligature the script requires) or, where the script joins
/// letters (Arabic), one joined run of clusters as shaped, in logical
/// reading order even for right-to-left scripts. Clusters with no ink (spaces) are left out.
///
/// Refused: control and format characters other than ZWJ and ZWNJ
/// ([`TextError::Invisible`], naming their code points), and a word with nothing to
/// draw once shaped ([`TextError::NothingToDraw`]).
///
/// ```
/// use mst::text::{shape_word, FontRequest};
/// let w = shape_word("SHARK", None, &FontRequest::Default).unwrap();
/// assert_eq!(w.glyphs.len(), 5);
/// assert_eq!(w.glyphs[0].text, "S");
/// ```
pub fn shape_word(word: &str, script: Option<Script>, font: &FontRequest) -> Result<ShapedWord, TextError> {
    let word: String = word.trim().nfc().collect();
    let chars = word.chars().count();
    if chars == 0 {
        return Err(TextError::Empty);
    }
    if chars > MAX_CHARS {
        return Err(TextError::TooLong { chars, max: MAX_CHARS });
    }
    let characters = invisible::refused(&word);
    if !characters.is_empty() {
        return Err(TextError::Invisible { characters });
    }
    let script = script.unwrap_or_else(|| detect_script(&word));
    let font = match choose(&word, script, font)? {
        Choice::Found(f) => f,
        Choice::Uncovered { character, fonts_tried } => {
            return Err(TextError::Uncovered { character, fonts_tried });
        }
    };
    let (glyphs, rtl) = shape_with(&font, &word, script)?;
    if glyphs.is_empty() {
        return Err(TextError::NothingToDraw);
    }
    Ok(ShapedWord { word, script, rtl, glyphs, font: font.font })
}

fn shape_with(font: &LoadedFont, word: &str, script: Script) -> Result<(Vec<Glyph>, bool), TextError> {
    let face = rustybuzz::Face::from_slice(font.data(), font.font.face_index).ok_or_else(|| TextError::Font {
        path: font.font.path.as_ref().map_or(font.font.name.clone(), |p| p.display().to_string()),
        reason: "the shaper cannot read it".into(),
    })?;
    let mut buffer = UnicodeBuffer::new();
    buffer.push_str(word);
    match script.shaping() {
        Some((tag, lang)) => {
            buffer.set_script(tag);
            buffer.set_language(lang.parse().expect("valid BCP 47 tag"));
            buffer.set_direction(if script.is_rtl() { Direction::RightToLeft } else { Direction::LeftToRight });
        }
        None => buffer.guess_segment_properties(),
    }
    let rtl = buffer.direction() == Direction::RightToLeft;
    // Discretionary ligatures would fuse letters that the deformation wants
    // to move apart; Arabic keeps them because its ligatures are required.
    let features: Vec<Feature> = if script == Script::Arabic {
        Vec::new()
    } else {
        ["-liga", "-clig", "-dlig"].iter().map(|f| f.parse().expect("valid feature")).collect()
    };
    let shaped = rustybuzz::shape(&face, &features, buffer);
    let upem = face.units_per_em() as f32;

    // Glyphs come in visual order; those of one cluster are adjacent.
    let mut clusters: Vec<(usize, Vec<Contour>)> = Vec::new();
    let mut pen = Vec2::ZERO;
    for (info, pos) in shaped.glyph_infos().iter().zip(shaped.glyph_positions()) {
        let origin = pen + Vec2::new(pos.x_offset as f32, pos.y_offset as f32);
        let mut builder = Builder::new(upem, Vec2::new(origin.x, -origin.y) / upem);
        face.outline_glyph(ttf_parser::GlyphId(info.glyph_id as u16), &mut builder);
        pen += Vec2::new(pos.x_advance as f32, pos.y_advance as f32);
        let contours = builder.finish();
        let cluster = info.cluster as usize;
        match clusters.last_mut() {
            Some((c, v)) if *c == cluster => v.extend(contours),
            _ => clusters.push((cluster, contours)),
        }
    }
    clusters.sort_by_key(|(c, _)| *c);
    let mut merged: Vec<(usize, Vec<Contour>)> = Vec::new();
    for (c, v) in clusters {
        match merged.last_mut() {
            Some((m, mv)) if *m == c => mv.extend(v),
            _ => merged.push((c, v)),
        }
    }
    // Clusters with ink, with their text.
    let inked: Vec<(&str, &Vec<Contour>)> = merged
        .iter()
        .enumerate()
        .filter(|(_, (_, contours))| !contours.is_empty())
        .map(|(k, (start, contours))| (&word[*start..merged.get(k + 1).map_or(word.len(), |n| n.0)], contours))
        .collect();
    // A joined run (cursive letters connected by the script) is one glyph:
    // the union of its letters as shaped, so the joins cannot come apart.
    let texts: Vec<&str> = inked.iter().map(|(t, _)| *t).collect();
    let glyphs = joined_runs(&texts)
        .into_iter()
        .map(|run| {
            let contours: Vec<Contour> = inked[run.clone()].iter().flat_map(|(_, c)| c.iter().cloned()).collect();
            let outline = resolve_overlaps(normalise_orientation(contours));
            let letters = if run.len() > 1 {
                inked[run.clone()].iter().map(|(_, c)| resolve_overlaps(normalise_orientation(c.to_vec()))).collect()
            } else {
                Vec::new()
            };
            Glyph { text: texts[run].concat(), outline, letters }
        })
        .collect();
    Ok((glyphs, rtl))
}
