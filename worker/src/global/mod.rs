//! The global level: many fast candidates, each fitting the word to the
//! mask's silhouette by translation, scale and Coons-lattice deformation
//! under `L_glob = L_fill + λ_ord L_ord + λ_pix L_pix + λ_Jac L_Jac + L_bounds`
//! `+ λ_up L_up + λ_size L_size + λ_asp L_asp`
//! (the paper's 2, 0.002 and 0.02 are [`crate::loss::GlobalWeights::paper`]; the defaults
//! differ, see `docs/method.md`).

mod deform;
mod layout;
mod pieces;
mod problem;
mod units;

pub use deform::{Bound, Deformation, LearningRates};
pub use layout::{LayoutSettings, Placement, Row, candidate_rows, placements};
pub use pieces::{MIN_SHARE_OF_A_GLYPH, PiecePlan, plan};
pub use problem::Problem;

use crate::candidate::{Candidate, Progress};
use crate::loss::GlobalWeights;
use crate::mask::Mask;
use crate::render::Backend;
use crate::text::ShapedWord;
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
    /// Every this many iterations (and at the end) the outlines are scored by
    /// the ranking key (`cull::score_of`: hull IoU and the word's legibility)
    /// and the best state is the candidate, so the fill's last pulls cannot
    /// trade the word away where an earlier state read (0: the last iterate).
    pub check_every: u32,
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
            lattice_noise: 4.0,
            backend: Backend::Cpu,
        }
    }
}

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
