//! Characters a word may not carry: control (Cc) and format (Cf) characters.
//!
//! They draw nothing, and some of them change how the rest is drawn (U+202E reverses
//! the line, U+00AD may or may not show a hyphen); a word that carries them was not
//! typed to be typeset. They are refused rather than stripped, so what a client sent
//! is exactly what is stored and drawn. ZWJ (U+200D) and ZWNJ (U+200C) are the
//! exceptions: they are part of spelling (Persian, Indic scripts, emoji sequences).

use unicode_properties::{GeneralCategory, UnicodeGeneralCategory};

/// Zero-width joiner and non-joiner: format characters that spell, and so are allowed.
const ALLOWED: [char; 2] = ['\u{200C}', '\u{200D}'];

/// Whether `c` is a control or format character a word may not carry.
pub(super) fn is_refused(c: char) -> bool {
    !ALLOWED.contains(&c) && matches!(c.general_category(), GeneralCategory::Control | GeneralCategory::Format)
}

/// The refused characters of `word`, each once, in order of first appearance.
pub(super) fn refused(word: &str) -> Vec<char> {
    let mut out: Vec<char> = Vec::new();
    for c in word.chars().filter(|&c| is_refused(c)) {
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// `U+0000, U+202E`: how the error message names them.
pub(super) fn code_points(chars: &[char]) -> String {
    chars.iter().map(|c| format!("U+{:04X}", *c as u32)).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_and_format_characters_are_refused_but_joiners_are_not() {
        for c in ['\u{0}', '\u{7}', '\u{7F}', '\u{AD}', '\u{200B}', '\u{200E}', '\u{202E}', '\u{2066}', '\u{FEFF}'] {
            assert!(is_refused(c), "U+{:04X}", c as u32);
        }
        for c in ['A', ' ', '\u{200C}', '\u{200D}', 'é', '鲨', 'ب'] {
            assert!(!is_refused(c), "U+{:04X}", c as u32);
        }
    }

    #[test]
    fn each_refused_character_is_named_once() {
        let found = refused("F\u{0}I\u{202E}S\u{0}H");
        assert_eq!(found, vec!['\u{0}', '\u{202E}']);
        assert_eq!(code_points(&found), "U+0000, U+202E");
    }
}
