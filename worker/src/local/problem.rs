//! One refinement in progress: the bound control points, the samples and
//! mesh on them, the guidance, the structural terms and Adam, stepped one
//! iteration at a time (the global level's `Problem`, one level down).

use super::arap::arap;
use super::collision::Collision;
use super::guidance::{self, Guidance};
use super::ocr::OcrLoss;
use super::points::ControlPoints;
use super::reach::Reach;
use super::untangle::{drop_collapsed, untangle};
use super::{
    LocalSettings, RefineError, StepNorm, hull_guided_for, ocr_weight, reach_weight, resample, step_norm_for,
    tone_weight,
};
use crate::candidate::{Candidate, PlacedGlyph};
use crate::candidate::{Checkpoint, LocalLossSample, LocalReport, LocalTimings, OcrStatus, UsedWeights};
use crate::geom::intersections::{self, Intersections};
use crate::geom::{Mesh, Outline, Vec2};
use crate::loss::{FaceRest, Tone};
use crate::mask::Mask;
use crate::metric;
use crate::optim::Adam;
use crate::render::SegmentGrad;
use crate::text::ShapedWord;
use std::collections::HashMap;
use std::time::Instant;

pub struct Problem {
    s: LocalSettings,
    /// `s.step_norm`, resolved by script.
    step_norm: StepNorm,
    /// `s.hull_guided`, resolved by script.
    hull_guided: bool,
    weights: UsedWeights,
    ocr_status: OcrStatus,
    ocr_note: String,
    /// Local pixels per canvas pixel.
    k: f32,
    source: Candidate,
    /// The mask at the refinement's resolution, its pieces found once.
    target: metric::HullTarget<'static>,
    points: ControlPoints,
    outlines: Vec<Outline>,
    guidance: Box<dyn Guidance>,
    ocr: Option<Box<dyn OcrLoss>>,
    collision: Option<Collision>,
    reach: Option<Reach>,
    /// The tone term, where it has a weight, and its gradient per glyph.
    tone: Option<Tone>,
    tone_grads: Vec<Vec<SegmentGrad>>,
    faces: Vec<FaceRest>,
    adam: Adam,
    x: Vec<f32>,
    lr: Vec<f32>,
    /// Per glyph: its coordinates in `x` (Adam's groups for `StepNorm::Glyph`).
    groups: Vec<std::ops::Range<usize>>,
    // Scratch buffers reused every iteration.
    seg_grads: Vec<Vec<SegmentGrad>>,
    ocr_grads: Vec<Vec<SegmentGrad>>,
    ocr_value: f32,
    /// The line read term, where its weight is on and the recognizer reads the word.
    line: Option<Box<dyn OcrLoss>>,
    /// Why the line read term is off although its weight is on (empty: it runs, or is not asked for).
    line_note: String,
    line_grads: Vec<Vec<SegmentGrad>>,
    line_value: f32,
    samples: Vec<Vec2>,
    sample_grad: Vec<Vec2>,
    arap_grad: Vec<Vec2>,
    param_grad: Vec<Vec2>,
    flat_grad: Vec<f32>,
    smooth_scratch: Vec<Vec2>,
    /// The control points before the step, and the step, when steps are smoothed.
    x_before: Vec<f32>,
    step: Vec<Vec2>,
    hull_before: f32,
    before: Intersections,
    loops_cut: u32,
    contours_dropped: u32,
    losses: Vec<LocalLossSample>,
    timings: LocalTimings,
    checkpoints: Vec<Checkpoint>,
    /// The best checkpoint so far: its index and parameters.
    best: Option<(usize, Vec<f32>)>,
    /// The word as read, for the checkpoints' legibility.
    text: String,
    rtl: bool,
    /// The font's glyphs, for the checkpoints' proportions (None when the
    /// candidate is not this word's glyph for glyph).
    em: Option<Vec<Outline>>,
}

impl Problem {
    /// Binds candidate `c` for refinement in `mask` (see [`super::refine`]).
    /// `ocr` is the OCR term when its models are installed.
    pub fn new(
        word: &ShapedWord,
        mask: &Mask,
        c: &Candidate,
        s: &LocalSettings,
        ocr: Option<Box<dyn OcrLoss>>,
    ) -> Result<Problem, RefineError> {
        if c.glyphs.is_empty() {
            return Err(RefineError::Setup("the candidate has no glyphs".into()));
        }
        let size = s.resolution.max(16);
        let data = if mask.size == size { mask.data.clone() } else { resample(&mask.data, mask.size, size) };
        let mask = Mask {
            size,
            area: data.iter().map(|&v| v as u32).sum(),
            data,
            frame: mask.frame,
            dropped_specks: mask.dropped_specks,
        };
        let n = c.glyphs.len();
        let guidance = guidance::build(s.guidance, &mask.data, size, n, s.backend)?;
        let k = size as f32 / c.canvas.max(1) as f32;
        // Folds are cut in the candidate's frame: the one the crossings are
        // counted in at the end. The font's glyphs say which contours collapsed.
        let (mut loops_cut, mut contours_dropped) = (0, 0);
        let same_word = word.glyphs.len() == n;
        let outlines: Vec<Outline> = c
            .glyphs
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let mut o = g.outline.clone();
                loops_cut += untangle(&mut o);
                if same_word {
                    contours_dropped += drop_collapsed(&mut o, &word.glyphs[i].outline);
                }
                o.map(|p| p * k).subdivided(s.max_segment_px)
            })
            .collect();
        let m = s.samples_per_segment.max(1);
        let points = ControlPoints::new(&outlines, m);
        let mut samples = Vec::new();
        points.sample_positions(&mut samples);
        let faces = if s.arap { mesh_faces(&outlines, &samples, &points, m) } else { Vec::new() };
        let collision =
            s.collision.then(|| Collision::new(&points.rings, &samples, s.tau_px, s.exclude, s.weights.inter));
        let reach_w = s.weights.reach.unwrap_or(reach_weight(word.script));
        let reach = (reach_w > 0.0).then(|| {
            Reach::new(&mask.data, size, s.reach_stride, &points.rings, &samples, s.reach_px, s.reach_spread_px)
        });
        let ocr_status = match (s.ocr, &ocr) {
            (false, _) => OcrStatus::Off,
            (true, Some(_)) => OcrStatus::On,
            (true, None) => OcrStatus::Unavailable,
        };
        let weights = UsedWeights {
            ocr: if ocr_status == OcrStatus::On { s.weights.ocr.unwrap_or(ocr_weight(word.script)) } else { 0.0 },
            collision: if s.collision { s.weights.collision } else { 0.0 },
            inter: s.weights.inter,
            arap: if s.arap { s.weights.arap } else { 0.0 },
            reach: if reach.is_some() { reach_w } else { 0.0 },
            line: 0.0,
            tone: s.weights.tone.unwrap_or(tone_weight(word.script)).max(0.0),
        };
        let tone = (weights.tone > 0.0).then(|| Tone::new(&outlines));
        // The line read term where asked for; why not, for the report, where it cannot run.
        let (line, line_note) = if s.ocr && s.weights.line > 0.0 {
            match crate::legibility::word_labels(word) {
                None => (None, format!("line read off: no installed recognizer reads {:?}", word.word)),
                Some(labels) => match crate::models::OcrModel::pooled_line_default() {
                    Ok(m) => {
                        (Some(Box::new(super::LineRead::new(m, labels, word.rtl)) as Box<dyn OcrLoss>), String::new())
                    }
                    Err(e) => (None, format!("line read off: {e}")),
                },
            }
        } else {
            (None, String::new())
        };
        let weights = UsedWeights { line: if line.is_some() { s.weights.line } else { 0.0 }, ..weights };
        let x: Vec<f32> = points.params.iter().flat_map(|p| [p.x, p.y]).collect();
        let seg_grads: Vec<Vec<SegmentGrad>> =
            outlines.iter().map(|o| vec![[Vec2::ZERO; 4]; o.segment_count()]).collect();
        let target = metric::HullTarget::owned(mask);
        let hull_before = target.iou(outlines.iter());
        let before = intersections::count(&c.glyphs.iter().map(|g| g.outline.clone()).collect::<Vec<_>>());
        let np = points.params.len();
        let ns = samples.len();
        Ok(Problem {
            s: s.clone(),
            step_norm: s.step_norm.unwrap_or(step_norm_for(word.script)),
            hull_guided: s.hull_guided.unwrap_or(hull_guided_for(word.script)),
            weights,
            ocr_status,
            ocr_note: String::new(),
            k,
            source: c.clone(),
            target,
            adam: Adam::new(x.len()),
            lr: vec![s.learning_rate; x.len()],
            groups: (0..n).map(|g| points.glyph_params(g)).map(|r| 2 * r.start..2 * r.end).collect(),
            flat_grad: vec![0.0; x.len()],
            smooth_scratch: Vec::new(),
            x_before: Vec::new(),
            step: Vec::new(),
            x,
            ocr_grads: seg_grads.clone(),
            tone_grads: if tone.is_some() { seg_grads.clone() } else { Vec::new() },
            tone,
            line,
            line_note,
            line_grads: seg_grads.clone(),
            line_value: 0.0,
            seg_grads,
            ocr_value: 0.0,
            points,
            outlines,
            guidance,
            ocr,
            collision,
            reach,
            faces,
            sample_grad: vec![Vec2::ZERO; ns],
            arap_grad: vec![Vec2::ZERO; ns],
            samples,
            param_grad: vec![Vec2::ZERO; np],
            hull_before,
            before,
            loops_cut,
            contours_dropped,
            losses: Vec::new(),
            timings: LocalTimings::default(),
            checkpoints: Vec::new(),
            best: None,
            text: word.word.clone(),
            rtl: word.rtl,
            em: same_word.then(|| word.glyphs.iter().map(|g| g.outline.clone()).collect()),
        })
    }

    /// Records why the OCR term is unavailable (shown in the report).
    pub fn set_ocr_note(&mut self, note: String) {
        self.ocr_note = note;
    }

    /// Writes the current parameters into the outlines and samples.
    fn forward(&mut self) {
        for (p, xy) in self.points.params.iter_mut().zip(self.x.chunks_exact(2)) {
            *p = Vec2::new(xy[0], xy[1]);
        }
        self.points.write(&mut self.outlines);
        self.points.sample_positions(&mut self.samples);
    }

    /// One iteration; returns the weighted total loss before the step.
    pub fn step(&mut self, it: u32) -> f32 {
        let w = self.weights;
        self.forward();
        let every = self.s.check_every;
        if every > 0 && it.is_multiple_of(every) {
            self.checkpoint(it);
        }
        let t0 = Instant::now();
        if self.hull_guided && it.is_multiple_of(self.s.hull_every.max(1)) {
            let hull = self.target.hull_mask(self.outlines.iter());
            // Inside the word's hull the mask counts as covered, for the fill and the reach.
            let covered = hull.iter().zip(&self.target.mask().data).map(|(&h, &m)| h & m).collect();
            self.guidance.count_as_covered(Some(covered));
        }
        for g in &mut self.seg_grads {
            g.fill([Vec2::ZERO; 4]);
        }
        let guide = self.guidance.evaluate(&self.outlines, &mut self.seg_grads);
        self.param_grad.fill(Vec2::ZERO);
        for (i, g) in self.seg_grads.iter().enumerate() {
            self.points.add_segment_grad(i, g, &mut self.param_grad);
        }
        let t1 = Instant::now();

        if let Some(ocr) = self.ocr.as_mut().filter(|_| w.ocr > 0.0) {
            if it.is_multiple_of(self.s.ocr_every.max(1)) {
                for g in &mut self.ocr_grads {
                    g.fill([Vec2::ZERO; 4]);
                }
                self.ocr_value = ocr.evaluate(&self.outlines, w.ocr, &mut self.ocr_grads);
            }
            for (i, g) in self.ocr_grads.iter().enumerate() {
                self.points.add_segment_grad(i, g, &mut self.param_grad);
            }
        }
        if let Some(line) = self.line.as_mut().filter(|_| w.line > 0.0) {
            if it.is_multiple_of(self.s.line_every.max(1)) {
                for g in &mut self.line_grads {
                    g.fill([Vec2::ZERO; 4]);
                }
                self.line_value = line.evaluate(&self.outlines, w.line, &mut self.line_grads);
            }
            for (i, g) in self.line_grads.iter().enumerate() {
                self.points.add_segment_grad(i, g, &mut self.param_grad);
            }
        }
        let t2 = Instant::now();
        let mut tone = 0.0;
        if let Some(t) = self.tone.as_mut() {
            let n = self.outlines.len() as f32;
            for (i, (o, g)) in self.outlines.iter().zip(&mut self.tone_grads).enumerate() {
                g.fill([Vec2::ZERO; 4]);
                tone += t.glyph(i, o, self.s.weights.tone_free, w.tone / n, g.as_flattened_mut()) / n;
                self.points.add_segment_grad(i, g, &mut self.param_grad);
            }
        }
        let t_tone = Instant::now();

        self.sample_grad.fill(Vec2::ZERO);
        let coll = match self.collision.as_mut() {
            Some(c) => c.evaluate(&self.samples, w.collision, &mut self.sample_grad),
            None => Default::default(),
        };
        let reach = match (self.reach.as_ref(), self.guidance.covered_coverage()) {
            (Some(r), Some(cov)) => r.evaluate(&self.samples, cov, w.reach, &mut self.sample_grad).value,
            _ => 0.0,
        };
        let t3 = Instant::now();
        self.arap_grad.fill(Vec2::ZERO);
        let arap_value = arap(&self.faces, &self.samples, self.outlines.len(), &mut self.arap_grad);
        for (g, a) in self.sample_grad.iter_mut().zip(&self.arap_grad) {
            *g += *a * w.arap;
        }
        self.points.add_sample_grad(&self.sample_grad, &mut self.param_grad);
        let t4 = Instant::now();

        let total = guide
            + w.ocr * self.ocr_value
            + w.collision * (coll.self_ + w.inter * coll.inter)
            + w.arap * arap_value
            + w.reach * reach
            + w.line * self.line_value
            + w.tone * tone;
        self.points.smooth(&mut self.param_grad, self.s.smooth_passes, &mut self.smooth_scratch);
        for (f, g) in self.flat_grad.chunks_exact_mut(2).zip(&self.param_grad) {
            f[0] = g.x;
            f[1] = g.y;
        }
        let progress = it as f32 / self.s.iterations.max(1) as f32;
        let lr_scale = crate::optim::cosine_schedule(progress);
        let smooth_step = self.step_norm == StepNorm::Point && self.s.step_smooth_passes > 0;
        if smooth_step {
            self.x_before.clone_from(&self.x);
        }
        match self.step_norm {
            StepNorm::Point => self.adam.step(&mut self.x, &self.flat_grad, &self.lr, lr_scale),
            StepNorm::Glyph => self.adam.step_grouped(&mut self.x, &self.flat_grad, &self.lr, lr_scale, &self.groups),
            StepNorm::Word => {
                let all = 0..self.x.len();
                self.adam.step_grouped(&mut self.x, &self.flat_grad, &self.lr, lr_scale, std::slice::from_ref(&all))
            }
        }
        if smooth_step {
            self.step.clear();
            self.step.extend(
                self.x
                    .chunks_exact(2)
                    .zip(self.x_before.chunks_exact(2))
                    .map(|(a, b)| Vec2::new(a[0] - b[0], a[1] - b[1])),
            );
            self.points.smooth(&mut self.step, self.s.step_smooth_passes, &mut self.smooth_scratch);
            for ((x, b), d) in self.x.chunks_exact_mut(2).zip(self.x_before.chunks_exact(2)).zip(&self.step) {
                x[0] = b[0] + d.x;
                x[1] = b[1] + d.y;
            }
        }
        let t5 = Instant::now();

        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        self.timings.guide_ms += ms(t0, t1);
        self.timings.ocr_ms += ms(t1, t2);
        self.timings.tone_ms += ms(t2, t_tone);
        self.timings.collision_ms += ms(t_tone, t3);
        self.timings.arap_ms += ms(t3, t4);
        self.timings.optimise_ms += ms(t4, t5);
        self.timings.total_ms += ms(t0, t5);
        if it.is_multiple_of(self.s.record_every.max(1)) || it + 1 == self.s.iterations {
            self.losses.push(LocalLossSample {
                iteration: it,
                total,
                guide,
                ocr: self.ocr_value,
                collision_self: coll.self_,
                collision_inter: coll.inter,
                collision_pairs: coll.pairs,
                arap: arap_value,
                reach,
                line: self.line_value,
                tone,
            });
        }
        total
    }

    /// Checks the current outlines and keeps them if they rank best so far
    /// ([`rank`]: fewest crossings, then neighbours at least
    /// `spacing::MIN_GAP_PX` apart, then hull IoU less the word's legibility
    /// shortfall and its glyphs' distortion), so the refinement keeps the
    /// start where every later state reads worse or fits no better.
    fn checkpoint(&mut self, iteration: u32) {
        let t = Instant::now();
        let hull_iou = self.target.iou(self.outlines.iter());
        let inv = 1.0 / self.k;
        let canvas: Vec<Outline> = self.outlines.iter().map(|o| o.map(|p| p * inv)).collect();
        let intersections = intersections::count(&canvas);
        let legibility = crate::legibility::measure_glyphs(&canvas.iter().collect::<Vec<_>>(), &self.text, self.rtl);
        let min_gap = crate::spacing::min_gap(&canvas, self.source.canvas);
        let widest = self.em.as_ref().map(|em| crate::legibility::widest(&canvas, em));
        let cp = Checkpoint { iteration, hull_iou, legibility, widest, intersections, min_gap };
        let better = match &self.best {
            None => true,
            Some((i, _)) => {
                // A tie goes to the later state.
                rank(&cp) >= rank(&self.checkpoints[*i])
            }
        };
        self.checkpoints.push(cp);
        if better {
            self.best = Some((self.checkpoints.len() - 1, self.x.clone()));
        }
        let ms = t.elapsed().as_secs_f64() * 1e3;
        self.timings.check_ms += ms;
        self.timings.total_ms += ms;
    }

    /// The refined candidate, in the source candidate's canvas frame.
    pub fn finish(mut self) -> Candidate {
        self.forward();
        let mut kept = self.s.iterations;
        if self.s.check_every > 0 {
            self.checkpoint(self.s.iterations);
            if let Some((i, x)) = self.best.take() {
                kept = self.checkpoints[i].iteration;
                self.x = x;
                self.forward();
            }
        }
        // As at the global level: nothing is left past the canvas's edge.
        let side = self.target.mask().size as f32;
        let slack = crate::global::CANVAS_SLACK_PX * side / 256.0;
        crate::geom::onto_canvas(&mut self.outlines, side, slack);
        if self.s.place_evaluations > 0 {
            let limits =
                crate::global::PlacementLimits { evaluations: Some(self.s.place_evaluations), ..Default::default() };
            crate::global::place_on_hull(&mut self.outlines, &self.target, slack, limits);
            // A smaller word has narrower gaps: the kept state's are measured again.
            let inv = 1.0 / self.k;
            let canvas: Vec<Outline> = self.outlines.iter().map(|o| o.map(|p| p * inv)).collect();
            let min_gap = crate::spacing::min_gap(&canvas, self.source.canvas);
            if let Some(k) = self.checkpoints.iter_mut().rev().find(|k| k.iteration == kept) {
                k.min_gap = min_gap;
            }
        }
        let hull_after = self.target.iou(self.outlines.iter());
        let mut empty = vec![Vec::new(); self.outlines.len()];
        for (e, o) in empty.iter_mut().zip(&self.outlines) {
            e.resize(o.segment_count(), [Vec2::ZERO; 4]);
        }
        self.guidance.evaluate(&self.outlines, &mut empty);
        let pixel_iou = self.guidance.coverage().map(|x| metric::pixel_iou(x, &self.target.mask().data)).unwrap_or(0.0);
        let inv = 1.0 / self.k;
        let glyphs: Vec<PlacedGlyph> = self
            .source
            .glyphs
            .iter()
            .zip(&self.outlines)
            .map(|(g, o)| PlacedGlyph { text: g.text.clone(), outline: o.map(|p| p * inv) })
            .collect();
        let after = intersections::count(&glyphs.iter().map(|g| g.outline.clone()).collect::<Vec<_>>());
        let (mut ocr_status, mut ocr_note) = (self.ocr_status, self.ocr_note.clone());
        if let Some(e) = self.ocr.as_ref().and_then(|o| o.error()) {
            ocr_status = OcrStatus::Failed;
            ocr_note = e;
        }
        // The line term's own trouble, beside the crops' (it never fails the crops' status).
        let line_note = match self.line.as_ref().and_then(|l| l.error()) {
            Some(e) => format!("line read failed: {e}"),
            None => self.line_note.clone(),
        };
        if !line_note.is_empty() {
            ocr_note = if ocr_note.is_empty() { line_note } else { format!("{ocr_note}; {line_note}") };
        }
        let mut c = self.source.clone();
        c.report.pixel_iou = pixel_iou;
        c.report.hull_iou = hull_after;
        c.report.local = Some(LocalReport {
            guidance: self.guidance.name().into(),
            backend: self.guidance.backend().unwrap_or_default().into(),
            ocr_provider: if ocr_status == OcrStatus::On {
                crate::models::execution_provider().unwrap_or_default()
            } else {
                String::new()
            },
            ocr: ocr_status,
            ocr_note,
            weights: self.weights,
            hull_guided: self.hull_guided,
            iterations: self.s.iterations,
            resolution: self.target.mask().size,
            hull_iou_before: self.hull_before,
            hull_iou_after: hull_after,
            intersections_before: self.before,
            intersections_after: after,
            loops_cut: self.loops_cut,
            contours_dropped: self.contours_dropped,
            kept_iteration: kept,
            checkpoints: self.checkpoints,
            control_points: self.points.params.len() as u32,
            samples: self.samples.len() as u32,
            faces: self.faces.len() as u32,
            losses: self.losses,
            timings: self.timings,
        });
        c.glyphs = glyphs;
        c
    }
}

/// The ARAP faces: each glyph's mesh (ink, counters and gaps) built on its
/// own outline samples, so that every mesh vertex IS a sample (matched by
/// exact position: the mesh samples the same cubics at the same parameters).
fn mesh_faces(outlines: &[Outline], samples: &[Vec2], points: &ControlPoints, m: usize) -> Vec<FaceRest> {
    let mut faces = Vec::new();
    for (g, o) in outlines.iter().enumerate() {
        let mut index: HashMap<(u32, u32), u32> = HashMap::new();
        for r in points.rings.iter().filter(|r| r.glyph as usize == g) {
            for i in r.start..r.start + r.len {
                let p = samples[i as usize];
                index.entry((p.x.to_bits(), p.y.to_bits())).or_insert(i);
            }
        }
        let mesh = Mesh::of_outline_filled(o, m);
        let map: Vec<Option<u32>> =
            mesh.vertices.iter().map(|p| index.get(&(p.x.to_bits(), p.y.to_bits())).copied()).collect();
        for f in &mesh.faces {
            let Some(idx) = f.iter().map(|&v| map[v as usize]).collect::<Option<Vec<u32>>>() else { continue };
            if let Some(fr) = FaceRest::new([idx[0], idx[1], idx[2]], samples) {
                faces.push(fr);
            }
        }
    }
    faces
}

/// The key checkpoints are ordered by: the ranking key with the outlines'
/// flaws (`cull::flawed`), so a crossing-free state wins over any with a
/// crossing, and one whose neighbours are apart over any where they touch.
pub(super) fn rank(c: &Checkpoint) -> f32 {
    crate::cull::flawed(crate::cull::score_of(c.hull_iou, c.legibility, c.widest), c.intersections, c.min_gap)
}
