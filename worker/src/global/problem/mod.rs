//! One global optimisation in progress: the bound glyphs, their meshes, the
//! raster and the optimiser, stepped one iteration at a time.

use super::deform::{Bound, Deformation};
use super::layout::Jitter;
use super::pieces::{PiecePlan, plan, report};
use super::start::{Start, start};
use super::units::{group, shares, split_runs};
use super::{CANVAS_SLACK_PX, GlobalSettings};
use crate::candidate::{Candidate, CandidateReport, LossSample, PiecesReport, PlacedGlyph, Timings};
use crate::geom::{Mesh, Outline, Rect, Vec2};
use crate::loss::{self, FaceRest};
use crate::mask::Mask;
use crate::metric;
use crate::optim::Adam;
use crate::render::gpu::{Backward, Canvas, GpuBatch};
use crate::render::{PairTerm, Renderer, SegmentGrad, UnionField};
use crate::text::ShapedWord;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// Longest Bézier segment (canvas pixels) before the glyphs are bound: the
/// lattice moves control points, so long segments would not bend with it.
const MAX_SEGMENT_PX: f32 = 14.0;
/// Width (em) over which a joined run's outline passes from one letter's
/// lattice to the next one's around a join.
const JOIN_BLEND_EM: f32 = 0.12;
/// Mesh samples per segment.
const MESH_SAMPLES: usize = 2;
/// Edge-sampling spacing in pixels.
const EDGE_SPACING: f32 = 1.0;
/// Outline samples per segment of the gap term (segments are at most
/// `MAX_SEGMENT_PX` long at binding: about 2 px apart).
const GAP_SAMPLES: usize = 8;

struct GlyphState {
    text: String,
    rest: Outline,
    /// One bound point per control point, segment by segment.
    points: Vec<Bound>,
    mesh_points: Vec<Bound>,
    faces: Vec<FaceRest>,
    rest_area: f32,
    /// The font's glyph: its area (em²) and its log aspect, against which
    /// the glyph's balance is measured (see [`loss::size_balance`]).
    em_area: f32,
    em_aspect: f32,
}

pub struct Problem<'a> {
    settings: GlobalSettings,
    mask: &'a Mask,
    /// The mask's pieces, for the checkpoints' hull IoU.
    hull_target: metric::HullTarget<'a>,
    seed: u64,
    /// The reading direction of each run of glyphs (one run, the whole word,
    /// unless the mask is in several pieces or the word over lines: then one
    /// per piece or line).
    order_runs: Vec<(std::ops::Range<usize>, Vec2)>,
    /// The runs whose glyphs' sizes are balanced together: each piece's run,
    /// or the whole word when it is broken over lines (one word, one size).
    balance_runs: Vec<std::ops::Range<usize>>,
    /// Neighbouring pairs within a run, for the cell term.
    cell_pairs: Vec<loss::CellPair>,
    /// The cell term's scratch, reused every iteration: each glyph's control
    /// points and their gradient.
    cell_points: Vec<Vec<Vec2>>,
    cell_grads: Vec<Vec<Vec2>>,
    pieces: Option<PiecesReport>,
    glyphs: Vec<GlyphState>,
    deform: Deformation,
    adam: Adam,
    renderer: Renderer,
    // Scratch buffers reused every iteration.
    outlines: Vec<Outline>,
    pixel_grad: Vec<f32>,
    /// Per glyph, the edge-sampled gradient of each segment.
    glyph_grads: Vec<Vec<SegmentGrad>>,
    param_grad: Vec<f32>,
    positions: Vec<Vec2>,
    face_count: usize,
    losses: Vec<LossSample>,
    timings: Timings,
    /// The word as read, for the checkpoints' legibility.
    text: String,
    rtl: bool,
    /// The font's glyphs, for the checkpoints' proportions.
    em: Vec<Outline>,
    /// The checkpoints, read by [`Problem::pick_checkpoint`] at the end.
    checkpoints: Vec<Checkpoint>,
    gentle_start: bool,
    /// The tone term, where it has a weight.
    tone: Option<loss::Tone>,
    /// The mask's pieces and the glyphs laid in each (None: one piece).
    piece_plan: Option<PiecePlan>,
}

/// A state of the run kept for [`Problem::finish`]: its iteration, its
/// ranking key read perfectly (`bound`: the key less the legibility term) and
/// its parameters. The recognizer reads it only if that bound could still win.
struct Checkpoint {
    iteration: u32,
    bound: f32,
    hull_iou: f32,
    widest: f32,
    lean_cost: f32,
    params: Vec<f32>,
}

impl<'a> Problem<'a> {
    pub fn new(word: &ShapedWord, mask: &'a Mask, settings: &GlobalSettings, seed: u64) -> Problem<'a> {
        let gentle_start = settings.starts_gently(word.script, seed);
        let settings = &settings.for_candidate(word.script, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = word.glyphs.len();
        let amp = if seed == 0 { 0.0 } else { 1.0 };
        let jitter: Vec<[f32; 2]> =
            (0..n).map(|_| [amp * rng.random_range(-1.0..1.0), amp * rng.random_range(-1.0..1.0)]).collect();
        let scale_jitter = amp * rng.random_range(-1.0..1.0);
        // A mask in several pieces: each piece lays out its run of the word.
        let plan = plan(mask, n, word.rtl);
        let Start { runs: order_runs, placed, maps, run_of: piece_of, lines } =
            start(word, mask, plan.as_ref(), &settings.layout, Jitter { glyphs: &jitter, scale: scale_jitter });
        let pieces_report = report(mask, plan.as_ref());
        // Pieces: the letters of a joined run (each gets its own unit, blended
        // at the joins), or the glyph itself.
        let pieces: Vec<(usize, Outline)> = word
            .glyphs
            .iter()
            .enumerate()
            .flat_map(|(i, g)| {
                if g.letters.len() > 1 {
                    g.letters.iter().map(|l| (i, maps[i].outline(l))).collect()
                } else {
                    vec![(i, placed[i].clone())]
                }
            })
            .collect();
        // A unit never spans two of the mask's pieces, nor two lines; a line
        // groups its own glyphs as a word of its length would.
        let units = if lines {
            order_runs
                .iter()
                .flat_map(|(r, _)| {
                    let first = pieces.iter().position(|(i, _)| r.contains(i)).unwrap_or(0);
                    let count = pieces.iter().filter(|(i, _)| r.contains(i)).count();
                    group(count, settings.group_above, &mut rng, seed)
                        .into_iter()
                        .map(move |u| u.start + first..u.end + first)
                })
                .collect()
        } else {
            let units = group(pieces.len(), settings.group_above, &mut rng, seed);
            split_runs(units, |k| piece_of[pieces[k].0])
        };

        let boxes: Vec<Rect> = units
            .iter()
            .map(|r| {
                let b = pieces[r.clone()].iter().fold(Rect::EMPTY, |b, (_, o)| b.union(o.bbox()));
                let pad = b.size() * 0.04;
                Rect { min: b.min - pad, max: b.max + pad }
            })
            .collect();
        let mut deform = Deformation::new(&boxes, settings.rates, mask.size);
        let unit_of: Vec<usize> =
            (0..pieces.len()).map(|k| units.iter().position(|r| r.contains(&k)).unwrap_or(0)).collect();

        let glyphs: Vec<GlyphState> = placed
            .into_iter()
            .zip(&word.glyphs)
            .enumerate()
            .map(|(i, (rest, g))| {
                let rest = rest.subdivided(MAX_SEGMENT_PX * mask.size as f32 / 256.0);
                // This glyph's pieces: (unit, sampled rings) for the blend.
                let mine: Vec<(usize, Vec<Vec<Vec2>>)> = pieces
                    .iter()
                    .enumerate()
                    .filter(|(_, (j, _))| *j == i)
                    .map(|(k, (_, o))| (unit_of[k], o.contours.iter().map(|c| c.sample(6)).collect()))
                    .collect();
                let blend_px = JOIN_BLEND_EM * maps[i].scale;
                let bind = |p: Vec2| match mine.as_slice() {
                    [(u, _)] => deform.bind(*u, p),
                    _ => deform.bind_blended(&shares(&mine, p, blend_px), p),
                };
                let points = rest.points().map(bind).collect();
                let mesh = if settings.mesh_gaps {
                    Mesh::of_outline_filled(&rest, MESH_SAMPLES)
                } else {
                    Mesh::of_outline(&rest, MESH_SAMPLES)
                };
                let mesh_points = mesh.vertices.iter().map(|&p| bind(p)).collect();
                let faces = mesh.faces.iter().filter_map(|&f| FaceRest::new(f, &mesh.vertices)).collect();
                let rest_area = rest.area().max(1e-3);
                let em_area = g.outline.area().abs().max(1e-9);
                // The same points the loss measures, back in the font's frame.
                let em_points: Vec<Vec2> = rest.points().map(|p| maps[i].inverse_point(p)).collect();
                let em_aspect = loss::log_aspect(&em_points);
                GlyphState { text: g.text.clone(), rest, points, mesh_points, faces, rest_area, em_area, em_aspect }
            })
            .collect();

        // Lattice noise: a few pixels on every control point but the seed-0 one.
        if seed != 0 {
            let noise = settings.lattice_noise * mask.size as f32 / 256.0;
            for u in 0..deform.units() {
                for k in 0..24 {
                    deform.params[u * super::deform::UNIT_PARAMS + 3 + k] += noise * rng.random_range(-1.0..1.0);
                }
            }
        }
        let cell_pairs = cell_pairs(word, &glyphs, &order_runs);
        let balance_runs =
            if lines { std::iter::once(0..n).collect() } else { order_runs.iter().map(|(r, _)| r.clone()).collect() };
        let w_tone = settings.weights.tone.unwrap_or(0.0);
        let tone = (w_tone > 0.0).then(|| loss::Tone::new(glyphs.iter().map(|g| &g.rest)));
        let params = deform.params.len();
        let glyphs_faces = glyphs.iter().map(|g| g.faces.len()).sum();
        let outlines: Vec<Outline> = glyphs.iter().map(|g| g.rest.clone()).collect();
        let glyph_grads = glyphs.iter().map(|g| vec![[Vec2::ZERO; 4]; g.rest.segment_count()]).collect();
        Problem {
            settings: settings.clone(),
            mask,
            seed,
            order_runs,
            balance_runs,
            cell_pairs,
            cell_points: Vec::new(),
            cell_grads: Vec::new(),
            pieces: pieces_report,
            renderer: Renderer::new(settings.backend, mask.size, n),
            glyphs,
            adam: Adam::new(params),
            deform,
            outlines,
            pixel_grad: vec![0.0; (mask.size * mask.size) as usize],
            glyph_grads,
            param_grad: vec![0.0; params],
            positions: Vec::new(),
            face_count: glyphs_faces,
            losses: Vec::new(),
            timings: Timings::default(),
            text: word.word.clone(),
            rtl: word.rtl,
            em: word.glyphs.iter().map(|g| g.outline.clone()).collect(),
            checkpoints: Vec::new(),
            hull_target: metric::HullTarget::new(mask),
            gentle_start,
            tone,
            piece_plan: plan,
        }
    }

    /// Keeps the current state with the parts of its ranking key that need
    /// no reading; [`Problem::pick_checkpoint`] reads them at the end.
    fn checkpoint(&mut self, iteration: u32) {
        let t = Instant::now();
        let hull_iou = self.hull_target.iou(self.outlines.iter());
        let widest = crate::legibility::widest(&self.outlines, &self.em);
        let lean_cost = crate::cull::lean_cost(&self.turns().1);
        let bound = crate::cull::score_of(hull_iou, None, Some(widest)) - lean_cost;
        let params = self.deform.params.clone();
        self.checkpoints.push(Checkpoint { iteration, bound, hull_iou, widest, lean_cost, params });
        self.timings.cull_ms += t.elapsed().as_secs_f64() * 1e3;
    }

    /// The checkpoint with the best ranking key (ties to the later one), and
    /// its legibility: the cull's key, so a run whose last steps trade the
    /// word's legibility for shape ends where it still read (see
    /// [`GlobalSettings::check_every`]). Read from the highest bound down
    /// ([`crate::cull::best_within_bounds`]): one or two reads, not six.
    fn pick_checkpoint(&mut self) -> Option<(Checkpoint, Option<f32>)> {
        let t = Instant::now();
        let states = std::mem::take(&mut self.checkpoints).into_iter().map(|c| (c.bound, c.iteration, c)).collect();
        let best = crate::cull::best_within_bounds(states, |c| {
            self.deform.params.clone_from(&c.params);
            self.forward();
            let glyphs: Vec<&Outline> = self.outlines.iter().collect();
            let legibility = crate::legibility::measure_glyphs(&glyphs, &self.text, self.rtl);
            (crate::cull::score_of(c.hull_iou, legibility, Some(c.widest)) - c.lean_cost, legibility)
        });
        self.timings.cull_ms += t.elapsed().as_secs_f64() * 1e3;
        best.map(|(c, _, legibility)| (c, legibility))
    }

    /// Each glyph's turn from upright and lean at the current parameters,
    /// degrees (its mesh faces' mean rotation, and [`loss::mean_lean`]).
    fn turns(&mut self) -> (Vec<f32>, Vec<f32>) {
        let n = self.glyphs.len();
        let (mut tilts, mut leans) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for g in &self.glyphs {
            self.deform.apply(&g.mesh_points, &mut self.positions);
            tilts.push(loss::mean_rotation(&g.faces, &self.positions).to_degrees());
            leans.push(loss::mean_lean(&g.faces, &self.positions).to_degrees());
            self.positions.clear();
        }
        (tilts, leans)
    }

    /// [`Problem::checkpoint`] when iteration `it` is due one.
    fn checkpoint_due(&mut self, it: u32) {
        let every = self.settings.check_every;
        if every > 0 && it > 0 && it.is_multiple_of(every) {
            self.checkpoint(it);
        }
    }

    /// Writes the deformed outlines for the current parameters.
    fn forward(&mut self) {
        for (g, out) in self.glyphs.iter().zip(&mut self.outlines) {
            self.deform.apply(&g.points, &mut self.positions);
            let mut k = 0;
            for c in &mut out.contours {
                for s in &mut c.segments {
                    s.0.copy_from_slice(&self.positions[k..k + 4]);
                    k += 4;
                }
            }
        }
    }

    /// One iteration; returns the weighted total loss before the step.
    pub fn step(&mut self, it: u32) -> f32 {
        let sample = self.evaluate(it);
        self.advance(it, sample)
    }

    /// One iteration of every problem in `problems` at once: all of them drawn
    /// in one submission of `batch`, and differentiated in another, the CPU
    /// work in between spread over the cores. Without a batch, or once it
    /// fails, each problem runs on its own renderer (the CPU). Returns each
    /// problem's loss before the step.
    pub fn step_lockstep(problems: &mut [Problem<'a>], batch: &mut Option<GpuBatch>, it: u32) -> Vec<f32> {
        let t0 = Instant::now();
        problems.par_iter_mut().for_each(|p| {
            p.forward();
            p.checkpoint_due(it);
        });
        let drawn = match batch.as_mut() {
            Some(b) => {
                let mut canvases: Vec<Canvas> =
                    problems.iter_mut().map(|p| (p.outlines.as_slice(), p.renderer.raster_mut())).collect();
                b.draw(&mut canvases).map_err(|e| (b.gpu().label(), e))
            }
            None => Ok(()),
        };
        let on_gpu = batch.is_some() && drawn.is_ok();
        if let Err((label, e)) = drawn {
            *batch = None;
            for p in problems.iter_mut() {
                p.renderer.fell_back(&label, &e);
            }
        }
        if !on_gpu {
            problems.par_iter_mut().for_each(|p| p.renderer.draw(&p.outlines));
        }
        let t1 = Instant::now();
        let terms: Vec<Terms> = problems.par_iter_mut().map(|p| p.losses()).collect();
        let t2 = Instant::now();
        let mut parts: Vec<Differentiate> = problems
            .iter_mut()
            .zip(&terms)
            .map(|(p, t)| {
                for g in &mut p.glyph_grads {
                    g.fill([Vec2::ZERO; 4]);
                }
                let field = union_field(&p.pixel_grad, &t.pair_terms, p.mask.size, &p.settings.weights);
                (p.outlines.as_slice(), field, p.glyph_grads.as_mut_slice(), &mut p.renderer)
            })
            .collect();
        let mut done = false;
        if let (true, Some(b)) = (on_gpu, batch.as_mut()) {
            let mut jobs: Vec<Backward> = parts.iter_mut().map(|(o, f, g, _)| (*o, &*f, &mut **g)).collect();
            match b.backward(&mut jobs) {
                Ok(()) => done = true,
                Err(e) => {
                    let label = b.gpu().label();
                    *batch = None;
                    for (_, _, _, r) in parts.iter_mut() {
                        r.fell_back(&label, &e);
                    }
                }
            }
        }
        if !done {
            parts.par_iter_mut().for_each(|(o, f, g, r)| r.backward(o, f, g));
        }
        drop(parts);
        let losses: Vec<f32> = problems
            .par_iter_mut()
            .zip(terms)
            .map(|(p, t)| {
                let sample = p.chain(it, t);
                p.advance(it, sample)
            })
            .collect();
        // The shared stages' time, split evenly.
        let n = problems.len().max(1) as f64;
        let t3 = Instant::now();
        for p in problems.iter_mut() {
            p.timings.render_ms += (t1 - t0).as_secs_f64() * 1e3 / n;
            p.timings.losses_ms += (t2 - t1).as_secs_f64() * 1e3 / n;
            p.timings.backward_ms += (t3 - t2).as_secs_f64() * 1e3 / n;
        }
        losses
    }

    /// Labels the result as run in lockstep on `gpu` with `n` candidates.
    pub fn ran_in_lockstep(&mut self, gpu: &str, n: usize) {
        if !self.renderer.label().starts_with("cpu (") {
            self.renderer.set_label(format!("{gpu} (lockstep, {n} candidates)"));
        }
    }

    /// The optimiser's step after [`Problem::evaluate`] or [`Problem::chain`].
    fn advance(&mut self, it: u32, sample: LossSample) -> f32 {
        let t3 = Instant::now();
        let progress = it as f32 / self.settings.iterations.max(1) as f32;
        let lr_scale = crate::optim::cosine_schedule(progress);
        self.adam.step(&mut self.deform.params, &self.param_grad, &self.deform.lr, lr_scale);
        self.deform.clamp(0.3, 3.0);
        self.timings.backward_ms += t3.elapsed().as_secs_f64() * 1e3;
        if it.is_multiple_of(self.settings.record_every.max(1)) || it + 1 == self.settings.iterations {
            self.losses.push(sample);
        }
        sample.total
    }

    /// The loss terms at the current parameters, with `∂L_glob/∂params`
    /// left in `self.param_grad`.
    fn evaluate(&mut self, it: u32) -> LossSample {
        self.forward();
        self.checkpoint_due(it);
        let t0 = Instant::now();
        self.renderer.draw(&self.outlines);
        let t1 = Instant::now();
        let terms = self.losses();
        let t2 = Instant::now();
        self.clear_glyph_grads();
        let field = union_field(&self.pixel_grad, &terms.pair_terms, self.mask.size, &self.settings.weights);
        self.renderer.backward(&self.outlines, &field, &mut self.glyph_grads);
        let sample = self.chain(it, terms);
        let t3 = Instant::now();
        self.timings.render_ms += (t1 - t0).as_secs_f64() * 1e3;
        self.timings.losses_ms += (t2 - t1).as_secs_f64() * 1e3;
        self.timings.backward_ms += (t3 - t2).as_secs_f64() * 1e3;
        sample
    }

    fn clear_glyph_grads(&mut self) {
        for g in &mut self.glyph_grads {
            g.fill([Vec2::ZERO; 4]);
        }
    }

    /// The loss terms on the glyphs as drawn, before the edge gradient.
    fn losses(&mut self) -> Terms {
        let w = self.settings.weights;
        let fill = loss::fill(self.renderer.raster().coverage(), &self.mask.data, w.outside, &mut self.pixel_grad);
        let (overlap, pairs) = loss::overlap(self.renderer.raster());
        let areas: Vec<f32> = self.outlines.iter().map(Outline::area).collect();
        let ratios: Vec<f32> = areas.iter().zip(&self.glyphs).map(|(a, g)| a / g.rest_area).collect();
        let mut d_ratio = vec![0.0; ratios.len()];
        // d_ratio holds the weighted ∂L/∂Sᵢ of uniformity and bounds.
        let uniformity = loss::uniformity(&ratios, &mut d_ratio);
        for d in &mut d_ratio {
            *d *= w.pix * w.uniformity;
        }
        let mut d_bounds = vec![0.0; ratios.len()];
        let bounds = w.bounds * loss::area_bounds(&ratios, w.area_min, w.area_max, &mut d_bounds);
        for (d, b) in d_ratio.iter_mut().zip(&d_bounds) {
            *d += w.bounds * b;
        }
        // Size balance through ∂ℓᵢ/∂Sᵢ = 1 / (2 Sᵢ).
        let scales: Vec<f32> = areas.iter().zip(&self.glyphs).map(|(a, g)| loss::log_scale(*a, g.em_area)).collect();
        // Per run, like the order term: each of a mask's pieces scales its own run.
        let mut d_scale = vec![0.0; scales.len()];
        let size_free = w.size_free.max(1.0).ln();
        let k_runs = 1.0 / self.balance_runs.len().max(1) as f32;
        let mut size_balance = 0.0;
        for r in &self.balance_runs {
            let mut g = vec![0.0; r.len()];
            size_balance += k_runs * loss::size_balance(&scales[r.clone()], size_free, &mut g);
            for (d, g) in d_scale[r.clone()].iter_mut().zip(g) {
                *d += k_runs * g;
            }
        }
        for ((d, s), r) in d_ratio.iter_mut().zip(&d_scale).zip(&ratios) {
            if *r > 1e-6 {
                *d += w.size * s * 0.5 / r;
            }
        }
        let centroids: Vec<Vec2> = self.outlines.iter().map(centroid).collect();
        let mut d_centroid = vec![Vec2::ZERO; centroids.len()];
        let order = match self.order_runs.as_slice() {
            [(_, dir)] => loss::order(&centroids, *dir, &mut d_centroid),
            runs => {
                // The mean over the pieces' runs; no term across a gap between pieces.
                let k = 1.0 / runs.len() as f32;
                let mut total = 0.0;
                for (r, dir) in runs {
                    let mut g = vec![Vec2::ZERO; r.len()];
                    total += k * loss::order(&centroids[r.clone()], *dir, &mut g);
                    for (d, g) in d_centroid[r.clone()].iter_mut().zip(g) {
                        *d += k * g;
                    }
                }
                total
            }
        };
        // The fill's and the overlap's gradients through the union's boundary.
        let pair_terms: Vec<Vec<PairTerm>> = (0..self.glyphs.len())
            .map(|i| {
                pairs
                    .iter()
                    .filter(|p| p.i == i || p.j == i)
                    .map(|p| PairTerm { other: if p.i == i { p.j } else { p.i }, c1: p.c1, c0: p.c0 })
                    .collect()
            })
            .collect();
        // The outline terms' weighted gradients, per glyph and control point (gap, cells, tone).
        let w_cells = w.cells.unwrap_or(0.0);
        let mut d_gap: Vec<Vec<Vec2>> = if w.gap > 0.0 || w_cells > 0.0 || self.tone.is_some() {
            self.outlines.iter().map(|o| vec![Vec2::ZERO; 4 * o.segment_count()]).collect()
        } else {
            Vec::new()
        };
        let mut gap = 0.0;
        if w.gap > 0.0 {
            let px = self.mask.size as f32 / 256.0;
            gap = loss::gap(&self.outlines, w.gap_px * px, GAP_SAMPLES, &mut d_gap);
            for g in d_gap.iter_mut().flatten() {
                *g *= w.gap;
            }
        }
        let mut cells = 0.0;
        if w_cells > 0.0 {
            let n = self.outlines.len();
            self.cell_points.resize_with(n, Vec::new);
            self.cell_grads.resize_with(n, Vec::new);
            for ((o, p), g) in self.outlines.iter().zip(&mut self.cell_points).zip(&mut self.cell_grads) {
                p.clear();
                p.extend(o.points());
                g.clear();
                g.resize(p.len(), Vec2::ZERO);
            }
            cells = loss::cells(&self.cell_points, &self.cell_pairs, &mut self.cell_grads);
            for (d, c) in d_gap.iter_mut().flatten().zip(self.cell_grads.iter().flatten()) {
                *d += *c * w_cells;
            }
        }
        let mut tone = 0.0;
        if let Some(t) = self.tone.as_mut() {
            // Averaged over the glyphs.
            let n = self.outlines.len().max(1) as f32;
            for (i, (o, d)) in self.outlines.iter().zip(&mut d_gap).enumerate() {
                tone += t.glyph(i, o, w.tone_free, w.tone.unwrap_or(0.0) / n, d) / n;
            }
        }
        Terms {
            fill,
            overlap,
            uniformity,
            bounds,
            size_balance,
            order,
            d_ratio,
            d_centroid,
            pair_terms,
            gap,
            cells,
            tone,
            d_gap,
        }
    }

    /// `∂L_glob/∂params` into `self.param_grad`, from the edge gradients in
    /// `self.glyph_grads` and the terms' own, and the weighted total.
    fn chain(&mut self, it: u32, terms: Terms) -> LossSample {
        let w = self.settings.weights;
        // Set by script in `GlobalSettings::for_candidate`.
        let (upright, upright_free) = (w.upright.unwrap_or(0.0), w.upright_free_deg.unwrap_or(15.0));
        let Terms {
            fill,
            overlap,
            uniformity,
            bounds,
            size_balance,
            order,
            d_ratio,
            d_centroid,
            gap,
            cells,
            tone,
            d_gap,
            ..
        } = terms;
        self.param_grad.fill(0.0);
        let mut jac_total = 0.0;
        let mut upright_total = 0.0;
        let mut aspect_total = 0.0;
        let mut parts_total = 0.0;
        let parts_free = w.parts_free.max(1.0).ln();
        let aspect_free = w.aspect_free.max(1.0).ln();
        let k_aspect = w.aspect / self.glyphs.len().max(1) as f32;
        let mut faces_total = 0usize;
        for (i, g) in self.glyphs.iter().enumerate() {
            let outline = &self.outlines[i];
            let nseg = outline.segment_count();
            let sg = &self.glyph_grads[i];
            // Area uniformity through the exact area gradient; order through
            // the centroid (the mean of the control points).
            let ka = d_ratio[i] / g.rest_area;
            let kc = w.order * d_centroid[i] / (4 * nseg) as f32;
            let mut point_grad: Vec<Vec2> = Vec::with_capacity(4 * nseg);
            for (c, s) in outline.contours.iter().flat_map(|c| c.segments.iter()).zip(sg.iter()) {
                let ag = c.area_term_grad();
                for k in 0..4 {
                    point_grad.push(s[k] + ag[k] * ka + kc);
                }
            }
            if let Some(dg) = d_gap.get(i) {
                for (p, d) in point_grad.iter_mut().zip(dg) {
                    *p += *d;
                }
            }
            // Aspect on the same control points, averaged over the glyphs.
            if w.aspect > 0.0 {
                let pts: Vec<Vec2> = outline.points().collect();
                let mut ag = vec![Vec2::ZERO; pts.len()];
                aspect_total += loss::aspect(&pts, g.em_aspect, aspect_free, &mut ag);
                for (p, a) in point_grad.iter_mut().zip(&ag) {
                    *p += *a * k_aspect;
                }
            }
            self.deform.backprop(&g.points, &point_grad, &mut self.param_grad);

            // Jacobian on the mesh (mean over all faces of the word).
            self.deform.apply(&g.mesh_points, &mut self.positions);
            let mut mg = vec![Vec2::ZERO; self.positions.len()];
            let j = loss::jacobian(&g.faces, &self.positions, w.flip, &mut mg);
            // A glyph's mean, weighted by its share of the word's faces.
            let share = g.faces.len() as f32 / self.face_count.max(1) as f32;
            for v in &mut mg {
                *v *= w.jacobian * share;
            }
            if upright > 0.0 {
                // Per glyph, averaged over the glyphs.
                let mut ug = vec![Vec2::ZERO; self.positions.len()];
                let free = upright_free.to_radians();
                upright_total += loss::upright(&g.faces, &self.positions, free, &mut ug);
                let k = upright / self.glyphs.len() as f32;
                for (m, u) in mg.iter_mut().zip(&ug) {
                    *m += *u * k;
                }
            }
            if w.parts > 0.0 {
                // Per glyph, averaged over the glyphs.
                let mut pg = vec![Vec2::ZERO; self.positions.len()];
                parts_total += loss::part_balance(&g.faces, &self.positions, parts_free, &mut pg);
                let k = w.parts / self.glyphs.len() as f32;
                for (m, p) in mg.iter_mut().zip(&pg) {
                    *m += *p * k;
                }
            }
            jac_total += j * g.faces.len() as f32;
            faces_total += g.faces.len();
            self.positions.clear();
            self.deform.backprop(&g.mesh_points, &mg, &mut self.param_grad);
        }
        let jacobian = jac_total / faces_total.max(1) as f32;
        let total = fill
            + w.order * order
            + w.gap * gap
            + w.cells.unwrap_or(0.0) * cells
            + w.tone.unwrap_or(0.0) * tone
            + w.pix * (w.uniformity * uniformity + w.overlap * overlap)
            + w.jacobian * jacobian
            + upright * upright_total / self.glyphs.len().max(1) as f32
            + bounds
            + w.size * size_balance
            + w.parts * parts_total / self.glyphs.len().max(1) as f32
            + w.aspect * aspect_total / self.glyphs.len().max(1) as f32;
        LossSample { iteration: it, total, fill, order, uniformity, overlap, jacobian }
    }

    pub fn finish(mut self) -> Candidate {
        self.forward();
        let mut kept_iteration = self.settings.iterations;
        let mut read = None;
        if self.settings.check_every > 0 {
            self.checkpoint(kept_iteration);
            if let Some((best, legibility)) = self.pick_checkpoint() {
                kept_iteration = best.iteration;
                read = Some(legibility);
                self.deform.params = best.params;
                self.forward();
            }
        }
        // Whatever the fill left past the canvas's edge comes back, the word scaled as one.
        let side = self.mask.size as f32;
        let slack = CANVAS_SLACK_PX * side / 256.0;
        crate::geom::onto_canvas(&mut self.outlines, side, slack);
        // Then the word, as one, where its hull meets the mask best; on a mask in
        // pieces each piece's run, in its piece.
        let t = std::time::Instant::now();
        let limits = self.settings.placement;
        match &self.piece_plan {
            None => {
                super::place_on_hull(&mut self.outlines, &self.hull_target, slack, limits);
            }
            Some(plan) => {
                for (piece, run) in &plan.runs {
                    let target = metric::HullTarget::new(piece);
                    super::place_on_hull(&mut self.outlines[run.clone()], &target, slack, limits);
                }
            }
        }
        self.timings.cull_ms += t.elapsed().as_secs_f64() * 1e3;
        let checks_ms = self.timings.cull_ms;
        self.renderer.draw(&self.outlines);
        let n = self.glyphs.len();
        let areas: Vec<f32> = self.outlines.iter().map(Outline::area).collect();
        let area_ratios = areas.iter().zip(&self.glyphs).map(|(a, g)| a / g.rest_area).collect();
        let (_, pairs) = loss::overlap(self.renderer.raster());
        let mut overlaps = vec![0.0f32; n];
        for p in &pairs {
            overlaps[p.i] = overlaps[p.i].max(p.iou);
            overlaps[p.j] = overlaps[p.j].max(p.iou);
        }
        let pixel_iou = metric::pixel_iou(self.renderer.raster().coverage(), &self.mask.data);
        let (tilts, leans) = self.turns();
        self.timings.optimise_ms = self.timings.render_ms + self.timings.losses_ms + self.timings.backward_ms;
        let glyphs = self
            .glyphs
            .iter()
            .zip(self.outlines)
            .map(|(g, outline)| PlacedGlyph { text: g.text.clone(), outline })
            .collect();
        let mut c = Candidate {
            seed: self.seed,
            canvas: self.mask.size,
            glyphs,
            report: CandidateReport {
                hull_iou: 0.0,
                score: 0.0,
                legibility: read.flatten(),
                widest: None,
                read: read.is_some(),
                pixel_iou,
                area_ratios,
                overlaps,
                tilts,
                leans,
                losses: self.losses,
                iterations: self.settings.iterations,
                kept_iteration,
                gentle_start: self.gentle_start,
                timings: self.timings,
                local: None,
                pieces: self.pieces,
                backend: self.renderer.label().to_owned(),
            },
        };
        let t = Instant::now();
        c.report.hull_iou = metric::hull_iou(&c, self.mask);
        c.report.timings.cull_ms = checks_ms + t.elapsed().as_secs_f64() * 1e3;
        c
    }
}

/// The cell term's pairs: consecutive glyphs of one run, sized at binding,
/// allowed what the typeset word does between them.
fn cell_pairs(
    word: &ShapedWord,
    glyphs: &[GlyphState],
    runs: &[(std::ops::Range<usize>, Vec2)],
) -> Vec<loss::CellPair> {
    runs.iter()
        .flat_map(|(r, _)| r.start..r.end.saturating_sub(1))
        .map(|i| {
            let h = pair_size(glyphs[i].rest_area, glyphs[i + 1].rest_area);
            let allow = typeset_penetration(word, i).max(0.0) + loss::CELL_MARGIN;
            loss::CellPair { first: i, h, allow, t: loss::CELL_TEMPERATURE * h }
        })
        .collect()
}

/// The cell term's size of a pair of glyphs with areas `a` and `b`.
fn pair_size(a: f32, b: f32) -> f32 {
    (0.5 * (a.abs() + b.abs())).sqrt().max(1e-6)
}

/// How far glyph `i` of the typeset word reaches past where `i + 1` begins,
/// as a share of the pair's size (negative: a gap): what the cell term allows.
fn typeset_penetration(word: &ShapedWord, i: usize) -> f32 {
    let (a, b) = (&word.glyphs[i].outline, &word.glyphs[i + 1].outline);
    let pa: Vec<Vec2> = a.points().collect();
    let pb: Vec<Vec2> = b.points().collect();
    loss::penetration(&pa, &pb, pair_size(a.area(), b.area()))
}

fn centroid(o: &Outline) -> Vec2 {
    let mut s = Vec2::ZERO;
    let mut n = 0;
    for p in o.points() {
        s += p;
        n += 1;
    }
    s / n.max(1) as f32
}

/// One problem's share of a lockstep backward: its outlines, field and
/// gradients, and its own renderer should the batch fail.
type Differentiate<'p> = (&'p [Outline], UnionField<'p>, &'p mut [Vec<SegmentGrad>], &'p mut Renderer);

/// One iteration's loss terms between the draw and the edge gradient.
struct Terms {
    fill: f32,
    overlap: f32,
    uniformity: f32,
    bounds: f32,
    size_balance: f32,
    order: f32,
    /// The weighted `∂L/∂Sᵢ` of the area terms, per glyph.
    d_ratio: Vec<f32>,
    /// `∂L_order/∂cᵢ`, per glyph centroid.
    d_centroid: Vec<Vec2>,
    /// Per glyph, the overlap loss's terms against its neighbours.
    pair_terms: Vec<Vec<PairTerm>>,
    /// `L_gap` and its weighted `∂/∂P`, per glyph and control point.
    gap: f32,
    /// `L_cell`; its weighted `∂/∂P` is added into `d_gap`.
    cells: f32,
    /// `L_tone`; its weighted `∂/∂P` is added into `d_gap`.
    tone: f32,
    d_gap: Vec<Vec<Vec2>>,
}

/// The fill's and the overlap's gradients through the union's boundary.
fn union_field<'a>(
    pixel_grad: &'a [f32],
    pairs: &'a [Vec<PairTerm>],
    size: u32,
    w: &loss::GlobalWeights,
) -> UnionField<'a> {
    UnionField {
        pixel_grad,
        // Off the canvas is a wall: ten times the push of ink over background.
        outside: 10.0 / (size * size) as f32,
        pairs,
        pair_weight: w.pix * w.overlap,
        spacing: EDGE_SPACING,
    }
}

#[cfg(test)]
mod tests;
