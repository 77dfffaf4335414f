//! The built-in silhouette library: monochrome Noto Emoji glyphs (OFL-1.1)
//! chosen because each draws the whole object as one filled shape (a full
//! body, not a face), rasterised on demand.

use super::{Mask, MaskError, morph::Bitmap};

/// A built-in shape: its name, the other words that find it, and the emoji
/// whose glyph is its silhouette.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Shape {
    pub name: &'static str,
    pub synonyms: &'static [&'static str],
    pub emoji: char,
}

const fn s(name: &'static str, synonyms: &'static [&'static str], emoji: char) -> Shape {
    Shape { name, synonyms, emoji }
}

/// deploy/assets/make-silhouettes.py reads this table to subset the font.
static SHAPES: &[Shape] = &[
    s("shark", &[], '🦈'),
    s("fish", &[], '🐟'),
    s("whale", &[], '🐋'),
    s("dolphin", &[], '🐬'),
    s("octopus", &[], '🐙'),
    s("cat", &["kitten", "kitty"], '🐈'),
    s("dog", &["puppy", "hound"], '🦮'),
    s("rabbit", &["bunny", "hare"], '🐇'),
    s("camel", &["bactrian camel"], '🐫'),
    s("dromedary", &["arabian camel"], '🐪'),
    s("horse", &["pony", "stallion"], '🐎'),
    s("tiger", &[], '🐅'),
    s("leopard", &["cheetah", "jaguar", "panther"], '🐆'),
    s("elephant", &[], '🐘'),
    s("bird", &["sparrow"], '🐦'),
    s("eagle", &["hawk", "falcon"], '🦅'),
    s("owl", &[], '🦉'),
    s("duck", &[], '🦆'),
    s("penguin", &[], '🐧'),
    s("butterfly", &["moth"], '🦋'),
    s("turtle", &["tortoise"], '🐢'),
    s("crab", &[], '🦀'),
    s("lobster", &["crayfish"], '🦞'),
    s("cow", &["cattle"], '🐄'),
    s("pig", &["hog", "swine"], '🐖'),
    s("mouse", &[], '🐁'),
    s("giraffe", &[], '🦒'),
    s("tree", &["oak"], '🌳'),
    s("palm tree", &["palm", "coconut tree"], '🌴'),
    s("cactus", &[], '🌵'),
    s("pine tree", &["pine", "fir", "christmas tree", "evergreen"], '🌲'),
    s("mountain", &["hill"], '⛰'),
    s("cup", &["coffee", "tea", "hot drink", "coffee cup"], '☕'),
    s("apple", &[], '🍎'),
    s("pear", &[], '🍐'),
    s("star", &[], '⭐'),
    s("heart", &["love"], '❤'),
    s("moon", &["crescent"], '🌙'),
    s("cloud", &[], '☁'),
    s("umbrella", &["parasol"], '☂'),
    s("house", &["home"], '🏠'),
    s("rocket", &[], '🚀'),
    s("airplane", &["plane", "aeroplane", "jet", "aircraft"], '✈'),
    s("car", &["automobile"], '🚗'),
    s("bicycle", &["bike"], '🚲'),
    s("key", &[], '🔑'),
    s("guitar", &[], '🎸'),
    s("bell", &[], '🔔'),
    s("dinosaur", &["sauropod", "brontosaurus"], '🦕'),
    s("t-rex", &["tyrannosaurus"], '🦖'),
    s("lizard", &["gecko"], '🦎'),
    s("scorpion", &[], '🦂'),
    s("spider", &[], '🕷'),
    s("bat", &[], '🦇'),
    s("rooster", &["chicken", "hen", "cock"], '🐓'),
    s("swan", &[], '🦢'),
    s("flamingo", &[], '🦩'),
    s("parrot", &[], '🦜'),
    s("goat", &[], '🐐'),
    s("deer", &["stag", "reindeer"], '🦌'),
    s("rhinoceros", &["rhino"], '🦏'),
    s("hippopotamus", &["hippo"], '🦛'),
    s("shrimp", &["prawn"], '🦐'),
    s("ant", &[], '🐜'),
    s("mushroom", &[], '🍄'),
    s("banana", &[], '🍌'),
    s("maple leaf", &["leaf"], '🍁'),
    s("tulip", &["flower"], '🌷'),
    s("lightning", &["bolt", "thunder"], '⚡'),
    s("fire", &["flame"], '🔥'),
    s("drop", &["water", "droplet", "tear"], '💧'),
    s("crown", &["king", "queen"], '👑'),
    s("sailboat", &["boat", "yacht"], '⛵'),
    s("anchor", &[], '⚓'),
    s("light bulb", &["bulb", "lamp", "idea"], '💡'),
    s("trophy", &[], '🏆'),
    s("dragon", &[], '🐉'),
    s("skunk", &[], '🦨'),
    s("squirrel", &["chipmunk"], '🐿'),
    s("llama", &["alpaca"], '🦙'),
    s("water buffalo", &["buffalo"], '🐃'),
    s("ox", &["bull"], '🐂'),
    s("beer mug", &["mug", "beer", "tankard"], '🍺'),
    s("soda cup", &["soda", "drink"], '🥤'),
    s("poodle", &[], '🐩'),
    s("bison", &[], '🦬'),
    s("chick", &[], '🐤'),
    s("goose", &[], '🪿'),
    s("carrot", &[], '🥕'),
    s("pepper", &["chili"], '🌶'),
    s("snowman", &[], '⛄'),
    s("balloon", &[], '🎈'),
    s("train", &["locomotive", "steam engine"], '🚂'),
    s("helicopter", &[], '🚁'),
    s("ship", &["ocean liner"], '🚢'),
    s("hammer", &[], '🔨'),
    s("scissors", &[], '✂'),
    s("top hat", &["hat"], '🎩'),
    s("shoe", &["sneaker"], '👟'),
    s("t-shirt", &["shirt"], '👕'),
    s("chair", &[], '🪑'),
    s("hourglass", &[], '⌛'),
    s("castle", &[], '🏰'),
    s("gem", &["diamond", "jewel"], '💎'),
    s("bone", &[], '🦴'),
    s("hand", &[], '🖐'),
    s("wine glass", &["wine"], '🍷'),
    s("rat", &[], '🐀'),
];

static FONT: &[u8] = include_bytes!("../../assets/silhouettes/NotoEmoji-Silhouettes.ttf");

/// Every built-in shape, in a stable order.
pub fn all() -> &'static [Shape] {
    SHAPES
}

fn normalise(name: &str) -> String {
    let spaced: String =
        name.trim().to_lowercase().chars().map(|c| if c == '_' || c == '-' { ' ' } else { c }).collect();
    spaced.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Finds a shape by name, synonym or emoji, ignoring case, `_`/`-` versus
/// spaces, and a plural `s`.
///
/// ```
/// use mst::mask::shapes;
/// assert_eq!(shapes::find("Bunny").unwrap().name, "rabbit");
/// assert_eq!(shapes::find("palm_tree").unwrap().name, "palm tree");
/// let err = shapes::find("sharc").unwrap_err();
/// assert!(err.to_string().starts_with("unknown shape 'sharc'; did you mean: shark"));
/// ```
pub fn find(name: &str) -> Result<&'static Shape, MaskError> {
    let want = normalise(name);
    let matches = |w: &str| {
        SHAPES.iter().find(|s| {
            normalise(s.name) == w || s.synonyms.iter().any(|y| normalise(y) == w) || s.emoji.to_string() == w
        })
    };
    if let Some(s) = matches(&want).or_else(|| want.strip_suffix('s').and_then(matches)) {
        return Ok(s);
    }
    Err(MaskError::UnknownShape { name: name.trim().to_string(), closest: closest(&want) })
}

/// Up to five shape names nearest to `want`: names it contains as a word
/// first, then by Jaro–Winkler similarity of the name or a synonym.
fn closest(want: &str) -> Vec<String> {
    let mut scored: Vec<(f64, &str)> = SHAPES
        .iter()
        .map(|s| {
            let words = std::iter::once(s.name).chain(s.synonyms.iter().copied());
            let best = words
                .map(|w| {
                    let w = normalise(w);
                    if want.split(' ').any(|x| x == w) { 2.0 } else { strsim::jaro_winkler(want, &w) }
                })
                .fold(0.0, f64::max);
            (best, s.name)
        })
        .filter(|(score, _)| *score >= 0.75)
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    scored.into_iter().take(5).map(|(_, n)| n.to_string()).collect()
}

/// A shape's silhouette as a black-on-white PNG (`size` × `size`).
pub fn thumbnail_png(name: &str, size: u32) -> Result<Vec<u8>, MaskError> {
    Ok(Mask::builtin(name, size)?.to_png())
}

/// Draws the shape's glyph filling a `side` × `side` raster (alpha > 127 = object).
pub(crate) fn rasterise(shape: &Shape, side: u32) -> Bitmap {
    let face = ttf_parser::Face::parse(FONT, 0).expect("the silhouette font parses");
    let mut path = PathSink(tiny_skia::PathBuilder::new());
    let glyph = face.glyph_index(shape.emoji).expect("every built-in shape's emoji is in the font");
    face.outline_glyph(glyph, &mut path);
    let path = path.0.finish().expect("every built-in shape's glyph has an outline");
    let b = path.bounds();
    let scale = side as f32 * 0.9 / b.width().max(b.height());
    let ts = tiny_skia::Transform::from_translate(-b.left() - b.width() * 0.5, -b.top() - b.height() * 0.5)
        .post_scale(scale, scale)
        .post_translate(side as f32 * 0.5, side as f32 * 0.5);
    let mut pm = tiny_skia::Pixmap::new(side, side).expect("non-zero raster");
    let mut paint = tiny_skia::Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    pm.fill_path(&path, &paint, tiny_skia::FillRule::Winding, ts, None);
    Bitmap { w: side, h: side, data: pm.pixels().iter().map(|p| (p.alpha() > 127) as u8).collect() }
}

/// Turns ttf-parser's outline callbacks into a tiny-skia path, y flipped.
struct PathSink(tiny_skia::PathBuilder);

impl ttf_parser::OutlineBuilder for PathSink {
    fn move_to(&mut self, x: f32, y: f32) {
        self.0.move_to(x, -y);
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.0.line_to(x, -y);
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        self.0.quad_to(x1, -y1, x, -y);
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        self.0.cubic_to(x1, -y1, x2, -y2, x, -y);
    }
    fn close(&mut self) {
        self.0.close();
    }
}
