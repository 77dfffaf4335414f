//! What clients read of jobs: one job's view (state, progress, ranked results) and
//! pages of them, each assembled from the job row and its task rows.

use mst_proto::{
    CandidateSummary, CandidateView, Counts, ErrorCode, ErrorDetail, JobState, JobView, Links, LocalStatus,
    PiecesSummary, Progress, ResultView, TaskKind,
};
use sqlx::Row;
use sqlx::any::AnyRow;

use super::{Store, decode};
use crate::lifecycle::TaskState;

macro_rules! job_cols {
    () => {
        "j.id, j.user_id, j.state, j.word, j.mask, j.candidates, j.top_n, j.local_tasks, j.local_status, j.results_level, \
         j.error_code, j.error_message, j.created_at, j.updated_at, j.finished_at"
    };
}
fn links(kind: &str, job: &str, n: impl std::fmt::Display) -> Links {
    Links {
        svg: format!("/v1/jobs/{job}/{kind}/{n}.svg"),
        png: format!("/v1/jobs/{job}/{kind}/{n}.png"),
        json: format!("/v1/jobs/{job}/{kind}/{n}.json"),
    }
}

/// The candidate view of a done global task (also used in events).
pub fn candidate_view(job: &str, s: CandidateSummary) -> CandidateView {
    CandidateView { links: links("candidates", job, s.seed), summary: s }
}

pub fn result_view(job: &str, rank: u32, level: TaskKind, s: CandidateSummary) -> ResultView {
    ResultView { rank, level, links: links("results", job, rank), summary: s }
}

/// The level a succeeded job's results come from (set when it succeeded).
pub(super) fn results_level(raw: Option<&str>) -> sqlx::Result<TaskKind> {
    decode("results level", raw.unwrap_or("(none)"), TaskKind::parse)
}

struct TaskBrief {
    kind: TaskKind,
    state: TaskState,
    iter: i64,
    total: i64,
    summary: Option<CandidateSummary>,
}

/// Task columns of a job view, aliased so they can ride on a join with `jobs`.
macro_rules! task_cols {
    () => {
        "t.kind AS t_kind, t.seed AS t_seed, t.state AS t_state, t.progress_iter AS t_iter, \
         t.progress_total AS t_total, t.hull_iou AS t_hull, t.score AS t_score, t.loss AS t_loss, \
         t.elapsed_ms AS t_elapsed, t.pieces AS t_pieces, t.legibility AS t_legibility, t.widest AS t_widest, \
         t.lean AS t_lean"
    };
}

fn summary_of(r: &AnyRow) -> Option<CandidateSummary> {
    let hull: Option<f64> = r.get("t_hull");
    let score: Option<f64> = r.get("t_score");
    Some(CandidateSummary {
        seed: r.get::<i64, _>("t_seed") as u64,
        hull_iou: hull? as f32,
        score: score? as f32,
        legibility: r.get::<Option<f64>, _>("t_legibility").map(|l| l as f32),
        widest: r.get::<Option<f64>, _>("t_widest").map(|w| w as f32),
        lean: r.get::<Option<f64>, _>("t_lean").map(|l| l as f32),
        loss: r.get::<Option<f64>, _>("t_loss").map(|l| l as f32),
        elapsed_ms: r.get::<Option<i64>, _>("t_elapsed").unwrap_or(0).max(0) as u64,
        pieces: pieces_of(r.get("t_pieces")),
    })
}

/// The stored `tasks.pieces` (JSON, NULL when the mask was one piece with nothing dropped).
pub(super) fn pieces_of(column: Option<&str>) -> Option<PiecesSummary> {
    serde_json::from_str(column?).ok()
}

/// A task brief from a row carrying [`task_cols`] (None for a job with no tasks).
fn brief_of(r: &AnyRow) -> sqlx::Result<Option<TaskBrief>> {
    let Some(state) = r.get::<Option<&str>, _>("t_state") else { return Ok(None) };
    let state = decode("task state", state, TaskState::parse)?;
    Ok(Some(TaskBrief {
        kind: decode("task kind", r.get("t_kind"), TaskKind::parse)?,
        iter: r.get("t_iter"),
        total: r.get("t_total"),
        summary: if state == TaskState::Done { summary_of(r) } else { None },
        state,
    }))
}

fn briefs(rows: &[AnyRow]) -> sqlx::Result<Vec<TaskBrief>> {
    rows.iter().filter_map(|r| brief_of(r).transpose()).collect()
}
impl Store {
    /// The job as its owner sees it; `None` if absent or not `user`'s (`None` user: any).
    pub async fn job_view(&self, id: &str, user: Option<&str>) -> sqlx::Result<Option<JobView>> {
        // One round trip: the job row joined with its (at most 64 + 64) tasks.
        let rows = sqlx::query(concat!(
            "SELECT ",
            job_cols!(),
            ", ",
            task_cols!(),
            " FROM jobs j LEFT JOIN tasks t ON t.job_id = j.id AND t.state <> 'queued' WHERE j.id = $1"
        ))
        .bind(id)
        .fetch_all(&self.read)
        .await?;
        let Some(row) = rows.first() else { return Ok(None) };
        if user.is_some_and(|u| u != row.get::<&str, _>("user_id")) {
            return Ok(None);
        }
        Ok(Some(view_from(row, briefs(&rows)?)?))
    }

    async fn view_of(&self, row: &AnyRow) -> sqlx::Result<JobView> {
        let id: String = row.get("id");
        let rows =
            sqlx::query(concat!("SELECT ", task_cols!(), " FROM tasks t WHERE t.job_id = $1 AND t.state <> 'queued'"))
                .bind(&id)
                .fetch_all(&self.read)
                .await?;
        view_from(row, briefs(&rows)?)
    }

    /// One page of `user`'s jobs (a user id or name; `None`: everyone's), newest first;
    /// `before` is the cursor (a job id).
    pub async fn list_jobs(
        &self,
        user: Option<&str>,
        state: Option<JobState>,
        before: Option<&str>,
        limit: u32,
    ) -> sqlx::Result<(Vec<JobView>, Option<String>)> {
        let rows = sqlx::query(concat!(
            "SELECT ",
            job_cols!(),
            " FROM jobs j WHERE ($1 IS NULL OR j.user_id = $1 OR j.user_id = (SELECT id FROM users WHERE name = $1)) \
             AND ($2 IS NULL OR j.state = $2) \
             AND ($3 IS NULL OR j.id < $3) ORDER BY j.id DESC LIMIT $4"
        ))
        .bind(user)
        .bind(state.map(|s| s.as_str()))
        .bind(before)
        .bind(limit as i64 + 1)
        .fetch_all(&self.read)
        .await?;
        let more = rows.len() > limit as usize;
        let mut jobs = Vec::with_capacity(rows.len().min(limit as usize));
        for row in rows.iter().take(limit as usize) {
            jobs.push(self.view_of(row).await?);
        }
        let next = if more { jobs.last().map(|j| j.id.clone()) } else { None };
        Ok((jobs, next))
    }
}

/// Assembles the client's view from the job row and its task briefs.
fn view_from(row: &AnyRow, tasks: Vec<TaskBrief>) -> sqlx::Result<JobView> {
    let id: String = row.get("id");
    let state = decode("job state", row.get("state"), JobState::parse)?;
    let local = decode("local status", row.get("local_status"), LocalStatus::parse)?;
    let k = row.get::<i64, _>("candidates") as u32;
    let top = row.get::<i64, _>("top_n") as u32;

    // Only non-queued tasks are read: the queued ones are the rest of the totals.
    let mut progress = Progress::default();
    progress.global.total = k;
    progress.local.total = row.get::<i64, _>("local_tasks") as u32;
    let mut units = 0.0f64;
    for t in &tasks {
        let c: &mut Counts = match t.kind {
            TaskKind::Local => &mut progress.local,
            TaskKind::Global => &mut progress.global,
        };
        match t.state {
            TaskState::Queued => {}
            TaskState::Leased => {
                c.running += 1;
                if t.total > 0 {
                    units += (t.iter as f64 / t.total as f64).min(1.0);
                }
            }
            TaskState::Done => {
                c.done += 1;
                units += 1.0
            }
            TaskState::Failed => {
                c.failed += 1;
                units += 1.0
            }
            // Revoked: only the iterations it ran before were done.
            TaskState::Cancelled => {
                c.cancelled += 1;
                if t.total > 0 {
                    units += (t.iter as f64 / t.total as f64).min(1.0);
                }
            }
        }
    }
    for c in [&mut progress.global, &mut progress.local] {
        c.queued = c.total.saturating_sub(c.running + c.done + c.failed + c.cancelled);
    }
    let expected = k + if matches!(local, LocalStatus::Pending | LocalStatus::Done) { top.min(k) } else { 0 };
    progress.fraction =
        if state == JobState::Succeeded { 1.0 } else { (units / expected.max(1) as f64).min(1.0) as f32 };

    let mut globals: Vec<CandidateSummary> =
        tasks.iter().filter(|t| t.kind == TaskKind::Global).filter_map(|t| t.summary.clone()).collect();
    globals.sort_by_key(|s| s.seed);
    let mut results = Vec::new();
    if state == JobState::Succeeded {
        let level = results_level(row.get("results_level"))?;
        let mut ranked: Vec<CandidateSummary> =
            tasks.iter().filter(|t| t.kind == level).filter_map(|t| t.summary.clone()).collect();
        ranked.sort_by(crate::ranking::cmp);
        ranked.truncate(top as usize);
        results = ranked.into_iter().enumerate().map(|(i, s)| result_view(&id, i as u32 + 1, level, s)).collect();
    }
    let error = row.get::<Option<String>, _>("error_code").map(|code| ErrorDetail {
        code: serde_json::from_value(serde_json::Value::String(code)).unwrap_or(ErrorCode::Internal),
        message: row.get::<Option<String>, _>("error_message").unwrap_or_default(),
    });
    Ok(JobView {
        state,
        word: row.get("word"),
        mask: row.get("mask"),
        candidates: k,
        top,
        local,
        progress,
        results,
        global_candidates: globals.into_iter().map(|s| candidate_view(&id, s)).collect(),
        error,
        created_at: row.get("created_at"),
        updated_at: row.get("updated_at"),
        finished_at: row.get("finished_at"),
        mask_url: format!("/v1/jobs/{id}/mask.png"),
        events_url: format!("/v1/jobs/{id}/events"),
        id,
    })
}
