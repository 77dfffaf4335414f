//! The wgpu backend against the CPU one, on whatever adapter there is
//! (lavapipe in CI): coverage, union, gradients, batching, device loss.

use super::*;
use crate::geom::{Contour, Cubic, Outline, Vec2};
use crate::loss::fd;
use crate::render::tests::blob;
use crate::render::{PairTerm, Raster, Renderer, SegmentGrad, UnionField, backward_cpu};
use crate::text::{FontRequest, shape_word};

/// Coverage may differ from tiny-skia's by this much on a pixel (its
/// anti-aliasing is supersampled and quantised; ours is the exact area)…
/// Measured on lavapipe: at most 0.153 (狐狸, 고양이).
const PIXEL_TOLERANCE: f32 = 0.2;
/// …and by this much on average over a glyph's box (measured at most 0.0087).
const MEAN_TOLERANCE: f32 = 0.012;

/// A word's glyphs laid out on a `size`² canvas, one em about a third of it.
fn word(text: &str, size: u32) -> Vec<Outline> {
    let w = shape_word(text, None, &FontRequest::Default).expect("the default fonts shape it");
    let em = size as f32 * 0.18;
    w.glyphs
        .iter()
        .map(|g| g.outline.map(|p| Vec2::new(size as f32 * 0.08 + p.x * em, size as f32 * 0.6 + p.y * em)))
        .collect()
}

fn gpu_raster(gpu: &Arc<Gpu>, outlines: &[Outline], size: u32) -> Raster {
    let mut r = Raster::new(size, outlines.len());
    GpuBatch::new(gpu.clone()).draw(&mut [(outlines, &mut r)]).expect("the GPU draws");
    r
}

fn compare(a: &Raster, b: &Raster) -> (f32, f32) {
    let (mut worst, mut sum, mut n) = (0.0f32, 0.0f32, 0usize);
    for i in 0..a.glyph_count() {
        let (la, ba) = a.layer(i);
        let (lb, bb) = b.layer(i);
        assert_eq!(ba, bb, "glyph {i}'s box");
        for y in ba.y0..ba.y1 {
            for x in ba.x0..ba.x1 {
                let k = (y * a.size() + x) as usize;
                let d = (la[k] as f32 - lb[k] as f32).abs() / 255.0;
                worst = worst.max(d);
                sum += d;
                n += 1;
            }
        }
    }
    (worst, sum / n.max(1) as f32)
}

#[test]
fn coverage_matches_tiny_skia() {
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    for (text, size) in [("SHARK", 256), ("狐狸", 256), ("고양이", 512), ("قطة", 256)] {
        let outlines = word(text, size);
        let mut cpu = Raster::new(size, outlines.len());
        cpu.draw(&outlines);
        let ours = gpu_raster(&gpu, &outlines, size);
        let (worst, mean) = compare(&cpu, &ours);
        eprintln!("{text} at {size}²: worst pixel {worst:.3}, mean {mean:.4}");
        assert!(worst <= PIXEL_TOLERANCE, "{text}: a pixel differs by {worst}");
        assert!(mean <= MEAN_TOLERANCE, "{text}: pixels differ by {mean} on average");
        // The union follows from the layers the same way on both.
        let worst_union = cpu.coverage().iter().zip(ours.coverage()).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst_union <= PIXEL_TOLERANCE, "{text}: union differs by {worst_union}");
        let ink = |r: &Raster| r.coverage().iter().sum::<f32>();
        assert!((ink(&cpu) / ink(&ours) - 1.0).abs() < 0.005, "{text}: total ink {} vs {}", ink(&cpu), ink(&ours));
    }
}

/// A pixel's coverage is its exact area: a square's edge pixels at a
/// quarter, its corner pixel at a sixteenth.
#[test]
fn coverage_is_the_exact_area() {
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    let (a, b) = (10.25, 20.75);
    let line = |p: Vec2, q: Vec2| Cubic([p, p.lerp(q, 1.0 / 3.0), p.lerp(q, 2.0 / 3.0), q]);
    let corners = [Vec2::new(a, a), Vec2::new(b, a), Vec2::new(b, b), Vec2::new(a, b)];
    let square = Outline {
        contours: vec![Contour { segments: (0..4).map(|k| line(corners[k], corners[(k + 1) % 4])).collect() }],
    };
    let r = gpu_raster(&gpu, &[square], 32);
    let at = |x: u32, y: u32| r.glyph_at(0, x, y);
    assert!((at(15, 15) - 1.0).abs() < 1e-6);
    assert!((at(10, 15) - 191.0 / 255.0).abs() < 1e-6, "left edge {}", at(10, 15));
    assert!((at(20, 15) - 191.0 / 255.0).abs() < 1e-6, "right edge {}", at(20, 15));
    assert!((at(10, 10) - 143.0 / 255.0).abs() < 1e-6, "corner {}", at(10, 10));
    assert_eq!(at(9, 15), 0.0);
    assert_eq!(at(21, 15), 0.0);
}

fn weight(x: u32, y: u32) -> f32 {
    let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
    2.0 + (x / 9.0).sin() + 0.5 * (y / 7.0).cos()
}

fn field_for(outlines: &[Outline], size: u32) -> (Vec<f32>, Vec<Vec<PairTerm>>) {
    let pg: Vec<f32> = (0..size * size).map(|i| weight(i % size, i / size) * 1e-3).collect();
    let mut pairs = vec![Vec::new(); outlines.len()];
    if outlines.len() > 1 {
        pairs[0].push(PairTerm { other: 1, c1: 0.02, c0: 0.001 });
        pairs[1].push(PairTerm { other: 0, c1: 0.02, c0: 0.001 });
    }
    (pg, pairs)
}

fn zero_grads(outlines: &[Outline]) -> Vec<Vec<SegmentGrad>> {
    outlines.iter().map(|o| vec![[Vec2::ZERO; 4]; o.segment_count()]).collect()
}

/// Same layers, same field: the GPU's edge sampling is the CPU's.
#[test]
fn gradients_match_the_cpu_backend() {
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    let size = 256;
    let mut outlines = word("BUNNY", size);
    outlines[0] = outlines[0].map(|p| p + Vec2::new(-30.0, 0.0)); // partly off the canvas
    let mut batch = GpuBatch::new(gpu.clone());
    let mut raster = Raster::new(size, outlines.len());
    batch.draw(&mut [(&outlines, &mut raster)]).unwrap();
    let (pg, pairs) = field_for(&outlines, size);
    let field = UnionField { pixel_grad: &pg, outside: 1.5e-4, pairs: &pairs, spacing: 1.0, pair_weight: 1.0 };
    let mut ours = zero_grads(&outlines);
    batch.backward(&mut [(&outlines, &field, &mut ours)]).unwrap();
    let mut theirs = zero_grads(&outlines);
    backward_cpu(&raster, &outlines, &field, &mut theirs);
    let flat = |g: &[Vec<SegmentGrad>]| -> Vec<f64> {
        g.iter().flatten().flat_map(|s| s.iter().flat_map(|p| [p.x as f64, p.y as f64])).collect()
    };
    let (a, b) = (flat(&ours), flat(&theirs));
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
    let rel = norm(&diff) / norm(&b);
    assert!(norm(&b) > 0.0);
    assert!(rel < 1e-4, "GPU and CPU gradients differ by {rel:.2e} (relative)");
}

/// The GPU gradient against central differences of the GPU forward (and of
/// exact coverage): the backward is the derivative of the forward it ships with.
#[test]
fn gpu_gradient_matches_finite_differences() {
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    let size = 64;
    let outlines = vec![blob(Vec2::new(26.0, 30.0), 12.0), blob(Vec2::new(38.0, 33.0), 11.0)];
    let pg: Vec<f32> = (0..size * size).map(|i| weight(i % size, i / size)).collect();
    let field = UnionField { pixel_grad: &pg, outside: 0.0, pairs: &[], spacing: 0.25, pair_weight: 1.0 };
    let mut renderer = Renderer::on(gpu, size, outlines.len());
    assert!(renderer.on_gpu());
    renderer.draw(&outlines);
    let mut g = zero_grads(&outlines);
    renderer.backward(&outlines, &field, &mut g);
    // Parameters: each segment's first three control points (the fourth is the next one's first).
    let params: Vec<f64> = outlines
        .iter()
        .flat_map(|o| {
            o.contours[0].segments.iter().flat_map(|s| s.0[..3].iter().flat_map(|p| [p.x as f64, p.y as f64]))
        })
        .collect();
    let rebuild = |x: &[f64]| -> Vec<Outline> {
        let mut k = 0;
        outlines
            .iter()
            .map(|o| {
                let mut o = o.clone();
                let segs = &mut o.contours[0].segments;
                for s in segs.iter_mut() {
                    for p in &mut s.0[..3] {
                        *p = Vec2::new(x[k] as f32, x[k + 1] as f32);
                        k += 2;
                    }
                }
                let n = segs.len();
                for i in 0..n {
                    segs[i].0[3] = segs[(i + 1) % n].0[0];
                }
                o
            })
            .collect()
    };
    let analytic: Vec<f64> = outlines
        .iter()
        .zip(&g)
        .flat_map(|(o, g)| {
            let n = o.segment_count();
            (0..n).flat_map(move |i| {
                let p0 = g[i][0] + g[(i + n - 1) % n][3];
                [p0, g[i][1], g[i][2]].into_iter().flat_map(|p| [p.x as f64, p.y as f64])
            })
        })
        .collect();
    let loss = |r: &mut Renderer, x: &[f64]| {
        r.draw(&rebuild(x));
        r.raster().coverage().iter().zip(&pg).map(|(c, w)| (*c as f64) * (*w as f64)).sum::<f64>()
    };
    let numeric = fd::gradient(&params, 1.0, |x| loss(&mut renderer, x));
    assert!(renderer.on_gpu(), "{}", renderer.label());
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let diff: Vec<f64> = analytic.iter().zip(&numeric).map(|(a, b)| a - b).collect();
    let rel = norm(&diff) / norm(&numeric);
    assert!(rel < 2e-2, "relative error against the GPU renderer's finite differences {rel:.3e}");
}

/// Three canvases in one submission give what each gives alone.
#[test]
fn batched_canvases_match_single_ones() {
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    let words = [word("CAT", 256), word("鲨鱼", 256), word("SHARK", 256)];
    let mut batch = GpuBatch::new(gpu.clone());
    let mut rasters: Vec<Raster> = words.iter().map(|w| Raster::new(256, w.len())).collect();
    {
        let mut canvases: Vec<Canvas> = words.iter().map(|w| w.as_slice()).zip(rasters.iter_mut()).collect();
        batch.draw(&mut canvases).unwrap();
    }
    let fields: Vec<(Vec<f32>, Vec<Vec<PairTerm>>)> = words.iter().map(|w| field_for(w, 256)).collect();
    let uf: Vec<UnionField> = fields
        .iter()
        .map(|(pg, p)| UnionField { pixel_grad: pg, outside: 0.0, pairs: p, spacing: 1.0, pair_weight: 1.0 })
        .collect();
    let mut grads: Vec<Vec<Vec<SegmentGrad>>> = words.iter().map(|w| zero_grads(w)).collect();
    {
        let mut jobs: Vec<Backward> = words
            .iter()
            .zip(&uf)
            .zip(grads.iter_mut())
            .map(|((w, f), g)| (w.as_slice(), f, g.as_mut_slice()))
            .collect();
        batch.backward(&mut jobs).unwrap();
    }
    for (k, w) in words.iter().enumerate() {
        let alone = gpu_raster(&gpu, w, 256);
        assert_eq!(alone.coverage(), rasters[k].coverage(), "canvas {k}'s union");
        let mut single = GpuBatch::new(gpu.clone());
        let mut r = Raster::new(256, w.len());
        single.draw(&mut [(w, &mut r)]).unwrap();
        let mut g = zero_grads(w);
        single.backward(&mut [(w, &uf[k], &mut g)]).unwrap();
        assert_eq!(g, grads[k], "canvas {k}'s gradient");
    }
}

/// A device lost mid-task: the renderer goes on on the CPU and says so.
#[test]
fn a_lost_device_falls_back_to_the_cpu() {
    let Some(_) = crate::testing::wgpu_device() else { return };
    let gpu = Arc::new(Gpu::open(crate::render::Backend::Wgpu).expect("a second device"));
    let outlines = word("CAT", 256);
    let mut renderer = Renderer::on(gpu.clone(), 256, outlines.len());
    renderer.draw(&outlines);
    assert!(renderer.on_gpu());
    gpu.destroy();
    renderer.draw(&outlines);
    assert!(!renderer.on_gpu());
    assert!(renderer.label().starts_with("cpu (fell back from wgpu"), "{}", renderer.label());
    let mut cpu = Raster::new(256, outlines.len());
    cpu.draw(&outlines);
    assert_eq!(renderer.raster().coverage(), cpu.coverage());
    let (pg, pairs) = field_for(&outlines, 256);
    let field = UnionField { pixel_grad: &pg, outside: 0.0, pairs: &pairs, spacing: 1.0, pair_weight: 1.0 };
    let mut g = zero_grads(&outlines);
    renderer.backward(&outlines, &field, &mut g);
    let mut expected = zero_grads(&outlines);
    backward_cpu(&cpu, &outlines, &field, &mut expected);
    assert_eq!(g, expected);
}

/// `auto` never takes a software adapter; `wgpu` does.
#[test]
fn auto_skips_software_adapters() {
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    match Gpu::shared(crate::render::Backend::Auto) {
        Ok(auto) => assert!(auto.is_hardware(), "{}", auto.label()),
        Err(e) => assert!(!gpu.is_hardware(), "auto found nothing beside {}: {e}", gpu.label()),
    }
    let r = Renderer::new(crate::render::Backend::Auto, 256, 2);
    assert_eq!(r.on_gpu(), gpu.is_hardware() || r.label().starts_with("wgpu"), "{}", r.label());
}

/// One whole global candidate and one refinement of it on each backend:
/// the same result within 0.01 hull IoU (the backends' coverage differs by
/// anti-aliasing, so the paths drift apart a little, no more).
#[test]
fn a_candidate_and_its_refinement_agree_across_backends() {
    use crate::global::{self, GlobalSettings};
    use crate::local::{self, LocalSettings};
    use crate::mask::Mask;
    use crate::render::Backend;
    use std::ops::ControlFlow;
    let Some(_) = crate::testing::wgpu_device() else { return };
    let word = shape_word("CAT", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("cat", 256).unwrap();
    let fine = Mask::builtin("cat", 512).unwrap();
    let go = &mut |_| ControlFlow::Continue(());
    let mut results = Vec::new();
    for backend in [Backend::Cpu, Backend::Wgpu] {
        let g = GlobalSettings { iterations: 120, backend, ..GlobalSettings::default() };
        let c = global::run(&word, &mask, &g, 2, go).unwrap();
        let l = LocalSettings { iterations: 30, check_every: 10, ocr: false, backend, ..LocalSettings::default() };
        let r = local::refine(&word, &fine, &c, &l, 2, go).unwrap();
        let label = r.report.local.as_ref().unwrap().backend.clone();
        assert_eq!(label.starts_with("wgpu"), backend == Backend::Wgpu, "{label}");
        assert_eq!(c.report.backend.starts_with("wgpu"), backend == Backend::Wgpu, "{}", c.report.backend);
        results.push((c.report.hull_iou, crate::metric::hull_iou(&r, &mask)));
    }
    let ((g0, l0), (g1, l1)) = (results[0], results[1]);
    eprintln!("hull IoU global cpu {g0:.4} wgpu {g1:.4}; refined cpu {l0:.4} wgpu {l1:.4}");
    assert!((g0 - g1).abs() < 0.01, "global hull IoU: cpu {g0:.4}, wgpu {g1:.4}");
    assert!((l0 - l1).abs() < 0.01, "refined hull IoU: cpu {l0:.4}, wgpu {l1:.4}");
}

/// A seed reproduces on the same backend: the GPU passes are deterministic
/// (no atomics, a fixed order of sums).
#[test]
fn a_seed_reproduces_on_the_gpu() {
    use crate::global::{self, GlobalSettings};
    use crate::mask::Mask;
    use crate::render::Backend;
    use std::ops::ControlFlow;
    let Some(_) = crate::testing::wgpu_device() else { return };
    let word = shape_word("SHARK", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("shark", 256).unwrap();
    let g = GlobalSettings { iterations: 40, backend: Backend::Wgpu, ..GlobalSettings::default() };
    let a = global::run(&word, &mask, &g, 5, &mut |_| ControlFlow::Continue(())).unwrap();
    let b = global::run(&word, &mask, &g, 5, &mut |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(a.glyphs, b.glyphs);
}

/// Candidates stepped in lockstep, one submission for all of them, end as
/// each does alone on the GPU.
#[test]
fn lockstep_candidates_match_single_runs() {
    use crate::global::{self, GlobalSettings};
    use crate::mask::Mask;
    use crate::render::Backend;
    use std::ops::ControlFlow;
    let Some(gpu) = crate::testing::wgpu_device() else { return };
    let word = shape_word("CAT", None, &FontRequest::Default).unwrap();
    let mask = Mask::builtin("cat", 256).unwrap();
    let g = GlobalSettings { iterations: 30, backend: Backend::Wgpu, ..GlobalSettings::default() };
    let go = &mut |_| ControlFlow::Continue(());
    let together = global::run_lockstep(&word, &mask, &g, &[3, 4, 5], gpu, go).unwrap();
    assert_eq!(together.len(), 3);
    for (c, seed) in together.iter().zip([3, 4, 5]) {
        assert!(c.report.backend.contains("lockstep, 3 candidates"), "{}", c.report.backend);
        let alone = global::run(&word, &mask, &g, seed, go).unwrap();
        assert_eq!(c.seed, seed);
        assert_eq!(c.glyphs, alone.glyphs, "seed {seed}");
    }
}
