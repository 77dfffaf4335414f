//! The initial layout: glyphs in reading order along the mask's principal
//! direction, uniformly scaled so the row spans the object without collisions,
//! each nudged across the row to the middle of the object's local cross-section.

use crate::geom::{Outline, Rect, Vec2};
use crate::mask::Mask;
use crate::text::Script;

/// How the initial layout fills the row.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct LayoutSettings {
    /// Gap between neighbouring glyphs, in em.
    pub gap_em: f32,
    /// Share of the object's length the row spans.
    pub span: f32,
    /// Bound on how much a glyph is stretched across the row.
    pub max_stretch: f32,
    /// Per-candidate jitter: of a glyph's position along the row (share of
    /// its half-length), across it (share of its height), and of the scale.
    pub jitter_along: f32,
    pub jitter_across: f32,
    pub jitter_scale: f32,
    /// How much better (initial hull IoU) a top-to-bottom column must fit
    /// than a row; None takes the per-script default (see
    /// [`column_margin`]).
    pub column_margin: Option<f32>,
    /// How much better (initial hull IoU) the word broken over lines must
    /// fit than on one row or column; None takes
    /// [`super::lines::LINES_MARGIN`]. Above 1: never broken.
    pub lines_margin: Option<f32>,
    /// The fewest glyphs a line of a broken word holds; None takes the
    /// script's ([`super::lines::min_per_line`]), and a script without one
    /// (Arabic) is then never broken. Set, it applies to every script.
    pub min_per_line: Option<usize>,
    /// Each glyph is stretched across the row by the factor that would bring
    /// the word's tallest glyph to the object's thickness at that glyph, and
    /// set off the middle as it is off the word's middle in the font: a
    /// lowercase o stays shorter than its l and on its baseline. Off, each
    /// glyph is stretched to the thickness itself (an l in a column swells
    /// into a block as wide as the o). `None` takes the script's
    /// ([`relative_stretch_for`]).
    pub relative_stretch: Option<bool>,
}

impl Default for LayoutSettings {
    fn default() -> Self {
        LayoutSettings {
            gap_em: 0.02,
            span: 1.0,
            max_stretch: 2.0,
            jitter_along: 0.5,
            jitter_across: 0.3,
            jitter_scale: 0.15,
            column_margin: None,
            lines_margin: None,
            min_per_line: None,
            relative_stretch: None,
        }
    }
}

/// Whether a `script` word starts with the relative stretch
/// ([`LayoutSettings::relative_stretch`]): yes where letters of different
/// heights share a baseline (Latin, and the scripts without defaults of
/// their own, Cyrillic and Greek among them); no for Chinese, Japanese and
/// Korean, whose glyphs each fill an em square that the stretch to the
/// object evens out (relative to the tallest, う of うさぎ and 고 of 고양이
/// started small, and the quick CI eval's hull fell 0.690 → 0.641, うさぎ
/// read さぎ). Arabic is typeset as a whole either way.
pub fn relative_stretch_for(script: Script) -> bool {
    matches!(script, Script::Latin | Script::Other)
}

/// The row the word is laid along: its reading direction and the object's
/// extents along it and across it (relative to the object's centre).
#[derive(Clone, Copy, Debug)]
pub struct Row {
    pub dir: Vec2,
    pub along: (f32, f32),
    pub across: (f32, f32),
}

impl Row {
    /// Whether the row runs top to bottom.
    pub fn is_column(&self) -> bool {
        self.dir.y.abs() > 1.5 * self.dir.x.abs()
    }
}

/// The most a right-to-left row may tilt from the horizontal: Arabic is read
/// along a horizontal line, never down a column, and its glyphs turn with
/// the row.
pub(crate) const RTL_MAX_TILT_DEG: f32 = 20.0;

/// The rows a word may follow: the mask's principal axis, the horizontal
/// and the vertical (a camel's neck tilts its axis, yet its body reads left
/// to right). Each reads left to right (right to left for RTL scripts), or
/// top to bottom when upright. RTL words only get rows within
/// [`RTL_MAX_TILT_DEG`] of the horizontal. [`super::Problem`] keeps the one
/// whose initial layout fits the object best.
pub fn candidate_rows(mask: &Mask, rtl: bool) -> Vec<Row> {
    let orient = |d: Vec2| {
        if d.y.abs() > 1.5 * d.x.abs() {
            if d.y < 0.0 { -d } else { d }
        } else {
            let d = if d.x < 0.0 { -d } else { d };
            if rtl { -d } else { d }
        }
    };
    let mut rows: Vec<Row> = Vec::new();
    for d in [mask.frame.direction, Vec2::X, Vec2::Y] {
        let d = orient(d);
        if rtl && d.y.abs() > d.length() * RTL_MAX_TILT_DEG.to_radians().sin() {
            continue;
        }
        if rows.iter().any(|r| r.dir.dot(d) > (10f32).to_radians().cos()) {
            continue;
        }
        let (_, along, across) = extents(mask, d);
        rows.push(Row { dir: d, along, across });
    }
    rows
}

/// The horizontal row across `mask`, read left to right (right to left for
/// RTL scripts): a line of a word broken over lines.
pub fn horizontal_row(mask: &Mask, rtl: bool) -> Row {
    let dir = if rtl { -Vec2::X } else { Vec2::X };
    let (_, along, across) = extents(mask, dir);
    Row { dir, along, across }
}

/// Length of the object along `d`, and its extents along and across `d`.
fn extents(mask: &Mask, d: Vec2) -> (f32, (f32, f32), (f32, f32)) {
    let n = Vec2::new(-d.y, d.x);
    let c = mask.frame.centre;
    let (mut a, mut b) = ((f32::INFINITY, f32::NEG_INFINITY), (f32::INFINITY, f32::NEG_INFINITY));
    for y in 0..mask.size {
        for x in 0..mask.size {
            if mask.get(x, y) {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) - c;
                let (u, v) = (p.dot(d), p.dot(n));
                a = (a.0.min(u), a.1.max(u));
                b = (b.0.min(v), b.1.max(v));
            }
        }
    }
    if a.0 > a.1 {
        return (0.0, (0.0, 0.0), (0.0, 0.0));
    }
    (a.1 - a.0, a, b)
}

/// The space kept between two words of a text laid along a row, in em (a
/// font's word space is about a quarter of an em).
pub const WORD_SPACE_EM: f32 = 0.25;

/// How one candidate's start differs from the plain layout: per glyph, in
/// [-1, 1]², along the row and across it; and the word's scale, in [-1, 1].
#[derive(Clone, Copy, Debug)]
pub struct Jitter<'a> {
    pub glyphs: &'a [[f32; 2]],
    pub scale: f32,
}

/// Where [`placements`] puts one glyph: its em box centre `from` goes to
/// `to`, scaled by `scale` along the row and `scale · stretch` across it.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    pub from: Vec2,
    pub to: Vec2,
    pub dir: Vec2,
    pub scale: f32,
    pub stretch: f32,
}

impl Placement {
    pub fn point(&self, p: Vec2) -> Vec2 {
        let normal = Vec2::new(-self.dir.y, self.dir.x);
        let q = p - self.from;
        self.to + self.dir * (q.dot(self.dir) * self.scale) + normal * (q.dot(normal) * self.scale * self.stretch)
    }

    pub fn outline(&self, o: &Outline) -> Outline {
        o.map(|p| self.point(p))
    }

    /// The font point that [`Placement::point`] maps to `p`.
    pub fn inverse_point(&self, p: Vec2) -> Vec2 {
        let normal = Vec2::new(-self.dir.y, self.dir.x);
        let q = p - self.to;
        self.from + self.dir * (q.dot(self.dir) / self.scale) + normal * (q.dot(normal) / (self.scale * self.stretch))
    }
}

/// Where `glyphs` (em units) go in the canvas, one [`Placement`] each. The row spans the object's
/// length; each glyph is then stretched across the row towards the object's
/// local thickness in its own cell (anisotropy bounded by [`LayoutSettings::max_stretch`]),
/// so the start already follows the silhouette without any collision.
/// `jitter` varies it per candidate. A glyph that begins a new word of the
/// text (`word_starts`) keeps a word space ([`WORD_SPACE_EM`]) before it.
///
/// `ls.relative_stretch` is taken as given (`None`: each glyph by its own
/// extent); the start resolves the script's default first.
///
/// With `typeset` (cursive right-to-left scripts) the glyphs keep the places
/// the shaper gave them, along the row and across it (a common baseline, the
/// spacing as typeset), and the word is stretched across the row as a whole
/// towards the object's thickness: a joined run's neighbours sit where the
/// script puts them, not box to box nor each centred on its own cell.
pub fn placements(
    glyphs: &[&Outline],
    word_starts: &[bool],
    mask: &Mask,
    row: &Row,
    ls: &LayoutSettings,
    jitter: Jitter,
    typeset: bool,
) -> Vec<Placement> {
    let Jitter { glyphs: jitter, scale: scale_jitter } = jitter;
    let space = |i: usize| if i > 0 && word_starts.get(i).copied().unwrap_or(false) { WORD_SPACE_EM } else { 0.0 };
    let n = glyphs.len();
    let dir = row.dir;
    let normal = Vec2::new(-dir.y, dir.x);
    let boxes: Vec<Rect> = glyphs.iter().map(|g| g.bbox()).collect();
    let along = |r: &Rect| dir.x.abs() * r.size().x + dir.y.abs() * r.size().y;
    let across = |r: &Rect| normal.x.abs() * r.size().x + normal.y.abs() * r.size().y;
    // As typeset: the word's box, and each glyph's start along the row from its start.
    let word_box = boxes.iter().fold(Rect::EMPTY, |a, b| a.union(*b));
    let project = |r: &Rect, d: Vec2| {
        let corners = [r.min, Vec2::new(r.max.x, r.min.y), r.max, Vec2::new(r.min.x, r.max.y)];
        corners.iter().map(|p| p.dot(d)).fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), t| (a.min(t), b.max(t)))
    };
    let word_along = project(&word_box, dir);
    let word_across = project(&word_box, normal);
    let length_em = if typeset {
        word_along.1 - word_along.0
    } else {
        boxes.iter().map(along).sum::<f32>() + ls.gap_em * (n.saturating_sub(1)) as f32 + (0..n).map(space).sum::<f32>()
    };
    let (lo, hi) = row.along;
    let (clo, chi) = row.across;
    let tallest = if typeset { word_across.1 - word_across.0 } else { boxes.iter().map(across).fold(0.0, f32::max) };
    let scale = (ls.span * (hi - lo) / length_em.max(1e-3)).min(0.95 * (chi - clo) / tallest.max(1e-3))
        * (1.0 + ls.jitter_scale * scale_jitter);
    let centre = mask.frame.centre;
    let start = 0.5 * (lo + hi) - 0.5 * length_em * scale;
    let mut pos = start;
    // Each glyph's cell along the row and its half-length.
    let cells: Vec<(f32, f32, f32)> = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| {
            if typeset {
                let (a, z) = project(b, dir);
                let cell = (start + (a - word_along.0) * scale, start + (z - word_along.0) * scale);
                (cell.0, cell.1, 0.5 * (cell.1 - cell.0))
            } else {
                pos += space(i) * scale;
                let half = 0.5 * along(b) * scale;
                let cell = (pos, pos + 2.0 * half, half);
                pos += 2.0 * half + ls.gap_em * scale;
                cell
            }
        })
        .collect();
    // The object's extent across the row over each cell: (thickness, middle).
    let section = |cells: &[(f32, f32, f32)]| -> (f32, f32) {
        let runs: Vec<(f32, f32)> = cells
            .iter()
            .flat_map(|&(cell_lo, cell_hi, _)| {
                (0..5).map(move |k| cell_lo + (cell_hi - cell_lo) * (0.1 + 0.2 * k as f32))
            })
            .map(|s| longest_run(mask, centre + dir * s, normal))
            .collect();
        let mut widths: Vec<f32> = runs.iter().map(|r| r.1 - r.0).collect();
        widths.sort_by(f32::total_cmp);
        let thickness = widths[widths.len() / 2];
        let middle = runs.iter().filter(|r| r.1 > r.0).map(|r| 0.5 * (r.0 + r.1)).sum::<f32>()
            / runs.iter().filter(|r| r.1 > r.0).count().max(1) as f32;
        (thickness, middle)
    };
    let stretch_for = |thickness: f32, height: f32| {
        if height > 0.0 { (0.85 * thickness / height).clamp(1.0 / ls.max_stretch, ls.max_stretch) } else { 1.0 }
    };
    // Typeset: one section, one stretch for the whole word.
    let word_section = if typeset { section(&cells) } else { (0.0, 0.0) };
    let word_stretch = stretch_for(word_section.0, tallest * scale);
    let word_mid = 0.5 * (word_across.0 + word_across.1);
    let word_mid_y = 0.5 * (word_box.min.y + word_box.max.y);
    let mut out = Vec::with_capacity(n);
    for (i, b) in boxes.iter().enumerate() {
        let (cell_lo, cell_hi, half) = cells[i];
        let height = across(b) * scale;
        let c = b.center();
        let (stretch, middle) = if typeset {
            (word_stretch, word_section.1 + (c.dot(normal) - word_mid) * scale * word_stretch)
        } else {
            let (thickness, middle) = section(&cells[i..i + 1]);
            if ls.relative_stretch == Some(true) {
                let stretch = stretch_for(thickness, tallest * scale);
                // Along a row, off the middle as the font sets it off the
                // word's middle line; down a column, each centred.
                let off = if row.is_column() { 0.0 } else { (c.y - word_mid_y) * normal.y };
                (stretch, middle + off * scale * stretch)
            } else {
                (stretch_for(thickness, height), middle)
            }
        };
        let [ja, jc] = jitter.get(i).copied().unwrap_or([0.0, 0.0]);
        let at = centre
            + dir * (0.5 * (cell_lo + cell_hi) + ja * ls.jitter_along * half)
            + normal * (middle + jc * ls.jitter_across * height * stretch);
        out.push(Placement { from: c, to: at, dir, scale, stretch });
    }
    out
}

/// The longest run of object pixels on the line `p + t·normal`, as `(t0, t1)`
/// (empty when the line misses the object).
fn longest_run(mask: &Mask, p: Vec2, normal: Vec2) -> (f32, f32) {
    let size = mask.size as f32;
    let mut best = (0.0f32, 0.0f32);
    let mut run: Option<f32> = None;
    let steps = (2.0 * size) as i32;
    for k in -steps..=steps + 1 {
        let t = k as f32 * 0.5;
        let q = p + normal * t;
        let inside =
            k <= steps && q.x >= 0.0 && q.y >= 0.0 && q.x < size && q.y < size && mask.get(q.x as u32, q.y as u32);
        match (inside, run) {
            (true, None) => run = Some(t),
            (false, Some(start)) => {
                if t - start > best.1 - best.0 {
                    best = (start, t);
                }
                run = None;
            }
            _ => {}
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_point_undoes_a_placement() {
        let m = Placement {
            from: Vec2::new(0.3, -0.4),
            to: Vec2::new(120.0, 80.0),
            dir: Vec2::new(0.8, 0.6),
            scale: 37.0,
            stretch: 1.6,
        };
        for p in [Vec2::ZERO, Vec2::new(0.7, 0.2), Vec2::new(-0.5, 1.1)] {
            assert!(m.inverse_point(m.point(p)).distance(p) < 1e-5);
        }
    }

    /// A filled `w`×`h` rectangle in the middle of a 256² canvas.
    fn rectangle(w: f32, h: f32) -> Mask {
        crate::testing::mask_where(256, 256, 256, |x, y| {
            (x as f32 - 128.0).abs() < w / 2.0 && (y as f32 - 128.0).abs() < h / 2.0
        })
    }

    /// The placed boxes of `word` along `mask`'s horizontal row, or down its column.
    fn placed(word: &str, mask: &Mask, column: bool, ls: &LayoutSettings) -> Vec<Rect> {
        use crate::text::{FontRequest, shape_word};
        let w = shape_word(word, None, &FontRequest::Default).unwrap();
        let em: Vec<&Outline> = w.glyphs.iter().map(|g| &g.outline).collect();
        let row = if column {
            candidate_rows(mask, false).into_iter().find(Row::is_column).expect("a column")
        } else {
            horizontal_row(mask, false)
        };
        let still = vec![[0.0, 0.0]; em.len()];
        let maps = placements(&em, &w.word_starts(), mask, &row, ls, Jitter { glyphs: &still, scale: 0.0 }, false);
        maps.iter().zip(&em).map(|(m, g)| m.outline(g).bbox()).collect()
    }

    /// Lowercase keeps its proportions: along a band o and w stay shorter
    /// than the l and on its baseline; down a tall one the l stays as thin
    /// against the o as the font draws it (each stretched to the object's
    /// thickness, the l doubled its width, and the fill swelled it on).
    #[test]
    fn stretched_glyphs_keep_their_relative_sizes() {
        let ls = LayoutSettings { relative_stretch: Some(true), ..LayoutSettings::default() };
        let (band, tower) = (rectangle(220.0, 90.0), rectangle(90.0, 220.0));
        let b = placed("owl", &band, false, &ls);
        let (o, l) = (b[0], b[2]);
        assert!(o.size().y < 0.85 * l.size().y, "o {:.1} px tall, l {:.1}", o.size().y, l.size().y);
        assert!((o.max.y - l.max.y).abs() < 0.1 * l.size().y, "baselines {:.1} / {:.1}", o.max.y, l.max.y);
        let b = placed("owl", &tower, true, &ls);
        let (o, l) = (b[0].size().x, b[2].size().x);
        assert!(l < 0.45 * o, "l {l:.1} px wide, o {o:.1}");
        let each = LayoutSettings { relative_stretch: Some(false), ..ls };
        let b = placed("owl", &tower, true, &each);
        let (o_each, l_each) = (b[0].size().x, b[2].size().x);
        assert!(l_each / o_each > 1.2 * l / o, "each to the object: l {l_each:.1} px wide, o {o_each:.1}");
    }
}
