//! Jobs as clients see them: the spec they submit and the view they poll.

use serde::{Deserialize, Serialize};

/// Bounds on a [`JobSpec`], enforced by the server at submit time.
pub mod bounds {
    /// Candidates (K) per job.
    pub const CANDIDATES: std::ops::RangeInclusive<u32> = 1..=64;
    /// Global iterations per candidate, when a job overrides the engine default.
    pub const ITERATIONS: std::ops::RangeInclusive<u32> = 10..=2000;
    /// Default K and N.
    pub const DEFAULT_CANDIDATES: u32 = 16;
    pub const DEFAULT_TOP: u32 = 4;
    /// Largest first seed (seeds stay exact in every store's integer column).
    pub const MAX_SEED: u64 = 1 << 40;
}

/// What a client submits (`POST /v1/jobs`, JSON body or the `spec` part of a multipart
/// body whose `mask` part is the image). Unknown fields are refused so typos surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct JobSpec {
    /// The word to deform (1..=12 characters).
    pub word: String,
    /// A built-in shape's name, synonym or emoji (`GET /v1/shapes`). Exactly one of
    /// `shape`, `concept` and an uploaded mask must be given.
    #[serde(default)]
    pub shape: Option<String>,
    /// Free text naming what the word means ("teapot", "a red fox", "狐狸"): the best
    /// match among the built-in shapes' names and keywords (`GET /v1/shapes?q=`) is used,
    /// and the job's `mask` says which (`shape:NAME`). No match is a 422 listing close names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub concept: Option<String>,
    /// The word's script (latin, chinese, japanese, korean, arabic, other); detected
    /// when absent.
    #[serde(default)]
    pub script: Option<String>,
    /// An installed font's name (`GET /v1/fonts`); the script's default when absent.
    #[serde(default)]
    pub font: Option<String>,
    /// K: global candidates, seeds `seed..seed + K`.
    #[serde(default = "default_candidates")]
    pub candidates: u32,
    /// The first candidate's seed (0 when absent): another seed gives other candidates
    /// for the same word and shape.
    #[serde(default)]
    pub seed: u64,
    /// N: how many of the best candidates go on to local refinement and are returned.
    #[serde(default = "default_top")]
    pub top: u32,
    /// Global iterations per candidate (engine default when absent).
    #[serde(default)]
    pub iterations: Option<u32>,
    /// Run the local level on the top N (when the engine has it).
    #[serde(default = "default_true")]
    pub refine: bool,
}

fn default_candidates() -> u32 {
    bounds::DEFAULT_CANDIDATES
}
fn default_top() -> u32 {
    bounds::DEFAULT_TOP
}
fn default_true() -> bool {
    true
}

/// The lifecycle: `queued → global → culling → local → succeeded | failed | cancelled`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    Queued,
    Global,
    Culling,
    Local,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobState {
    pub const ALL: [JobState; 7] = [
        JobState::Queued,
        JobState::Global,
        JobState::Culling,
        JobState::Local,
        JobState::Succeeded,
        JobState::Failed,
        JobState::Cancelled,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Global => "global",
            JobState::Culling => "culling",
            JobState::Local => "local",
            JobState::Succeeded => "succeeded",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// Finished: nothing will change any more.
    pub fn is_terminal(self) -> bool {
        matches!(self, JobState::Succeeded | JobState::Failed | JobState::Cancelled)
    }
}

/// Whether the local level ran, and if not, why: said explicitly, never pretended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum LocalStatus {
    /// Local tasks will run (or are running) after culling.
    Pending,
    /// The results are locally refined.
    Done,
    /// The job asked for no refinement (`refine: false`).
    Skipped,
    /// The engine had no local level: results are the culled global candidates. Only
    /// jobs finished by such a build carry it; it stays so their views still read.
    Unavailable,
}

impl LocalStatus {
    pub const ALL: [LocalStatus; 4] =
        [LocalStatus::Pending, LocalStatus::Done, LocalStatus::Skipped, LocalStatus::Unavailable];

    pub fn as_str(self) -> &'static str {
        match self {
            LocalStatus::Pending => "pending",
            LocalStatus::Done => "done",
            LocalStatus::Skipped => "skipped",
            LocalStatus::Unavailable => "unavailable",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

/// Task counts of one kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Counts {
    pub total: u32,
    pub queued: u32,
    pub running: u32,
    pub done: u32,
    /// Failed past retries.
    pub failed: u32,
    /// Revoked by a cancel (or by the job failing at once); they count towards the
    /// job's progress only by the iterations they ran.
    #[serde(default)]
    pub cancelled: u32,
}

/// Progress of a job, per task kind, plus the iteration fraction of running work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Progress {
    pub global: Counts,
    pub local: Counts,
    /// 0..=1 over all of the job's tasks, counting running ones by iterations done.
    pub fraction: f32,
}

/// Where to fetch one result or candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Links {
    pub svg: String,
    pub png: String,
    pub json: String,
}

/// What a candidate scored: enough to rank and display without its geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct CandidateSummary {
    pub seed: u64,
    /// Concave-hull IoU with the mask (recognizability, shown; not the ranking key).
    pub hull_iou: f32,
    /// The ranking key, defined by the engine (higher is better): the server culls
    /// global candidates and ranks results by it, ties by seed.
    pub score: f32,
    /// The word's legibility as the ranking read it: the recognizer's per-character
    /// likelihood of the word on its text line, 0..=1. The score falls below `hull_iou`
    /// where this falls short of the engine's floor. Absent where no recognizer reads the
    /// script (the score is then shape alone) or the worker predates it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legibility: Option<f32>,
    /// The largest factor by which a glyph grew wider or narrower for its height than the
    /// font's (1 when none did). The score falls below `hull_iou` by the log of its excess
    /// over the engine's free factor (2). Absent where the worker predates it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub widest: Option<f32>,
    /// The largest slant, degrees, of a glyph's verticals or horizontals from the page's
    /// axes (a turn leans both, a shear one). The score falls below `hull_iou` by its
    /// excess over the engine's free lean (15°), in radians. Absent where the worker
    /// predates it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lean: Option<f32>,
    /// The last total loss of the stage that produced it, when known.
    #[serde(default)]
    pub loss: Option<f32>,
    /// Wall time the worker spent, in milliseconds.
    #[serde(default)]
    pub elapsed_ms: u64,
    /// How the mask's pieces were used, when the mask is in several pieces or specks
    /// were dropped; absent for a one-piece mask (the word in one piece).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pieces: Option<PiecesSummary>,
}

/// A mask in several pieces, as one candidate used it: the word is laid across the pieces
/// in reading order, a glyph in one piece.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PiecesSummary {
    /// Pieces that hold glyphs.
    pub used: u32,
    /// Pieces left without a glyph: the smallest, when there are more pieces than glyphs, and
    /// any under half the mean area per glyph.
    #[serde(default)]
    pub left_out: u32,
    /// Specks of the uploaded image (pieces under 2% of the object's ink) dropped when the
    /// server binarised it at submit (the task tells the worker; `MaskRef::Stored`).
    #[serde(default)]
    pub dropped_specks: u32,
}

/// One ranked result (after local refinement, or the culled global candidate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ResultView {
    /// 1 = best.
    pub rank: u32,
    /// Which level produced this geometry.
    pub level: crate::TaskKind,
    #[serde(flatten)]
    pub summary: CandidateSummary,
    pub links: Links,
}

/// A global candidate as it arrived, before culling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct CandidateView {
    #[serde(flatten)]
    pub summary: CandidateSummary,
    pub links: Links,
}

/// The job as a client sees it (`GET /v1/jobs/{id}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobView {
    pub id: String,
    pub state: JobState,
    pub word: String,
    /// `shape:NAME` (for a `concept` job, the shape it matched) or `upload`.
    pub mask: String,
    pub candidates: u32,
    pub top: u32,
    pub local: LocalStatus,
    pub progress: Progress,
    /// Ranked results, once the job has succeeded.
    pub results: Vec<ResultView>,
    /// Global candidates as they arrive.
    pub global_candidates: Vec<CandidateView>,
    /// Why it failed, when it did.
    #[serde(default)]
    pub error: Option<crate::ErrorDetail>,
    /// Unix milliseconds.
    pub created_at: i64,
    pub updated_at: i64,
    #[serde(default)]
    pub finished_at: Option<i64>,
    /// The mask as used, as PNG.
    pub mask_url: String,
    /// The SSE stream of this job's events.
    pub events_url: String,
}

/// One page of `GET /v1/jobs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobList {
    pub jobs: Vec<JobView>,
    /// Pass as `cursor` for the next page; absent on the last.
    #[serde(default)]
    pub next_cursor: Option<String>,
}

/// One server-sent event's data (`GET /v1/jobs/{id}/events`); the SSE event name is
/// the variant's `type`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum JobEvent {
    State {
        state: JobState,
        #[serde(default)]
        message: Option<String>,
    },
    Progress {
        progress: Progress,
    },
    Candidate {
        candidate: CandidateView,
    },
    Result {
        result: ResultView,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_minimal_spec_takes_the_defaults() {
        let s: JobSpec = serde_json::from_str(r#"{"word":"SHARK","shape":"shark"}"#).unwrap();
        assert_eq!((s.candidates, s.top, s.refine, s.iterations), (16, 4, true, None));
    }

    #[test]
    fn unknown_fields_and_wrong_types_are_refused() {
        assert!(serde_json::from_str::<JobSpec>(r#"{"word":"SHARK","colour":"red"}"#).is_err());
        assert!(serde_json::from_str::<JobSpec>(r#"{"word":"SHARK","candidates":-1}"#).is_err());
    }

    #[test]
    fn states_round_trip() {
        for s in JobState::ALL {
            assert_eq!(JobState::parse(s.as_str()), Some(s));
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
        assert!(JobState::Cancelled.is_terminal() && !JobState::Culling.is_terminal());
        for l in LocalStatus::ALL {
            assert_eq!(LocalStatus::parse(l.as_str()), Some(l));
            assert_eq!(serde_json::to_value(l).unwrap(), l.as_str());
        }
        assert_eq!(LocalStatus::parse("Pending"), None);
    }
}
