//! Job advancement: the I/O around [`lifecycle::next_step`]. Reads the job and the tally
//! of its tasks, asks the state machine what to do, and applies the answer with SQL,
//! inside the caller's transaction (the one that ended the task).

use mst_proto::{CandidateSummary, ErrorCode, JobEvent, JobState, LocalStatus, TaskKind};
use sqlx::Row;

use super::job_views::result_view;
use super::jobs::{finish_job, set_state};
use super::{Store, Tx, decode, dialect, events, now_ms, with_lock};
use crate::lifecycle::{self, Job, Step, Tally, TaskState};
use crate::ranking::rank_order;

/// What happened to jobs during a call, for metrics (job latency in ms when finished).
#[derive(Default)]
pub struct Effects {
    pub finished: Vec<(JobState, i64)>,
    /// New tasks were queued (wake long-polling workers).
    pub queued: bool,
}

impl Effects {
    pub fn merge(&mut self, other: Effects) {
        self.finished.extend(other.finished);
        self.queued |= other.queued;
    }
}

impl Store {
    /// Re-checks every unfinished job that has no open task (a restart between a task's
    /// end and its job's advancement cannot happen — they share a transaction — but a
    /// sweep is cheap insurance and covers imported or hand-edited stores).
    pub async fn reconcile(&self) -> sqlx::Result<Effects> {
        let jobs: Vec<String> = sqlx::query_scalar(
            "SELECT j.id FROM jobs j WHERE j.state IN ('global', 'culling', 'local') AND NOT EXISTS \
             (SELECT 1 FROM tasks t WHERE t.job_id = j.id AND t.state IN ('queued', 'leased')) LIMIT 100",
        )
        .fetch_all(&self.read)
        .await?;
        let mut fx = Effects::default();
        for job in jobs {
            fx.merge(self.retrying(|| self.advance_alone(&job)).await?);
        }
        Ok(fx)
    }

    /// [`advance`] in a transaction of its own.
    async fn advance_alone(&self, job: &str) -> sqlx::Result<Effects> {
        let mut fx = Effects::default();
        let mut tx = self.write.begin().await?;
        advance(&mut tx, job, &mut fx).await?;
        tx.commit().await?;
        Ok(fx)
    }
}

/// Moves a job along as far as its tasks allow (see [`lifecycle::next_step`]).
pub(super) async fn advance(tx: &mut Tx<'_>, job: &str, fx: &mut Effects) -> sqlx::Result<()> {
    // Locked on PostgreSQL: two replicas ending the last two tasks of a job at once take
    // turns here, so the second's tally sees the first's task ended.
    let row = sqlx::query(with_lock!(
        dialect(tx),
        "SELECT state, user_id, top_n, local_status, created_at FROM jobs WHERE id = $1",
        " FOR UPDATE"
    ))
    .bind(job)
    .fetch_one(&mut **tx)
    .await?;
    let facts = Job {
        state: decode("job state", row.get("state"), JobState::parse)?,
        local: decode("local status", row.get("local_status"), LocalStatus::parse)?,
        top: row.get::<i64, _>("top_n") as u32,
    };
    let step = lifecycle::next_step(&facts, &tally(tx, job).await?);
    if step == Step::Wait {
        return Ok(());
    }
    let user: String = row.get("user_id");
    let age = now_ms() - row.get::<i64, _>("created_at");
    for state in step.path().iter().filter(|s| !s.is_terminal()) {
        set_state(tx, job, *state).await?;
    }
    let local = step.local_after(&facts);
    if local != facts.local {
        sqlx::query("UPDATE jobs SET local_status = $2 WHERE id = $1")
            .bind(job)
            .bind(local.as_str())
            .execute(&mut **tx)
            .await?;
    }
    match step {
        Step::Wait => {}
        Step::Refine { tasks } => {
            queue_local(tx, job, &user, tasks).await?;
            fx.queued = true;
        }
        Step::Succeed { level } => {
            push_results(tx, job, level, facts.top).await?;
            finish_job(tx, job, &user, JobState::Succeeded, None, Some(level)).await?;
            fx.finished.push((JobState::Succeeded, age));
        }
        Step::Fail { level } => {
            let last: Option<String> = sqlx::query_scalar(
                "SELECT error FROM tasks WHERE job_id = $1 AND kind = $2 AND error IS NOT NULL \
                 ORDER BY updated_at DESC LIMIT 1",
            )
            .bind(job)
            .bind(level.as_str())
            .fetch_optional(&mut **tx)
            .await?
            .flatten();
            let msg = format!(
                "Every {} task failed; the last error was: {}",
                level.as_str(),
                last.unwrap_or_else(|| "unknown".into())
            );
            finish_job(tx, job, &user, JobState::Failed, Some((ErrorCode::Internal, msg)), None).await?;
            fx.finished.push((JobState::Failed, age));
        }
    }
    Ok(())
}

/// The job's tasks counted per kind and state.
async fn tally(tx: &mut Tx<'_>, job: &str) -> sqlx::Result<Tally> {
    let rows: Vec<(String, String, i64)> =
        sqlx::query_as("SELECT kind, state, COUNT(*) FROM tasks WHERE job_id = $1 GROUP BY kind, state")
            .bind(job)
            .fetch_all(&mut **tx)
            .await?;
    let mut t = Tally::default();
    for (kind, state, n) in rows {
        t.add(decode("task kind", &kind, TaskKind::parse)?, decode("task state", &state, TaskState::parse)?, n as u32);
    }
    Ok(t)
}

/// Culling: one local task for each of the `n` best-ranked global results.
async fn queue_local(tx: &mut Tx<'_>, job: &str, user: &str, n: u32) -> sqlx::Result<()> {
    let best: Vec<(String, i64)> = sqlx::query_as(concat!(
        "SELECT id, seed FROM tasks WHERE job_id = $1 AND kind = 'global' AND state = 'done' ORDER BY ",
        rank_order!(),
        " LIMIT $2"
    ))
    .bind(job)
    .bind(n as i64)
    .fetch_all(&mut **tx)
    .await?;
    let now = now_ms();
    for (rank, (src, seed)) in best.iter().enumerate() {
        sqlx::query(
            "INSERT INTO tasks (id, job_id, user_id, kind, seed, source_task, state, created_at, updated_at) \
             VALUES ($1, $2, $3, 'local', $4, $5, 'queued', $6, $6)",
        )
        .bind(format!("{job}.l{}", rank + 1))
        .bind(job)
        .bind(user)
        .bind(seed)
        .bind(src)
        .bind(now)
        .execute(&mut **tx)
        .await?;
    }
    sqlx::query("UPDATE jobs SET local_tasks = $2 WHERE id = $1")
        .bind(job)
        .bind(best.len() as i64)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// One `result` event per ranked result, best first.
async fn push_results(tx: &mut Tx<'_>, job: &str, level: TaskKind, top: u32) -> sqlx::Result<()> {
    let rows = sqlx::query(concat!(
        "SELECT seed, hull_iou, score, legibility, widest, lean, loss, elapsed_ms, pieces FROM tasks WHERE job_id = $1 AND kind = $2 \
         AND state = 'done' ORDER BY ",
        rank_order!(),
        " LIMIT $3"
    ))
    .bind(job)
    .bind(level.as_str())
    .bind(top as i64)
    .fetch_all(&mut **tx)
    .await?;
    for (i, r) in rows.iter().enumerate() {
        let s = CandidateSummary {
            seed: r.get::<i64, _>("seed") as u64,
            hull_iou: r.get::<f64, _>("hull_iou") as f32,
            score: r.get::<f64, _>("score") as f32,
            legibility: r.get::<Option<f64>, _>("legibility").map(|l| l as f32),
            widest: r.get::<Option<f64>, _>("widest").map(|w| w as f32),
            lean: r.get::<Option<f64>, _>("lean").map(|l| l as f32),
            loss: r.get::<Option<f64>, _>("loss").map(|l| l as f32),
            elapsed_ms: r.get::<Option<i64>, _>("elapsed_ms").unwrap_or(0).max(0) as u64,
            pieces: super::job_views::pieces_of(r.get("pieces")),
        };
        events::push(tx, job, &JobEvent::Result { result: result_view(job, i as u32 + 1, level, s) }).await?;
    }
    Ok(())
}

#[cfg(test)]
#[path = "advance_tests.rs"]
mod tests;
