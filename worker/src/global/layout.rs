//! The initial layout: glyphs in reading order along the mask's principal
//! direction, uniformly scaled so the row spans the object without collisions,
//! each nudged across the row to the middle of the object's local cross-section.

use crate::geom::{Outline, Rect, Vec2};
use crate::mask::Mask;

/// Gap between neighbouring glyphs, in em.
const GAP_EM: f32 = 0.06;
/// Share of the object's length the row spans.
const SPAN: f32 = 0.9;

/// The row the word is laid along: its reading direction and the object's
/// extents along it and across it (relative to the object's centre).
#[derive(Clone, Copy, Debug)]
pub struct Row {
    pub dir: Vec2,
    pub along: (f32, f32),
    pub across: (f32, f32),
}

/// The row for a word: the mask's principal axis, unless that axis is
/// steep while a horizontal row would be nearly as long (a camel's neck
/// tilts its axis, yet its body reads left to right). Rows read left to
/// right (right to left for RTL scripts), top to bottom when upright.
pub fn reading_row(mask: &Mask, rtl: bool) -> Row {
    let pca = mask.frame.direction;
    let horizontal = Vec2::X;
    let steep = pca.x.abs() < (20f32).to_radians().cos();
    let d = if steep && extents(mask, horizontal).0 >= 0.8 * extents(mask, pca).0 { horizontal } else { pca };
    let d = if d.y.abs() > 1.5 * d.x.abs() {
        if d.y < 0.0 { -d } else { d }
    } else {
        let d = if d.x < 0.0 { -d } else { d };
        if rtl { -d } else { d }
    };
    let (_, along, across) = extents(mask, d);
    Row { dir: d, along, across }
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

/// Places `glyphs` (em units) into the canvas. The row spans the object's
/// length; each glyph is then stretched across the row towards the object's
/// local thickness in its own cell (anisotropy bounded by [`MAX_STRETCH`]),
/// so the start already follows the silhouette without any collision.
/// `jitter` (per glyph, in [-1, 1]²) and `scale_jitter` vary it per candidate.
pub fn initial_layout(glyphs: &[&Outline], mask: &Mask, row: &Row, jitter: &[[f32; 2]], scale_jitter: f32) -> Vec<Outline> {
    let n = glyphs.len();
    let dir = row.dir;
    let normal = Vec2::new(-dir.y, dir.x);
    let boxes: Vec<Rect> = glyphs.iter().map(|g| g.bbox()).collect();
    let along = |r: &Rect| dir.x.abs() * r.size().x + dir.y.abs() * r.size().y;
    let across = |r: &Rect| normal.x.abs() * r.size().x + normal.y.abs() * r.size().y;
    let length_em: f32 = boxes.iter().map(along).sum::<f32>() + GAP_EM * (n.saturating_sub(1)) as f32;
    let (lo, hi) = row.along;
    let (clo, chi) = row.across;
    let tallest = boxes.iter().map(across).fold(0.0, f32::max);
    let scale = (SPAN * (hi - lo) / length_em.max(1e-3)).min(0.95 * (chi - clo) / tallest.max(1e-3)) * (1.0 + 0.08 * scale_jitter);
    let centre = mask.frame.centre;
    let mut pos = 0.5 * (lo + hi) - 0.5 * length_em * scale;
    let mut out = Vec::with_capacity(n);
    for (i, (g, b)) in glyphs.iter().zip(&boxes).enumerate() {
        let half = 0.5 * along(b) * scale;
        let (cell_lo, cell_hi) = (pos, pos + 2.0 * half);
        pos += 2.0 * half + GAP_EM * scale;
        // The object's thickness and middle across the row, over this cell.
        let runs: Vec<(f32, f32)> =
            (0..5).map(|k| cell_lo + (cell_hi - cell_lo) * (0.1 + 0.2 * k as f32)).map(|s| longest_run(mask, centre + dir * s, normal)).collect();
        let mut widths: Vec<f32> = runs.iter().map(|r| r.1 - r.0).collect();
        widths.sort_by(f32::total_cmp);
        let thickness = widths[widths.len() / 2];
        let middle = runs.iter().filter(|r| r.1 > r.0).map(|r| 0.5 * (r.0 + r.1)).sum::<f32>() / runs.iter().filter(|r| r.1 > r.0).count().max(1) as f32;
        let height = across(b) * scale;
        let stretch = if height > 0.0 { (0.85 * thickness / height).clamp(1.0 / MAX_STRETCH, MAX_STRETCH) } else { 1.0 };
        let [ja, jc] = jitter.get(i).copied().unwrap_or([0.0, 0.0]);
        let at = centre + dir * (0.5 * (cell_lo + cell_hi) + ja * 0.2 * half) + normal * (middle + jc * 0.1 * height * stretch);
        let c = b.center();
        out.push(g.map(|p| {
            let q = p - c;
            at + dir * (q.dot(dir) * scale) + normal * (q.dot(normal) * scale * stretch)
        }));
    }
    out
}

/// Bound on how much the initial layout stretches a glyph across the row.
pub const MAX_STRETCH: f32 = 2.0;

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
        let inside = k <= steps && q.x >= 0.0 && q.y >= 0.0 && q.x < size && q.y < size && mask.get(q.x as u32, q.y as u32);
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
