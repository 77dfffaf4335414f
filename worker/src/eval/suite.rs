//! The suite an evaluation runs: words, their language and concept, and the
//! mask each is shaped into. The default is six concepts in five languages
//! (`worker/assets/eval/suite.toml`); `--suite` reads another (TOML or
//! JSON), `--masks` swaps every mask for `DIR/<concept>.png`.

use crate::input::{JobInput, MaskSource, WordInput};
use crate::text::{FontRequest, Script};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

const DEFAULT_SUITE: &str = include_str!("../../assets/eval/suite.toml");

/// The languages the suite covers; each has its script and its readers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Language {
    English,
    Chinese,
    Japanese,
    Korean,
    Arabic,
}

impl Language {
    pub const ALL: [Language; 5] =
        [Language::English, Language::Chinese, Language::Japanese, Language::Korean, Language::Arabic];

    pub fn script(self) -> Script {
        match self {
            Language::English => Script::Latin,
            Language::Chinese => Script::Chinese,
            Language::Japanese => Script::Japanese,
            Language::Korean => Script::Korean,
            Language::Arabic => Script::Arabic,
        }
    }

    /// Tesseract's language pack.
    pub fn tesseract(self) -> &'static str {
        match self {
            Language::English => "eng",
            Language::Chinese => "chi_sim",
            Language::Japanese => "jpn",
            Language::Korean => "kor",
            Language::Arabic => "ara",
        }
    }

    /// PP-OCRv6 reads Latin, Chinese and Japanese, not Korean or Arabic.
    pub fn ppocr_reads(self) -> bool {
        matches!(self, Language::English | Language::Chinese | Language::Japanese)
    }

    pub fn name(self) -> &'static str {
        match self {
            Language::English => "English",
            Language::Chinese => "Chinese",
            Language::Japanese => "Japanese",
            Language::Korean => "Korean",
            Language::Arabic => "Arabic",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    pub word: String,
    pub language: Language,
    pub concept: String,
    pub mask: MaskSource,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub font: Option<String>,
}

impl Entry {
    /// The entry as a job's input: the word in its language and font, its mask.
    pub fn input(&self) -> JobInput {
        let font = self.font.as_deref().map_or(FontRequest::Default, |f| FontRequest::from_arg(f, 0));
        let word = WordInput { word: self.word.clone(), script: Some(self.language.script()), font };
        JobInput { word, mask: self.mask.clone() }
    }
}

/// An entry as written in a suite file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    word: String,
    language: Language,
    concept: String,
    shape: Option<String>,
    mask: Option<PathBuf>,
    font: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuite {
    entry: Vec<RawEntry>,
}

#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    #[error("cannot read the suite {path}: {reason}")]
    Read { path: String, reason: String },
    #[error("the suite {path} is not valid: {reason}")]
    Invalid { path: String, reason: String },
    #[error(
        "--masks {dir} has no mask for any concept of the suite ({missing}; looked for <concept>.png, .jpg, .jpeg, .webp)"
    )]
    MissingMasks { dir: String, missing: String },
}

/// The default suite: 6 concepts × 5 languages.
pub fn default_suite() -> Vec<Entry> {
    parse(DEFAULT_SUITE, "toml", Path::new(".")).expect("the built-in suite parses")
}

/// The engine issue's five words, one per language, from the default suite.
pub fn engine_words() -> Vec<Entry> {
    let five = ["SHARK", "鲨鱼", "うさぎ", "고양이", "جمل"];
    default_suite().into_iter().filter(|e| five.contains(&e.word.as_str())).collect()
}

/// Reads a suite file (`.json`, else TOML); mask paths are relative to it.
pub fn load_suite(path: &Path) -> Result<Vec<Entry>, SuiteError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SuiteError::Read { path: path.display().to_string(), reason: e.to_string() })?;
    let format = if path.extension().is_some_and(|e| e == "json") { "json" } else { "toml" };
    parse(&text, format, path.parent().unwrap_or(Path::new(".")))
        .map_err(|reason| SuiteError::Invalid { path: path.display().to_string(), reason })
}

fn parse(text: &str, format: &str, base: &Path) -> Result<Vec<Entry>, String> {
    let raw: RawSuite = if format == "json" {
        serde_json::from_str(text).map_err(|e| e.to_string())?
    } else {
        toml::from_str(text).map_err(|e| match e.span() {
            Some(span) => format!("line {}: {}", text[..span.start].lines().count().max(1), e.message()),
            None => e.message().to_owned(),
        })?
    };
    if raw.entry.is_empty() {
        return Err("it has no entries".into());
    }
    raw.entry
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            let mask = match (e.shape, e.mask) {
                (Some(_), Some(_)) => return Err(format!("entry {} ({}) gives both shape and mask", i + 1, e.word)),
                (Some(s), None) => MaskSource::Shape(s),
                (None, Some(p)) => MaskSource::Path(base.join(p)),
                (None, None) => MaskSource::Shape(e.concept.clone()),
            };
            Ok(Entry { word: e.word, language: e.language, concept: e.concept, mask, font: e.font })
        })
        .collect()
}

/// Points every entry at `dir/<concept>.<png|jpg|jpeg|webp>` and drops the
/// entries whose concept has no mask there; returns those concepts (a
/// folder with none of them is an error that names them all).
pub fn with_masks_from(entries: &mut Vec<Entry>, dir: &Path) -> Result<Vec<String>, SuiteError> {
    let mut missing: Vec<String> = Vec::new();
    entries.retain_mut(|e| {
        let found =
            ["png", "jpg", "jpeg", "webp"].iter().map(|x| dir.join(format!("{}.{x}", e.concept))).find(|p| p.is_file());
        match found {
            Some(p) => {
                e.mask = MaskSource::Path(p);
                true
            }
            None => {
                if !missing.contains(&e.concept) {
                    missing.push(e.concept.clone());
                }
                false
            }
        }
    });
    if entries.is_empty() {
        return Err(SuiteError::MissingMasks { dir: dir.display().to_string(), missing: missing.join(", ") });
    }
    Ok(missing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_suite_is_six_concepts_in_five_languages() {
        let s = default_suite();
        assert_eq!(s.len(), 30);
        for lang in Language::ALL {
            let concepts: Vec<&str> = s.iter().filter(|e| e.language == lang).map(|e| e.concept.as_str()).collect();
            assert_eq!(concepts, ["shark", "cat", "rabbit", "camel", "horse", "bird"], "{lang:?}");
        }
        for e in &s {
            let n = e.word.chars().count();
            assert!((2..=5).contains(&n), "{} has {n} characters", e.word);
            assert_eq!(crate::text::detect_script(&e.word), e.language.script(), "{}", e.word);
            let MaskSource::Shape(name) = &e.mask else { panic!("{} has no built-in shape", e.word) };
            assert!(crate::mask::shapes::find(name).is_ok(), "no built-in shape {name}");
        }
    }

    #[test]
    fn suite_files_parse_and_bad_ones_say_why() {
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("s.json");
        std::fs::write(
            &json,
            r#"{"entry":[{"word":"FISH","language":"english","concept":"fish","mask":"m/fish.png"}]}"#,
        )
        .unwrap();
        let s = load_suite(&json).unwrap();
        assert_eq!(s[0].mask, MaskSource::Path(dir.path().join("m/fish.png")));
        for (text, says) in [
            ("[[entry]]\nword = \"A\"\nlanguage = \"klingon\"\nconcept = \"x\"\n", "klingon"),
            ("[[entry]]\nword = \"A\"\nlanguage = \"english\"\nconcept = \"x\"\ncolour = 1\n", "colour"),
            (
                "[[entry]]\nword = \"AB\"\nlanguage = \"english\"\nconcept = \"x\"\nshape = \"cat\"\nmask = \"a.png\"\n",
                "both",
            ),
            ("entry = []\n", "no entries"),
        ] {
            let p = dir.path().join("bad.toml");
            std::fs::write(&p, text).unwrap();
            let e = load_suite(&p).unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
        }
        assert!(load_suite(&dir.path().join("none.toml")).unwrap_err().to_string().contains("cannot read"));
    }

    #[test]
    fn masks_from_a_folder_name_what_is_missing() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = default_suite();
        let e = with_masks_from(&mut s, dir.path()).unwrap_err().to_string();
        assert!(e.contains("shark, cat, rabbit, camel, horse, bird"), "{e}");
        std::fs::write(dir.path().join("shark.png"), b"x").unwrap();
        std::fs::write(dir.path().join("cat.webp"), b"x").unwrap();
        let mut s = default_suite();
        let skipped = with_masks_from(&mut s, dir.path()).unwrap();
        assert_eq!(skipped, ["rabbit", "camel", "horse", "bird"]);
        assert_eq!(s.len(), 10, "shark and cat in five languages");
        assert!(
            s.iter().filter(|e| e.concept == "cat").all(|e| e.mask == MaskSource::Path(dir.path().join("cat.webp")))
        );
    }
}
