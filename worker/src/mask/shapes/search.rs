//! Finding shapes from what a person types, in any of the index's languages.
//!
//! [`search`] ranks every shape that matches a query, best first, by how it
//! matched ([`Match`], in this order): its name (the library's name, its emoji,
//! or its CLDR name in any language: 狐狸 is the fox's Chinese name), one of the
//! synonyms `find` takes, a CLDR keyword, a word of a name or keyword that
//! starts with the query, and last a name or keyword that merely contains it
//! (for scripts written without spaces). Synonyms rank above keywords so that
//! the first hit for a word is the shape `find` gives for it. Within a kind,
//! the library's order decides (the hand-chosen shapes first).
//!
//! [`concept`] picks the one shape for a free-text concept ("a red teapot").

use super::{MaskError, Shape, all, closest, normalise};
use std::sync::OnceLock;

/// How a shape matched a query, best first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Match {
    /// The query is the shape's name (or its CLDR name in a language).
    Name,
    /// One of its synonyms.
    Synonym,
    /// One of its CLDR keywords.
    Keyword,
    /// A name or keyword starts with the query.
    Prefix,
    /// A name or keyword contains the query.
    Partial,
}

impl Match {
    /// The name the API and the CLI print.
    pub fn as_str(self) -> &'static str {
        match self {
            Match::Name => "name",
            Match::Synonym => "synonym",
            Match::Keyword => "keyword",
            Match::Prefix => "prefix",
            Match::Partial => "partial",
        }
    }
}

/// One search result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hit {
    /// The shape found.
    pub shape: &'static Shape,
    /// How it matched.
    pub matched: Match,
}

/// A shape's words, normalised once: what a query is compared with.
struct Terms {
    names: Vec<String>,
    synonyms: Vec<String>,
    keywords: Vec<String>,
}

fn terms() -> &'static [Terms] {
    static TERMS: OnceLock<Vec<Terms>> = OnceLock::new();
    TERMS.get_or_init(|| {
        all()
            .iter()
            .map(|s| {
                let mut names = vec![normalise(s.name), normalise(s.emoji)];
                names.extend(s.labels.iter().filter(|l| !l.name.is_empty()).map(|l| normalise(l.name)));
                let keywords = s.labels.iter().flat_map(|l| &l.keywords).map(|k| normalise(k)).collect();
                Terms { names, synonyms: s.synonyms.iter().map(|w| normalise(w)).collect(), keywords }
            })
            .collect()
    })
}

/// Whether a query this short may match inside words: Latin letters need two,
/// a CJK or other ideographic character is a word on its own.
fn long_enough(q: &str) -> bool {
    q.chars().count() >= 2 || !q.is_ascii()
}

/// How well `q` (normalised) matches one shape's words, if at all.
fn rank(q: &str, t: &Terms) -> Option<Match> {
    let all_words = || t.names.iter().chain(&t.synonyms).chain(&t.keywords);
    let exact = |words: &[String]| words.iter().any(|w| w == q);
    if exact(&t.names) {
        Some(Match::Name)
    } else if exact(&t.synonyms) {
        Some(Match::Synonym)
    } else if exact(&t.keywords) {
        Some(Match::Keyword)
    } else if !long_enough(q) {
        None
    } else if all_words().any(|w| w.starts_with(q) || w.split(' ').any(|part| part.starts_with(q))) {
        Some(Match::Prefix)
    } else if all_words().any(|w| w.contains(q)) {
        Some(Match::Partial)
    } else {
        None
    }
}

/// Every shape matching `query`, best first (see the module doc). A plural
/// `s` is dropped when the query as typed matches nothing exactly. An empty
/// query matches nothing.
///
/// ```
/// use mst::mask::shapes::{search, Match};
/// let hits = search("狐狸");
/// assert_eq!((hits[0].shape.name, hits[0].matched), ("fox", Match::Name));
/// assert_eq!(search("고양이")[0].shape.name, "cat");
/// ```
pub fn search(query: &str) -> Vec<Hit> {
    let q = normalise(query);
    if q.is_empty() {
        return vec![];
    }
    let mut hits = ranked(&q);
    let exact = hits.first().is_some_and(|h| h.matched <= Match::Keyword);
    if !exact && let Some(singular) = q.strip_suffix('s').filter(|s| !s.is_empty()) {
        let better: Vec<Hit> = ranked(singular).into_iter().filter(|h| h.matched <= Match::Keyword).collect();
        if !better.is_empty() {
            hits.retain(|h| !better.iter().any(|b| b.shape.name == h.shape.name));
            hits.splice(0..0, better);
        }
    }
    hits
}

fn ranked(q: &str) -> Vec<Hit> {
    let mut hits: Vec<Hit> =
        all().iter().zip(terms()).filter_map(|(shape, t)| rank(q, t).map(|matched| Hit { shape, matched })).collect();
    hits.sort_by_key(|h| h.matched); // stable: the library's order within a kind
    hits
}

/// The one shape for a free-text concept: the best hit for the whole text if
/// it matches a name, synonym, keyword or the start of a word; else the best
/// exact match of one of its words; else the longest name or keyword written
/// inside it (一只狐狸 → fox). No match is [`MaskError::UnknownConcept`] with
/// the closest names.
///
/// ```
/// use mst::mask::shapes::{concept, Match};
/// assert_eq!(concept("teapot").unwrap().shape.name, "teapot");
/// assert_eq!(concept("a big red teapot").unwrap().shape.name, "teapot");
/// assert!(concept("qqqqzzzz").is_err());
/// ```
pub fn concept(text: &str) -> Result<Hit, MaskError> {
    let q = normalise(text);
    if let Some(h) = search(&q).into_iter().next().filter(|h| h.matched <= Match::Prefix) {
        return Ok(h);
    }
    let by_word = q
        .split(' ')
        .filter(|w| long_enough(w))
        .filter_map(|w| search(w).into_iter().next().filter(|h| h.matched <= Match::Keyword))
        .min_by_key(|h| h.matched);
    if let Some(h) = by_word {
        return Ok(h);
    }
    if let Some(h) = inside(&q) {
        return Ok(h);
    }
    Err(MaskError::UnknownConcept { concept: text.trim().to_string(), closest: closest(&q) })
}

/// The shape whose name or keyword (two characters at least) is the longest
/// one written inside `q`: as whole words for text with spaces, anywhere for
/// scripts that have none.
fn inside(q: &str) -> Option<Hit> {
    let padded = format!(" {q} ");
    let occurs = |w: &str| {
        w.chars().count() >= 2 && if w.is_ascii() { padded.contains(&format!(" {w} ")) } else { q.contains(w) }
    };
    let mut best: Option<(usize, Hit)> = None;
    for (shape, t) in all().iter().zip(terms()) {
        for (words, matched) in [(&t.names, Match::Name), (&t.synonyms, Match::Synonym), (&t.keywords, Match::Keyword)]
        {
            for w in words.iter().filter(|w| occurs(w)) {
                let len = w.chars().count();
                if best.is_none_or(|(l, b)| len > l || (len == l && matched < b.matched)) {
                    best = Some((len, Hit { shape, matched }));
                }
            }
        }
    }
    best.map(|(_, h)| h)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(q: &str) -> Vec<&'static str> {
        search(q).iter().map(|h| h.shape.name).collect()
    }

    #[test]
    fn an_exact_name_comes_before_synonyms_keywords_and_partial_matches() {
        let hits = search("cat");
        assert_eq!((hits[0].shape.name, hits[0].matched), ("cat", Match::Name));
        let kinds: Vec<Match> = hits.iter().map(|h| h.matched).collect();
        assert!(kinds.is_sorted(), "ranked by kind: {kinds:?}");
        assert!(kinds.contains(&Match::Keyword), "other cats by keyword: {:?}", names("cat"));
        let cow = hits.iter().find(|h| h.shape.name == "cow").expect("cattle, a synonym of cow, starts with 'cat'");
        assert_eq!(cow.matched, Match::Prefix);
    }

    #[test]
    fn a_synonym_ranks_above_a_keyword_so_search_agrees_with_find() {
        let hits = search("bunny");
        assert_eq!((hits[0].shape.name, hits[0].matched), ("rabbit", Match::Synonym));
        assert_eq!(super::super::find("bunny").unwrap().name, hits[0].shape.name);
        assert!(hits[1..].iter().any(|h| h.matched == Match::Keyword), "the rabbit face has the keyword bunny");
    }

    #[test]
    fn keywords_find_shapes_whose_names_differ() {
        let hits = search("joey");
        assert_eq!(hits[0].shape.name, "kangaroo");
        assert_eq!(hits[0].matched, Match::Keyword);
    }

    #[test]
    fn every_language_of_the_data_finds_its_shapes() {
        for (q, want) in
            [("狐狸", "fox"), ("고양이", "cat"), ("サメ", "shark"), ("سمكة قرش", "shark"), ("鲨鱼", "shark")]
        {
            assert_eq!(names(q).first().copied(), Some(want), "{q}");
        }
        // A single CJK character is a word: 猫 is a keyword of the cat.
        assert!(names("猫").contains(&"cat"));
    }

    #[test]
    fn prefixes_and_plurals_and_nothing() {
        assert!(names("tea").contains(&"teapot"), "prefix");
        assert_eq!(names("teapots").first().copied(), Some("teapot"), "plural");
        assert!(search("").is_empty());
        assert!(search("q").is_empty(), "one Latin letter matches inside nothing");
        assert!(search("qqqqzzzz").is_empty());
    }

    #[test]
    fn a_concept_is_the_best_match_of_the_text_or_of_a_word_in_it() {
        assert_eq!(concept("teapot").unwrap().shape.name, "teapot");
        assert_eq!(concept("Teapot").unwrap().matched, Match::Name);
        assert_eq!(concept("a small violin").unwrap().shape.name, "violin");
        assert_eq!(concept("一只狐狸").unwrap().shape.name, "fox", "written inside a phrase without spaces");
        assert_eq!(concept("kangaroo").unwrap().shape.name, "kangaroo");
        let err = concept("sharkk qqzz").unwrap_err();
        let MaskError::UnknownConcept { concept: c, closest } = &err else { panic!("{err}") };
        assert_eq!(c, "sharkk qqzz");
        assert!(closest.iter().any(|n| n == "shark"), "{closest:?}");
        assert!(err.to_string().contains("shark"), "{err}");
    }

    #[test]
    fn every_shape_is_found_first_by_its_own_name() {
        for s in all() {
            let first = search(s.name)[0];
            assert_eq!((first.shape.name, first.matched), (s.name, Match::Name), "{}", s.name);
        }
    }
}
