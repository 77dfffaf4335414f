//! Rendering: anti-aliased coverage forward ([`Raster`]), edge-sampled
//! gradients backward ([`edge_gradient`]), on the CPU (tiny-skia) or on a
//! GPU ([`gpu`], wgpu) behind one [`Renderer`], chosen by [`Backend`].
//!
//! Each glyph is rasterised on its own layer so that losses can see glyphs
//! apart (overlap) and together (the union `X = 1 − Π(1 − xᵢ)`). The union's
//! derivative `∂X/∂xᵢ = Π_{k≠i}(1 − x_k)` vanishes where another glyph
//! already covers a pixel, which is exactly the "real edges of the union"
//! rule of edge sampling.

mod backend;
mod edge;
mod field;
pub mod gpu;
mod raster;
mod renderer;

pub use backend::Backend;
pub use edge::{SegmentGrad, edge_gradient};
pub use field::{PairTerm, UnionField, backward_cpu};
pub use raster::{PixelBox, Raster};
pub use renderer::Renderer;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Contour, Cubic, Outline, Vec2};
    use crate::loss::fd::{self, fold, params, with_params};

    /// A blob of four cubics around `c` (the GPU tests draw it too).
    pub(crate) fn blob(c: Vec2, r: f32) -> Outline {
        let k = 0.5523 * r;
        let p = |x: f32, y: f32| c + Vec2::new(x, y);
        let segs = vec![
            Cubic([p(r, 0.0), p(r, k), p(k * 0.6, r), p(0.0, r * 1.1)]),
            Cubic([p(0.0, r * 1.1), p(-k, r), p(-r, k), p(-r * 0.9, 0.0)]),
            Cubic([p(-r * 0.9, 0.0), p(-r, -k), p(-k, -r), p(0.0, -r)]),
            Cubic([p(0.0, -r), p(k, -r), p(r, -k * 0.8), p(r, 0.0)]),
        ];
        let o = Outline { contours: vec![Contour { segments: segs }] };
        assert!(o.area() > 0.0, "outer contours are positive");
        o
    }

    fn weight(x: u32, y: u32) -> f32 {
        let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
        2.0 + (x / 9.0).sin() + 0.5 * (y / 7.0).cos()
    }

    /// `Σ w·X` on the 64-pixel canvas, with coverage measured on a canvas
    /// `ss` times finer (ss = 1: the renderer as the engine uses it).
    fn loss(raster: &mut Raster, outlines: &[Outline], ss: u32) -> f64 {
        let scaled: Vec<Outline> = outlines.iter().map(|o| o.map(|p| p * ss as f32)).collect();
        raster.draw(&scaled);
        let size = raster.size();
        let x = raster.coverage();
        let k = 1.0 / (ss * ss) as f64;
        (0..size * size).map(|i| k * weight(i % size / ss, i / size / ss) as f64 * x[i as usize] as f64).sum()
    }

    fn check(outlines: Vec<Outline>) {
        let size = 64;
        let mut raster = Raster::new(size, outlines.len());
        raster.draw(&outlines);
        let mut analytic = Vec::new();
        for (i, o) in outlines.iter().enumerate() {
            let mut g = vec![[Vec2::ZERO; 4]; o.segment_count()];
            edge_gradient(o, 0.25, &mut g, |x, y| {
                if x >= size || y >= size { 0.0 } else { weight(x, y) * raster.exposure(i, x, y) }
            });
            analytic.extend(fold(o, &g));
        }
        let x0 = params(&outlines);
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let rel = |numeric: &[f64]| {
            let diff: Vec<f64> = analytic.iter().zip(numeric).map(|(a, b)| a - b).collect();
            norm(&diff) / norm(numeric)
        };
        // Against exact-area coverage (4×4 supersampled): the math itself.
        let mut fine = Raster::new(size * 4, outlines.len());
        let exact = fd::gradient(&x0, 2.0, |x| loss(&mut fine, &with_params(&outlines, x), 4));
        let e = rel(&exact);
        assert!(e < 1e-2, "relative error against exact coverage {e:.3e}");
        let floor = 0.1 * norm(&exact) / (exact.len() as f64).sqrt();
        fd::assert_close(&analytic, &exact, 5e-2, floor.max(1.0));
        // Against the engine's own renderer at 64×64 (its quantised
        // anti-aliasing makes finite differences noisier).
        let coarse = fd::gradient(&x0, 2.0, |x| loss(&mut raster, &with_params(&outlines, x), 1));
        let e = rel(&coarse);
        assert!(e < 4e-2, "relative error against the 64-pixel renderer {e:.3e}");
    }

    #[test]
    fn edge_sampled_gradient_matches_finite_differences() {
        check(vec![blob(Vec2::new(30.0, 31.0), 14.0)]);
    }

    #[test]
    fn overlapping_glyphs_only_count_the_union_boundary() {
        check(vec![blob(Vec2::new(26.0, 30.0), 12.0), blob(Vec2::new(38.0, 33.0), 11.0)]);
    }
}
