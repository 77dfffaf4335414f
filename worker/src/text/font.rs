//! Font loading and resolution: the fonts embedded in the binary, the system
//! fonts found in the fontconfig directories, and the order in which they are
//! tried for a word.
//!
//! Parsing is lazy (ttf-parser reads tables on demand), so a loaded font is
//! just its bytes; system fonts are read once and cached for the life of the
//! process because `shape_word` runs for every job.

use super::{Script, TextError};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// Which font to typeset a word with.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum FontRequest {
    /// The default font of the word's script.
    #[default]
    Default,
    /// A font file (TTF, OTF or a TTC collection) and the face index in it.
    Path(PathBuf, u32),
    /// A family, full or PostScript name, or the file name of an available font.
    Named(String),
}

impl FontRequest {
    /// A command-line or suite-file font: a path when it names an existing
    /// file or looks like one, else a name.
    pub fn from_arg(font: &str, face: u32) -> FontRequest {
        let looks_like_file = [".ttf", ".otf", ".ttc"].iter().any(|x| font.to_lowercase().ends_with(x));
        if std::path::Path::new(font).exists() || font.contains('/') || looks_like_file {
            FontRequest::Path(PathBuf::from(font), face)
        } else {
            FontRequest::Named(font.to_owned())
        }
    }
}

/// The font a word was actually typeset with.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FontRef {
    /// The face's name, as clients ask for it.
    pub name: String,
    /// `None` for a font embedded in the binary.
    pub path: Option<PathBuf>,
    /// The face within a collection file (0 for a single-face file).
    pub face_index: u32,
}

/// One font face that `FontRequest::Named` can choose, for a "list fonts" API.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FontInfo {
    /// The face's name, as clients ask for it.
    pub name: String,
    /// Its file (`None`: embedded in the binary).
    pub path: Option<PathBuf>,
    /// The face within a collection file.
    pub face_index: u32,
    /// The scripts whose sample characters the face covers.
    pub scripts: Vec<Script>,
}

/// A font ready to parse: its identity and its bytes.
pub(crate) struct LoadedFont {
    pub(crate) font: FontRef,
    bytes: Bytes,
}

enum Bytes {
    Static(&'static [u8]),
    Shared(Arc<[u8]>),
}

impl LoadedFont {
    pub(crate) fn data(&self) -> &[u8] {
        match &self.bytes {
            Bytes::Static(b) => b,
            Bytes::Shared(b) => b,
        }
    }

    pub(crate) fn face(&self) -> ttf_parser::Face<'_> {
        // Checked when the font was loaded.
        ttf_parser::Face::parse(self.data(), self.font.face_index).expect("font parsed when loaded")
    }

    /// Whether the face has a glyph for every visible character of `word`.
    pub(crate) fn first_missing(&self, word: &str) -> Option<char> {
        let face = self.face();
        word.chars().filter(|&c| !is_invisible(c)).find(|&c| face.glyph_index(c).is_none())
    }
}

/// Characters that need no glyph of their own (spaces, joiners, selectors).
pub(crate) fn is_invisible(c: char) -> bool {
    c.is_whitespace() || c.is_control() || matches!(c, '\u{200B}'..='\u{200F}' | '\u{2060}' | '\u{FE00}'..='\u{FE0F}')
}

/// A font compiled into the binary, so the engine works with no fonts installed.
struct Embedded {
    name: &'static str,
    bytes: &'static [u8],
    script: Script,
}

const EMBEDDED: &[Embedded] = &[
    Embedded {
        name: "LeagueSpartan-Black",
        bytes: include_bytes!("../../assets/fonts/LeagueSpartan-Black.otf"),
        script: Script::Latin,
    },
    Embedded {
        name: "NotoSansArabic-Bold-subset",
        bytes: include_bytes!("../../assets/fonts/NotoSansArabic-Bold-subset.ttf"),
        script: Script::Arabic,
    },
    Embedded {
        name: "NotoSansCJKSC-Bold-subset",
        bytes: include_bytes!("../../assets/fonts/NotoSansCJKSC-Bold-subset.otf"),
        script: Script::Chinese,
    },
    Embedded {
        name: "NotoSansCJKJP-Bold-subset",
        bytes: include_bytes!("../../assets/fonts/NotoSansCJKJP-Bold-subset.otf"),
        script: Script::Japanese,
    },
    Embedded {
        name: "NotoSansCJKKR-Bold-subset",
        bytes: include_bytes!("../../assets/fonts/NotoSansCJKKR-Bold-subset.otf"),
        script: Script::Korean,
    },
];

fn embedded(e: &Embedded) -> LoadedFont {
    LoadedFont { font: FontRef { name: e.name.to_string(), path: None, face_index: 0 }, bytes: Bytes::Static(e.bytes) }
}

fn embedded_for(script: Script) -> impl Iterator<Item = &'static Embedded> {
    EMBEDDED.iter().filter(move |e| e.script == script)
}

/// One entry of a script's default chain: a system file (found by file name
/// in the font directories) or an embedded font.
enum Fallback {
    System(&'static str, u32),
    Embedded(Script),
}

/// The fonts tried for a script when none is requested, best first. System
/// CJK fonts come first because the embedded ones are small test subsets.
fn defaults(script: Script) -> &'static [Fallback] {
    use Fallback::*;
    match script {
        Script::Latin | Script::Other => &[Embedded(Script::Latin), System("NotoSans-Bold.ttf", 0)],
        Script::Arabic => {
            &[Embedded(Script::Arabic), System("NotoSansArabic-Bold.ttf", 0), System("NotoKufiArabic-Bold.ttf", 0)]
        }
        Script::Chinese => &[System("NotoSansCJK-Bold.ttc", 2), Embedded(Script::Chinese)],
        Script::Japanese => &[System("NotoSansCJK-Bold.ttc", 0), Embedded(Script::Japanese)],
        Script::Korean => &[System("NotoSansCJK-Bold.ttc", 1), System("NanumSquareB.ttf", 0), Embedded(Script::Korean)],
    }
}

/// The directories searched for system fonts: the usual fontconfig ones plus
/// those listed in `MST_FONT_DIRS` (separated like `PATH`). They are walked
/// once per process, at the first lookup, so set the variable before that.
pub fn font_dirs() -> Vec<PathBuf> {
    let mut dirs = vec![PathBuf::from("/usr/share/fonts"), PathBuf::from("/usr/local/share/fonts")];
    if let Some(home) = std::env::var_os("HOME") {
        let home = PathBuf::from(home);
        dirs.push(home.join(".fonts"));
        dirs.push(home.join(".local/share/fonts"));
    }
    if let Some(extra) = std::env::var_os("MST_FONT_DIRS") {
        dirs.extend(std::env::split_paths(&extra));
    }
    dirs
}

/// Every font file under the font directories, sorted; a cheap directory
/// walk that reads no font.
fn font_files() -> &'static [PathBuf] {
    static FILES: OnceLock<Vec<PathBuf>> = OnceLock::new();
    FILES.get_or_init(|| {
        let mut out = Vec::new();
        for d in font_dirs() {
            walk(&d, 0, &mut out);
        }
        out.sort();
        out.dedup();
        out
    })
}

fn walk(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if depth < 8 {
                walk(&p, depth + 1, out);
            }
        } else if is_font_file(&p) {
            out.push(p);
        }
    }
}

fn is_font_file(p: &Path) -> bool {
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    matches!(ext.as_str(), "ttf" | "otf" | "ttc" | "otc")
}

fn find_file(file_name: &str) -> Option<&'static Path> {
    font_files()
        .iter()
        .find(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.eq_ignore_ascii_case(file_name)))
        .map(PathBuf::as_path)
}

/// Reads a font file, cached when it is a system font (`cache`), and checks
/// that the face parses.
fn load_file(path: &Path, face_index: u32, cache: bool) -> Result<LoadedFont, TextError> {
    static CACHE: OnceLock<Mutex<HashMap<PathBuf, Arc<[u8]>>>> = OnceLock::new();
    let err = |reason: String| TextError::Font { path: path.display().to_string(), reason };
    let cached = if cache { CACHE.get_or_init(Default::default).lock().unwrap().get(path).cloned() } else { None };
    let bytes: Arc<[u8]> = match cached {
        Some(b) => b,
        None => {
            let b: Arc<[u8]> = std::fs::read(path).map_err(|e| err(e.to_string()))?.into();
            if cache {
                CACHE.get_or_init(Default::default).lock().unwrap().insert(path.to_path_buf(), b.clone());
            }
            b
        }
    };
    let face = ttf_parser::Face::parse(&bytes, face_index).map_err(|e| {
        let faces = ttf_parser::fonts_in_collection(&bytes).unwrap_or(1);
        if face_index >= faces {
            err(format!("it has {faces} face(s), so there is no face {face_index}"))
        } else {
            err(format!("it is not a usable TrueType/OpenType font ({e})"))
        }
    })?;
    let name = face_name(&face).unwrap_or_else(|| file_stem(path));
    Ok(LoadedFont { font: FontRef { name, path: Some(path.to_path_buf()), face_index }, bytes: Bytes::Shared(bytes) })
}

fn file_stem(p: &Path) -> String {
    p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

fn name_of(face: &ttf_parser::Face<'_>, id: u16) -> Option<String> {
    face.names().into_iter().filter(|n| n.name_id == id).find_map(|n| n.to_string()).filter(|s| !s.is_empty())
}

/// The PostScript name: unique per face, even inside a collection.
fn face_name(face: &ttf_parser::Face<'_>) -> Option<String> {
    use ttf_parser::name_id;
    name_of(face, name_id::POST_SCRIPT_NAME).or_else(|| name_of(face, name_id::FULL_NAME))
}

/// What the expensive index knows of one system face.
struct Indexed {
    info: FontInfo,
    /// Lowercased family, typographic family and full names.
    names: Vec<String>,
    weight: u16,
    /// The code points the face maps, as sorted inclusive ranges, so the
    /// last-resort search reads no file.
    coverage: Vec<(u32, u32)>,
}

impl Indexed {
    fn covers(&self, c: char) -> bool {
        let c = c as u32;
        let i = self.coverage.partition_point(|r| r.1 < c);
        self.coverage.get(i).is_some_and(|r| r.0 <= c)
    }
}

fn coverage(face: &ttf_parser::Face<'_>) -> Vec<(u32, u32)> {
    let mut cps = Vec::new();
    if let Some(cmap) = face.tables().cmap {
        for t in cmap.subtables.into_iter().filter(|t| t.is_unicode()) {
            t.codepoints(|c| {
                if t.glyph_index(c).is_some_and(|g| g.0 != 0) {
                    cps.push(c)
                }
            });
        }
    }
    cps.sort_unstable();
    cps.dedup();
    let mut out: Vec<(u32, u32)> = Vec::new();
    for c in cps {
        match out.last_mut() {
            Some(r) if r.1 + 1 == c => r.1 = c,
            _ => out.push((c, c)),
        }
    }
    out
}

/// Every face of every system font, read once (all files are parsed, which
/// takes a second or so on a full Noto install).
fn index() -> &'static [Indexed] {
    static INDEX: OnceLock<Vec<Indexed>> = OnceLock::new();
    INDEX.get_or_init(|| {
        font_files()
            .par_iter()
            .flat_map_iter(|path| {
                let data = std::fs::read(path).unwrap_or_default();
                let faces = ttf_parser::fonts_in_collection(&data).unwrap_or(1);
                (0..faces)
                    .filter_map(|i| {
                        let face = ttf_parser::Face::parse(&data, i).ok()?;
                        Some(indexed(&face, path, i))
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    })
}

fn indexed(face: &ttf_parser::Face<'_>, path: &Path, face_index: u32) -> Indexed {
    use ttf_parser::name_id;
    let names = [name_id::FAMILY, name_id::TYPOGRAPHIC_FAMILY, name_id::FULL_NAME, name_id::POST_SCRIPT_NAME]
        .into_iter()
        .filter_map(|id| name_of(face, id))
        .map(|n| n.to_lowercase())
        .collect();
    Indexed {
        info: FontInfo {
            name: face_name(face).unwrap_or_else(|| file_stem(path)),
            path: Some(path.to_path_buf()),
            face_index,
            scripts: scripts_of(face),
        },
        names,
        weight: face.weight().to_number(),
        coverage: coverage(face),
    }
}

fn scripts_of(face: &ttf_parser::Face<'_>) -> Vec<Script> {
    Script::ALL
        .into_iter()
        .filter(|s| !s.samples().is_empty() && s.samples().chars().all(|c| face.glyph_index(c).is_some()))
        .collect()
}

/// The embedded fonts, then every face of every system font.
///
/// The first call reads every font file in the font directories (about a
/// second); later calls are free.
pub fn available_fonts() -> Vec<FontInfo> {
    let mut out: Vec<FontInfo> = EMBEDDED
        .iter()
        .map(|e| {
            let face = ttf_parser::Face::parse(e.bytes, 0).expect("embedded fonts parse");
            FontInfo { name: e.name.to_string(), path: None, face_index: 0, scripts: scripts_of(&face) }
        })
        .collect();
    // A system copy of an embedded font (Debian's League Spartan) is listed once.
    for i in index() {
        if !out.iter().any(|f| f.name == i.info.name) {
            out.push(i.info.clone());
        }
    }
    out
}

fn squash(s: &str) -> String {
    s.chars().filter(|c| !matches!(c, ' ' | '-' | '_')).flat_map(char::to_lowercase).collect()
}

/// Resolves `FontRequest::Named`: an embedded font's name, a file name (with
/// or without extension), then a family/full/PostScript name, preferring the
/// face whose weight is nearest bold among faces of one family.
fn named(name: &str) -> Result<LoadedFont, TextError> {
    let want = squash(name);
    if let Some(e) = EMBEDDED.iter().find(|e| squash(e.name) == want) {
        return Ok(embedded(e));
    }
    let by_file = font_files().iter().find(|p| {
        let file = p.file_name().map(|n| squash(&n.to_string_lossy()));
        file.as_deref() == Some(want.as_str()) || squash(&file_stem(p)) == want
    });
    if let Some(p) = by_file {
        return load_file(p, 0, true);
    }
    let best = index()
        .iter()
        .filter(|i| i.names.iter().any(|n| squash(n) == want))
        .min_by_key(|i| (i.weight as i32 - 700).abs());
    match best {
        Some(i) => load_file(i.info.path.as_deref().expect("system fonts have paths"), i.info.face_index, true),
        None => Err(TextError::Font {
            path: name.to_string(),
            reason: "no available font has this name or file name (see the list of fonts)".into(),
        }),
    }
}

/// The outcome of choosing a font for a word.
pub(crate) enum Choice {
    Found(LoadedFont),
    /// No font tried covers the word: `character` is one it lacks.
    Uncovered {
        character: char,
        fonts_tried: Vec<String>,
    },
}

/// Picks the first font that covers every visible character of `word`: the
/// requested one, then the script's defaults, then any installed face that
/// covers the script. A requested font that cannot be loaded is an error,
/// never silently replaced.
pub(crate) fn choose(word: &str, script: Script, request: &FontRequest) -> Result<Choice, TextError> {
    let mut tried: Vec<LoadedFont> = Vec::new();
    let requested = match request {
        FontRequest::Default => None,
        FontRequest::Path(p, i) => Some(load_file(p, *i, false)?),
        FontRequest::Named(n) => Some(named(n)?),
    };
    let chain = requested.into_iter().map(Ok).chain(defaults(script).iter().filter_map(|d| match d {
        Fallback::Embedded(s) => embedded_for(*s).next().map(embedded).map(Ok),
        Fallback::System(file, i) => find_file(file).map(|p| load_file(p, *i, true)),
    }));
    for f in chain {
        // A missing or broken system default is skipped: the next one stands in.
        let Ok(f) = f else { continue };
        if tried.iter().any(|t| t.font == f.font) {
            continue;
        }
        if f.first_missing(word).is_none() {
            return Ok(Choice::Found(f));
        }
        tried.push(f);
    }
    // Last resort: any installed face that claims the script and covers the word.
    let mut others = 0;
    let mut candidates: Vec<&Indexed> = index()
        .iter()
        .filter(|i| script == Script::Other || script.samples().is_empty() || i.info.scripts.contains(&script))
        .filter(|i| !tried.iter().any(|t| t.font.path == i.info.path && t.font.face_index == i.info.face_index))
        .collect();
    candidates.sort_by_key(|i| (i.weight as i32 - 700).abs());
    for i in candidates {
        if word.chars().all(|c| is_invisible(c) || i.covers(c)) {
            let path = i.info.path.as_deref().expect("system fonts have paths");
            if let Ok(f) = load_file(path, i.info.face_index, true) {
                return Ok(Choice::Found(f));
            }
        }
        others += 1;
    }
    let visible: Vec<char> = word.chars().filter(|&c| !is_invisible(c)).collect();
    let character = visible
        .iter()
        .copied()
        .find(|&c| tried.iter().all(|t| t.face().glyph_index(c).is_none()))
        .or_else(|| tried.first().and_then(|t| t.first_missing(word)))
        .unwrap_or(visible[0]);
    let mut fonts_tried: Vec<String> = tried.iter().map(|t| t.font.name.clone()).collect();
    if others > 0 {
        fonts_tried.push(format!("{others} other installed font{}", if others == 1 { "" } else { "s" }));
    }
    Ok(Choice::Uncovered { character, fonts_tried })
}
