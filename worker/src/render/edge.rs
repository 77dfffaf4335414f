//! Backward rendering by edge sampling (Reynolds transport):
//! `∂L/∂θ = ∮ g(p) (∂p/∂θ · n) ds`, with `g = ∂L/∂x` at the pixel containing
//! the boundary point `p`. For a cubic, `∂p/∂P_k = B_k(t)`, so each sample
//! adds `g · B_k(t) · n ds` to control point `k`.

use crate::geom::{Cubic, Outline, Vec2};

/// Gradient with respect to the four control points of one segment.
pub type SegmentGrad = [Vec2; 4];

/// Adds `∮ g (∂p/∂P · n) ds` for every control point of `outline` into
/// `grad` (one entry per segment, contours in order), sampling the boundary
/// about every `spacing` pixels. `field` gives `g` at a pixel `(x, y)`.
///
/// The outward normal is `(p'.y, −p'.x)`: outlines keep outer contours at
/// positive area (see [`Cubic::area_term`]), holes negative.
pub fn edge_gradient(
    outline: &Outline,
    spacing: f32,
    grad: &mut [SegmentGrad],
    mut field: impl FnMut(u32, u32) -> f32,
) {
    let mut idx = 0;
    for contour in &outline.contours {
        for seg in &contour.segments {
            let g = &mut grad[idx];
            idx += 1;
            sample_segment(seg, spacing, g, &mut field);
        }
    }
}

#[inline]
fn sample_segment(seg: &Cubic, spacing: f32, g: &mut SegmentGrad, field: &mut impl FnMut(u32, u32) -> f32) {
    let m = ((seg.hull_length() / spacing).ceil() as usize).clamp(1, 256);
    let dt = 1.0 / m as f32;
    for j in 0..m {
        let t = (j as f32 + 0.5) * dt;
        let p = seg.eval(t);
        // Off-canvas points map to u32::MAX, which callers treat as outside.
        let px = |v: f32| if v < 0.0 { u32::MAX } else { v as u32 };
        let w = field(px(p.x), px(p.y));
        if w == 0.0 {
            continue;
        }
        let d = seg.deriv(t);
        let n = Vec2::new(d.y, -d.x) * (w * dt);
        let b = Cubic::basis(t);
        for k in 0..4 {
            g[k] += n * b[k];
        }
    }
}
