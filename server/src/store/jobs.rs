//! Jobs: views, listing, cancel (submission is in [`super::submit`]).

use mst_proto::{
    CandidateSummary, CandidateView, Counts, ErrorCode, ErrorDetail, JobEvent, JobSpec, JobState, JobView, Links,
    LocalStatus, PiecesSummary, Progress, ResultView, TaskKind,
};
use sqlx::Row;
use sqlx::sqlite::SqliteRow;

use super::{Store, Tx, decode, events, now_ms};
use crate::lifecycle::TaskState;

/// A validated submission, ready to insert.
pub struct NewJob {
    pub id: String,
    pub user_id: String,
    pub spec: JobSpec,
    /// `shape:NAME` or `upload`.
    pub mask: String,
    /// What was validated: the input workers are handed.
    pub input: super::input::InputRecord,
    /// An upload as binarised at submit: `(canvas size, PNG)` per level's size.
    pub masks: Vec<(u32, Vec<u8>)>,
    pub local: LocalStatus,
    pub idem_key: Option<String>,
    pub spec_hash: String,
    /// Per-user cap on jobs in flight.
    pub inflight_cap: i64,
}

pub enum Submitted {
    Created(String),
    /// The same Idempotency-Key and body were seen before: this is that job.
    Existing(String),
    /// The same Idempotency-Key came with a different body.
    Conflict,
    /// The user has `inflight_cap` jobs in flight.
    TooMany,
}

pub enum Cancelled {
    Done,
    NotFound,
    AlreadyFinished(JobState),
}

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
         t.elapsed_ms AS t_elapsed, t.pieces AS t_pieces"
    };
}

fn summary_of(r: &SqliteRow) -> Option<CandidateSummary> {
    let hull: Option<f64> = r.get("t_hull");
    let score: Option<f64> = r.get("t_score");
    Some(CandidateSummary {
        seed: r.get::<i64, _>("t_seed") as u64,
        hull_iou: hull? as f32,
        score: score? as f32,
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
fn brief_of(r: &SqliteRow) -> sqlx::Result<Option<TaskBrief>> {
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

fn briefs(rows: &[SqliteRow]) -> sqlx::Result<Vec<TaskBrief>> {
    rows.iter().filter_map(|r| brief_of(r).transpose()).collect()
}

impl Store {
    pub(super) async fn by_idem_key(&self, user: &str, key: &str, hash: &str) -> sqlx::Result<Option<Submitted>> {
        let row = sqlx::query("SELECT id, spec_hash FROM jobs WHERE user_id = $1 AND idem_key = $2")
            .bind(user)
            .bind(key)
            .fetch_optional(&self.write)
            .await?;
        Ok(row.map(|r| {
            if r.get::<Option<String>, _>("spec_hash").as_deref() == Some(hash) {
                Submitted::Existing(r.get("id"))
            } else {
                Submitted::Conflict
            }
        }))
    }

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

    async fn view_of(&self, row: &SqliteRow) -> sqlx::Result<JobView> {
        let id: String = row.get("id");
        let rows =
            sqlx::query(concat!("SELECT ", task_cols!(), " FROM tasks t WHERE t.job_id = $1 AND t.state <> 'queued'"))
                .bind(&id)
                .fetch_all(&self.read)
                .await?;
        view_from(row, briefs(&rows)?)
    }
}

/// Assembles the client's view from the job row and its task briefs.
fn view_from(row: &SqliteRow, tasks: Vec<TaskBrief>) -> sqlx::Result<JobView> {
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

impl Store {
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

    /// The stored spec and owner of a job (for workers and downloads).
    pub async fn job_spec(&self, id: &str) -> sqlx::Result<Option<(String, JobSpec, String)>> {
        let row = sqlx::query("SELECT user_id, spec, mask FROM jobs WHERE id = $1")
            .bind(id)
            .fetch_optional(&self.read)
            .await?;
        Ok(row.and_then(|r| {
            let spec: JobSpec = serde_json::from_str(r.get::<&str, _>("spec")).ok()?;
            Some((r.get("user_id"), spec, r.get("mask")))
        }))
    }

    /// Cancels a job of `owner`'s (`None`: anyone's): its queued and leased tasks are
    /// revoked (a worker holding one learns on its next heartbeat).
    pub async fn cancel(&self, id: &str, owner: Option<&str>) -> sqlx::Result<(Cancelled, Option<i64>)> {
        let mut tx = self.write.begin().await?;
        let row = sqlx::query("SELECT state, user_id, created_at FROM jobs WHERE id = $1")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(row) = row else { return Ok((Cancelled::NotFound, None)) };
        let user: String = row.get("user_id");
        if owner.is_some_and(|o| o != user) {
            return Ok((Cancelled::NotFound, None));
        }
        let state = decode("job state", row.get("state"), JobState::parse)?;
        if state.is_terminal() {
            return Ok((Cancelled::AlreadyFinished(state), None));
        }
        let now = now_ms();
        sqlx::query(
            "UPDATE tasks SET state = 'cancelled', updated_at = $2 WHERE job_id = $1 AND state IN ('queued', 'leased')",
        )
        .bind(id)
        .bind(now)
        .execute(&mut *tx)
        .await?;
        finish_job(&mut tx, id, &user, JobState::Cancelled, None, None).await?;
        tx.commit().await?;
        Ok((Cancelled::Done, Some(now - row.get::<i64, _>("created_at"))))
    }
}

/// The K global task rows of a new job, in one statement.
pub(super) async fn insert_tasks(tx: &mut Tx<'_>, job: &NewJob, now: i64) -> sqlx::Result<()> {
    let k = job.spec.candidates as usize;
    let mut sql =
        String::from("INSERT INTO tasks (id, job_id, user_id, kind, seed, state, created_at, updated_at) VALUES ");
    for i in 0..k {
        if i > 0 {
            sql.push_str(", ");
        }
        let b = i * 2;
        sql.push_str(&format!("(${}, $1, $2, 'global', ${}, 'queued', $3, $3)", b + 4, b + 5));
    }
    // Built from numbers only; one cached statement per distinct K.
    let mut q = sqlx::query(sqlx::AssertSqlSafe(sql)).bind(&job.id).bind(&job.user_id).bind(now);
    for seed in (0..k as u64).map(|i| job.spec.seed + i) {
        q = q.bind(format!("{}.g{seed}", job.id)).bind(seed as i64);
    }
    q.execute(&mut **tx).await?;
    Ok(())
}

/// Moves a job to a terminal state (inside the caller's transaction): the one place that
/// frees the user's in-flight slot, so the counter can never drift.
pub async fn finish_job(
    tx: &mut Tx<'_>,
    id: &str,
    user: &str,
    state: JobState,
    error: Option<(ErrorCode, String)>,
    results_level: Option<TaskKind>,
) -> sqlx::Result<()> {
    let now = now_ms();
    let code = error.as_ref().map(|(c, _)| serde_json::to_value(c).ok().and_then(|v| v.as_str().map(String::from)));
    let changed = sqlx::query(
        "UPDATE jobs SET state = $2, finished_at = $3, updated_at = $3, error_code = $4, error_message = $5, \
         results_level = $6 WHERE id = $1 AND state NOT IN ('succeeded', 'failed', 'cancelled')",
    )
    .bind(id)
    .bind(state.as_str())
    .bind(now)
    .bind(code.flatten())
    .bind(error.as_ref().map(|(_, m)| m.clone()))
    .bind(results_level.map(TaskKind::as_str))
    .execute(&mut **tx)
    .await?
    .rows_affected();
    if changed == 1 {
        sqlx::query("UPDATE users SET inflight = inflight - 1 WHERE id = $1 AND inflight > 0")
            .bind(user)
            .execute(&mut **tx)
            .await?;
        let message = error.map(|(_, m)| m);
        events::push(tx, id, &JobEvent::State { state, message }).await?;
    }
    Ok(())
}

/// Sets a non-terminal state and records it.
pub async fn set_state(tx: &mut Tx<'_>, id: &str, state: JobState) -> sqlx::Result<()> {
    let changed = sqlx::query("UPDATE jobs SET state = $2, updated_at = $3 WHERE id = $1 AND state <> $2")
        .bind(id)
        .bind(state.as_str())
        .bind(now_ms())
        .execute(&mut **tx)
        .await?
        .rows_affected();
    if changed == 1 {
        events::push(tx, id, &JobEvent::State { state, message: None }).await?;
    }
    Ok(())
}
