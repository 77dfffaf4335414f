//! The global level: many fast candidates, each fitting the word to the
//! mask's silhouette by translation, scale and Coons-lattice deformation
//! under `L_glob = L_fill + λ_ord L_ord + λ_pix L_pix + λ_Jac L_Jac + L_bounds`
//! `+ λ_up L_up + λ_size L_size + λ_asp L_asp`
//! (the paper's 2, 0.002 and 0.02 are [`crate::loss::GlobalWeights::paper`]; the defaults
//! differ, see `docs/method.md`).

mod deform;
mod layout;
mod lines;
mod pieces;
mod placement;
mod problem;
mod start;
mod units;

pub use deform::{Bound, Deformation, LearningRates};
pub use layout::{
    Jitter, LayoutSettings, Placement, Row, WORD_SPACE_EM, candidate_rows, horizontal_row, placements,
    relative_stretch_for,
};
pub use lines::{LINES_MARGIN, MAX_LINES, line_breaks, min_per_line};
pub use pieces::{MIN_SHARE_OF_A_GLYPH, PiecePlan, plan};
pub use placement::{PlacementLimits, place_on_hull, placement_aspect, placement_evaluations};
pub use problem::Problem;

use crate::candidate::{Candidate, Progress};
use crate::loss::GlobalWeights;
use crate::mask::Mask;
use crate::render::Backend;
use crate::text::{Script, ShapedWord};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// Settings of one global run. The defaults are not the paper's: stronger
/// uniformity, overlap and Jacobian weights, area bounds, the Jacobian over
/// counters and gaps, a chosen row (see `docs/method.md`, "Where this project
/// departs from the paper").
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct GlobalSettings {
    pub iterations: u32,
    /// Side of the square canvas the optimisation renders at.
    pub resolution: u32,
    pub weights: GlobalWeights,
    pub rates: LearningRates,
    pub layout: LayoutSettings,
    /// Words longer than this bind adjacent glyphs into shared lattices.
    pub group_above: usize,
    /// Record the loss terms every this many iterations.
    pub record_every: u32,
    /// Per-candidate noise on the lattice control points, in pixels at 256².
    pub lattice_noise: f32,
    /// Measure the Jacobian over counters and gaps too, not only the ink.
    pub mesh_gaps: bool,
    /// The share of candidates (by seed, see [`GlobalSettings::for_candidate`])
    /// that start gently; None takes the script's default, [`gentle_share`].
    pub gentle_share: Option<f32>,
    /// How much a gentle start stretches a glyph across the row at most (the
    /// others: `layout.max_stretch`).
    pub gentle_stretch: f32,
    /// The aspect term's weight, at least, in a gentle start: the glyph is
    /// held near the font's proportions as the fill pulls.
    pub gentle_aspect: f32,
    /// Every this many iterations (and at the end) the outlines are scored by
    /// the ranking key (`cull::score_of`: hull IoU and the word's legibility)
    /// and the best state is the candidate, so the fill's last pulls cannot
    /// trade the word away where an earlier state read (0: the last iterate).
    pub check_every: u32,
    /// The finished word's move and scale to where its hull fits the mask best.
    pub placement: PlacementLimits,
    /// The renderer this process runs on: the worker's choice, never a
    /// job's, so it does not travel with the settings.
    #[serde(skip)]
    pub backend: Backend,
}

impl Default for GlobalSettings {
    fn default() -> Self {
        GlobalSettings {
            iterations: 500,
            resolution: 256,
            weights: GlobalWeights::default(),
            rates: LearningRates::default(),
            layout: LayoutSettings::default(),
            group_above: 6,
            record_every: 5,
            mesh_gaps: true,
            check_every: 100,
            gentle_share: None,
            gentle_stretch: 1.25,
            gentle_aspect: 3.0,
            lattice_noise: 4.0,
            placement: PlacementLimits::default(),
            backend: Backend::Cpu,
        }
    }
}

/// The share of candidates that start gently, by script: all of them for
/// Korean and Arabic, none elsewhere. The stretched start fills the object
/// better and reads worse. Korean and Arabic have no reader in the ranking to
/// catch it, and started gently they read better by tesseract (full default
/// eval: character accuracy 0.06 -> 0.22) for 0.02 hull IoU on Korean and
/// none on Arabic. Latin, Chinese and Japanese are read back by the ranking;
/// half of their candidates started gently lost hull IoU (0.750 -> 0.745 with
/// Korean and Arabic) and tesseract read them worse (see `docs/method.md`).
pub fn gentle_share(script: Script) -> f32 {
    match script {
        Script::Korean | Script::Arabic => 1.0,
        _ => 0.0,
    }
}

impl GlobalSettings {
    /// The settings candidate `seed` of a `script` word runs with: the gentle
    /// start for a share of the seeds (spread by the golden ratio, so any K
    /// consecutive seeds get about that share; seed 0 is gentle whenever the
    /// share is above 0), else these settings as they are.
    pub fn for_candidate(&self, script: Script, seed: u64) -> GlobalSettings {
        let mut s = self.clone();
        s.weights.cells = Some(s.weights.cells.unwrap_or_else(|| crate::loss::cell_weight(script)));
        s.weights.tone = Some(s.weights.tone.unwrap_or_else(|| crate::loss::tone_weight(script)));
        let (upright, upright_free_deg) = crate::loss::upright_weight(script);
        s.weights.upright = Some(s.weights.upright.unwrap_or(upright));
        s.weights.upright_free_deg = Some(s.weights.upright_free_deg.unwrap_or(upright_free_deg));
        s.placement.evaluations = Some(s.placement.evaluations.unwrap_or_else(|| placement_evaluations(script)));
        s.placement.aspect = Some(s.placement.aspect.unwrap_or_else(|| placement_aspect(script)));
        if self.starts_gently(script, seed) {
            s.layout.max_stretch = s.layout.max_stretch.min(s.gentle_stretch.max(1.0));
            s.weights.aspect = s.weights.aspect.max(s.gentle_aspect);
        }
        s
    }

    /// Whether candidate `seed` of a `script` word starts gently.
    pub fn starts_gently(&self, script: Script, seed: u64) -> bool {
        let share = self.gentle_share.unwrap_or_else(|| gentle_share(script));
        share > 0.0 && ((seed as f64 * 0.618_033_988_75).fract() as f32) < share
    }
}

/// Ink past the canvas's edge by more than this, pixels at 256², brings the
/// finished word back onto the canvas ([`crate::geom::onto_canvas`]).
pub const CANVAS_SLACK_PX: f32 = 0.5;

/// The caller asked the run to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the run was cancelled")]
pub struct Cancelled;

/// One candidate per seed, stepped in lockstep on `gpu`: each iteration
/// draws every candidate in one GPU submission and differentiates them in
/// another (see [`Problem::step_lockstep`]), so a GPU takes a whole batch of
/// candidates where one candidate would leave it idle. The same candidates
/// as [`run`] on the wgpu backend; a failing GPU hands them to the CPU.
/// `on_progress` sees the mean loss.
pub fn run_lockstep(
    word: &ShapedWord,
    mask: &Mask,
    settings: &GlobalSettings,
    seeds: &[u64],
    gpu: std::sync::Arc<crate::render::gpu::Gpu>,
    on_progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Vec<Candidate>, Cancelled> {
    // The problems keep their rasters on the CPU; the batch draws into them.
    let own = GlobalSettings { backend: Backend::Cpu, ..settings.clone() };
    let mut problems: Vec<Problem> = seeds.iter().map(|&s| Problem::new(word, mask, &own, s)).collect();
    let label = gpu.label();
    let mut batch = mask.size.is_multiple_of(4).then(|| crate::render::gpu::GpuBatch::new(gpu));
    for it in 0..settings.iterations {
        let losses = Problem::step_lockstep(&mut problems, &mut batch, it);
        let loss = losses.iter().sum::<f32>() / losses.len().max(1) as f32;
        if on_progress(Progress { iteration: it + 1, total: settings.iterations, loss }).is_break() {
            return Err(Cancelled);
        }
    }
    let n = problems.len();
    Ok(problems
        .into_iter()
        .map(|mut p| {
            p.ran_in_lockstep(&label, n);
            p.finish()
        })
        .collect())
}

/// One candidate for `word` in `mask`, varied by `seed` (layout jitter,
/// lattice noise, grouping). `mask` must be at `settings.resolution`.
pub fn run(
    word: &ShapedWord,
    mask: &Mask,
    settings: &GlobalSettings,
    seed: u64,
    on_progress: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<Candidate, Cancelled> {
    let mut problem = Problem::new(word, mask, settings, seed);
    for it in 0..settings.iterations {
        let loss = problem.step(it);
        if on_progress(Progress { iteration: it + 1, total: settings.iterations, loss }).is_break() {
            return Err(Cancelled);
        }
    }
    Ok(problem.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_share_of_the_candidates_starts_gently() {
        let s = GlobalSettings::default();
        let gentle = |s: &GlobalSettings, script, seeds: std::ops::Range<u64>| {
            seeds.filter(|&k| s.starts_gently(script, k)).count()
        };
        assert_eq!(gentle(&s, Script::Korean, 0..32), 32);
        assert_eq!(gentle(&s, Script::Arabic, 0..32), 32);
        assert_eq!(gentle(&s, Script::Latin, 0..32), 0);
        let half = GlobalSettings { gentle_share: Some(0.5), ..GlobalSettings::default() };
        assert_eq!(gentle(&half, Script::Latin, 0..32), 16, "half of a job's 32 candidates");
        for first in 0..24 {
            let n = gentle(&half, Script::Japanese, first..first + 8);
            assert!((3..=5).contains(&n), "any 8 consecutive seeds get about half: {n} from {first}");
        }
        let (calm, plain) = (s.for_candidate(Script::Korean, 1), s.for_candidate(Script::Latin, 1));
        assert_eq!((calm.layout.max_stretch, calm.weights.aspect), (1.25, 3.0));
        assert_eq!((plain.layout.max_stretch, plain.weights.aspect), (s.layout.max_stretch, s.weights.aspect));
        let off = GlobalSettings { gentle_share: Some(0.0), ..GlobalSettings::default() };
        assert!((0..32).all(|k| !off.starts_gently(Script::Korean, k)), "a share of 0 turns it off");
    }

    #[test]
    fn per_script_weights_apply_unless_set() {
        let s = GlobalSettings::default();
        let up = |s: &GlobalSettings, script| {
            let w = s.for_candidate(script, 3).weights;
            (w.upright, w.upright_free_deg, w.cells, w.tone)
        };
        assert_eq!(up(&s, Script::Korean), (Some(20.0), Some(5.0), Some(0.0), Some(10.0)));
        assert_eq!(up(&s, Script::Arabic).3, Some(10.0));
        assert_eq!(up(&s, Script::Latin), (Some(2.0), Some(15.0), Some(30.0), Some(0.0)));
        let mut set = GlobalSettings::default();
        set.weights.upright = Some(7.0);
        set.weights.cells = Some(1.0);
        set.weights.tone = Some(0.0);
        assert_eq!(
            up(&set, Script::Korean),
            (Some(7.0), Some(5.0), Some(1.0), Some(0.0)),
            "what a caller sets is kept"
        );
    }

    #[test]
    fn per_script_placement_applies_unless_set() {
        let place = |s: &GlobalSettings, script| {
            let p = s.for_candidate(script, 3).placement;
            (p.evaluations, p.aspect)
        };
        let s = GlobalSettings::default();
        assert_eq!(place(&s, Script::Arabic), (Some(80), Some(0.3)));
        assert_eq!(place(&s, Script::Latin), (Some(60), Some(0.0)));
        assert_eq!(place(&s, Script::Korean), (Some(0), Some(0.0)));
        let mut set = GlobalSettings::default();
        set.placement.aspect = Some(0.0);
        assert_eq!(place(&set, Script::Arabic), (Some(80), Some(0.0)), "what a caller sets is kept");
    }

    /// 낙타 on the camel: at the other scripts' upright weight the syllables
    /// lean into the humps; at Korean's they stay near the page's vertical.
    #[test]
    fn korean_syllables_stay_upright() {
        let word = crate::text::shape_word("낙타", None, &crate::text::FontRequest::Default).unwrap();
        let mask = Mask::builtin("camel", 256).unwrap();
        let tilt = |s: &GlobalSettings, seed| {
            let c = run(&word, &mask, s, seed, &mut |_| ControlFlow::Continue(())).unwrap();
            c.report.tilts.iter().fold(0.0f32, |m, t| m.max(t.abs()))
        };
        // The upright term alone: the tone term (on for Korean) keeps them near upright too
        // (1.8° at seed 1 with the loose upright weight).
        let mut held = GlobalSettings::default();
        held.weights.tone = Some(0.0);
        let mut loose = held.clone();
        (loose.weights.upright, loose.weights.upright_free_deg) = (Some(2.0), Some(15.0));
        for seed in [1, 3] {
            let (a, b) = (tilt(&loose, seed), tilt(&held, seed));
            // Measured 13.5° -> 6.0° (seed 1) and 17.3° -> 6.2° (seed 3).
            assert!(a > 10.0 && b < 8.0, "seed {seed}: largest tilt {a:.1}° -> {b:.1}°");
        }
    }
}
