//! Which writing system a word is in: it picks the default font, the shaping
//! direction and (downstream) the OCR weight.

use serde::{Deserialize, Serialize};
use unicode_script::{Script as Us, UnicodeScript};

/// The writing systems the engine knows how to typeset.
///
/// Japanese and Chinese share Han characters, so a word is Japanese as soon as
/// it contains kana, and Chinese when it is Han only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", try_from = "String")]
pub enum Script {
    /// Latin letters (and digits, punctuation).
    Latin,
    /// Han only: Simplified Chinese defaults.
    Chinese,
    /// Kana, with or without kanji.
    Japanese,
    /// Hangul.
    Korean,
    /// Arabic, joined and right to left.
    Arabic,
    /// Anything else: shaped with the fallback fonts, no per-script defaults.
    Other,
}

impl Script {
    /// Every script, in the order the API lists them.
    pub const ALL: [Script; 6] =
        [Script::Latin, Script::Chinese, Script::Japanese, Script::Korean, Script::Arabic, Script::Other];

    /// The lowercase name used in the API and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Script::Latin => "latin",
            Script::Chinese => "chinese",
            Script::Japanese => "japanese",
            Script::Korean => "korean",
            Script::Arabic => "arabic",
            Script::Other => "other",
        }
    }

    /// Whether the script is written top to bottom as well as in rows
    /// (Chinese and Japanese); a Latin, Korean or Arabic word is read in rows.
    pub fn reads_in_columns(self) -> bool {
        matches!(self, Script::Chinese | Script::Japanese)
    }

    /// Right-to-left scripts are laid out against the reading order.
    pub fn is_rtl(self) -> bool {
        self == Script::Arabic
    }

    /// Characters a font must have to count as covering this script
    /// (for [`super::available_fonts`]); `Other` has no such sample.
    pub(crate) fn samples(self) -> &'static str {
        match self {
            Script::Latin => "AZaz",
            Script::Chinese => "中国鱼鲨",
            Script::Japanese => "あのアン",
            Script::Korean => "가한글",
            Script::Arabic => "ابجل",
            Script::Other => "",
        }
    }

    /// The OpenType script tag and BCP 47 language rustybuzz shapes with;
    /// `None` lets rustybuzz guess from the text.
    pub(crate) fn shaping(self) -> Option<(rustybuzz::Script, &'static str)> {
        use rustybuzz::script;
        Some(match self {
            Script::Latin => (script::LATIN, "en"),
            Script::Chinese => (script::HAN, "zh-Hans"),
            Script::Japanese => (script::HIRAGANA, "ja"),
            Script::Korean => (script::HANGUL, "ko"),
            Script::Arabic => (script::ARABIC, "ar"),
            Script::Other => return None,
        })
    }
}

impl std::fmt::Display for Script {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Script {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Script::ALL.into_iter().find(|k| k.name().eq_ignore_ascii_case(s.trim())).ok_or_else(|| {
            format!("unknown script '{s}'; expected one of latin, chinese, japanese, korean, arabic, other")
        })
    }
}

impl TryFrom<String> for Script {
    type Error = String;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

/// Guesses the script of a word from its characters.
///
/// Kana make it Japanese, Hangul Korean, Han alone Chinese; Arabic letters
/// make it Arabic; any other letters make it `Other`; otherwise (Latin letters,
/// or digits and punctuation only) it is Latin.
///
/// ```
/// use mst::text::{detect_script, Script};
/// assert_eq!(detect_script("SHARK"), Script::Latin);
/// assert_eq!(detect_script("鲨鱼"), Script::Chinese);
/// assert_eq!(detect_script("大きい猫"), Script::Japanese);
/// assert_eq!(detect_script("고양이"), Script::Korean);
/// assert_eq!(detect_script("جمل"), Script::Arabic);
/// assert_eq!(detect_script("КОТ"), Script::Other);
/// ```
pub fn detect_script(word: &str) -> Script {
    let (mut kana, mut hangul, mut han, mut arabic, mut other) = (false, false, false, false, false);
    for c in word.chars() {
        match c.script() {
            Us::Hiragana | Us::Katakana => kana = true,
            Us::Hangul => hangul = true,
            Us::Han => han = true,
            Us::Arabic => arabic = true,
            Us::Latin | Us::Common | Us::Inherited | Us::Unknown => {}
            _ => other |= c.is_alphabetic(),
        }
    }
    if kana {
        Script::Japanese
    } else if hangul {
        Script::Korean
    } else if han {
        Script::Chinese
    } else if arabic {
        Script::Arabic
    } else if other {
        Script::Other
    } else {
        Script::Latin
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_words() {
        assert_eq!(detect_script("ねこ猫"), Script::Japanese);
        assert_eq!(detect_script("한국漢字"), Script::Korean);
        assert_eq!(detect_script("2024"), Script::Latin);
        assert_eq!("Arabic".parse::<Script>(), Ok(Script::Arabic));
        assert_eq!(serde_json::from_str::<Script>("\"Korean\"").unwrap(), Script::Korean);
        assert!(serde_json::from_str::<Script>("\"kor\"").is_err());
        assert_eq!(serde_json::to_string(&Script::Korean).unwrap(), "\"korean\"");
    }
}
