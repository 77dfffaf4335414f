//! The initial layout: glyphs in reading order along the mask's principal
//! direction, uniformly scaled so the row spans the object without collisions,
//! each nudged across the row to the middle of the object's local cross-section.

use crate::geom::{Outline, Rect, Vec2};
use crate::mask::Mask;

/// Gap between neighbouring glyphs, in em.
const GAP_EM: f32 = 0.06;
/// Share of the object's length the row spans.
const SPAN: f32 = 0.9;

/// The reading direction for a row along the mask's principal axis: left to
/// right (right to left for RTL scripts), top to bottom for upright objects.
pub fn reading_direction(mask: &Mask, rtl: bool) -> Vec2 {
    let d = mask.frame.direction;
    if d.y.abs() > 1.5 * d.x.abs() {
        return if d.y < 0.0 { -d } else { d };
    }
    let d = if d.x < 0.0 { -d } else { d };
    if rtl { -d } else { d }
}

/// Places `glyphs` (em units) into the canvas; `jitter` in [-1, 1]³ per glyph
/// (along, across, unused) and `scale_jitter` vary the layout per candidate.
pub fn initial_layout(glyphs: &[&Outline], mask: &Mask, dir: Vec2, jitter: &[[f32; 2]], scale_jitter: f32) -> Vec<Outline> {
    let n = glyphs.len();
    let normal = Vec2::new(-dir.y, dir.x);
    let boxes: Vec<Rect> = glyphs.iter().map(|g| g.bbox()).collect();
    let along = |r: &Rect| dir.x.abs() * r.size().x + dir.y.abs() * r.size().y;
    let across = |r: &Rect| normal.x.abs() * r.size().x + normal.y.abs() * r.size().y;
    let length_em: f32 = boxes.iter().map(along).sum::<f32>() + GAP_EM * (n.saturating_sub(1)) as f32;
    let (lo, hi) = mask.frame.along;
    let (clo, chi) = mask.frame.across;
    let mut scale = SPAN * (hi - lo) / length_em.max(1e-3);
    let tallest = boxes.iter().map(across).fold(0.0, f32::max);
    scale = scale.min(0.95 * (chi - clo) / tallest.max(1e-3)) * (1.0 + 0.08 * scale_jitter);
    let centre = mask.frame.centre;
    let mid = 0.5 * (lo + hi);
    let mut pos = mid - 0.5 * length_em * scale;
    let mut out = Vec::with_capacity(n);
    for (i, (g, b)) in glyphs.iter().zip(&boxes).enumerate() {
        let half = 0.5 * along(b) * scale;
        let s = pos + half;
        pos += 2.0 * half + GAP_EM * scale;
        let [ja, jc] = jitter.get(i).copied().unwrap_or([0.0, 0.0]);
        let on_axis = centre + dir * s;
        let cross = cross_section_middle(mask, on_axis, normal);
        let at = on_axis + normal * cross + dir * (ja * 0.25 * half) + normal * (jc * 0.15 * across(b) * scale);
        let c = b.center();
        out.push(g.map(|p| at + (p - c) * scale));
    }
    out
}

/// Offset along `normal` from `p` to the middle of the longest run of object
/// pixels on the line through `p` (0 when the line misses the object).
fn cross_section_middle(mask: &Mask, p: Vec2, normal: Vec2) -> f32 {
    let size = mask.size as f32;
    let mut best = (0.0f32, 0.0f32);
    let mut run: Option<f32> = None;
    let steps = (2.0 * size) as i32;
    for k in -steps..=steps {
        let t = k as f32 * 0.5;
        let q = p + normal * t;
        let inside = q.x >= 0.0 && q.y >= 0.0 && q.x < size && q.y < size && mask.get(q.x as u32, q.y as u32);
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
    if best.1 > best.0 { 0.5 * (best.0 + best.1) } else { 0.0 }
}
