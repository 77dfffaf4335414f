//! Jobs: the submitted record, cancel, and the terminal moves every stage shares
//! (submission is in [`super::submit`], what clients read in [`super::job_views`]).

use mst_proto::{ErrorCode, JobEvent, JobSpec, JobState, LocalStatus, TaskKind};
use sqlx::Row;

use super::{Store, Tx, decode, events, now_ms, with_lock};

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
        self.retrying(|| self.cancel_once(id, owner)).await
    }

    async fn cancel_once(&self, id: &str, owner: Option<&str>) -> sqlx::Result<(Cancelled, Option<i64>)> {
        let mut tx = self.write.begin().await?;
        let row = sqlx::query(with_lock!(
            self.dialect(),
            "SELECT state, user_id, created_at FROM jobs WHERE id = $1",
            " FOR UPDATE"
        ))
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

/// The K global task rows of each new job: one multi-row statement per
/// [`ROWS_PER_INSERT`] rows (SQLite binds at most 32,766 parameters).
pub(super) async fn insert_tasks(tx: &mut Tx<'_>, jobs: &[&NewJob], now: i64) -> sqlx::Result<()> {
    const ROWS_PER_INSERT: usize = 2_000;
    let rows: Vec<(&NewJob, u64)> =
        jobs.iter().flat_map(|j| (0..j.spec.candidates as u64).map(move |i| (*j, j.spec.seed + i))).collect();
    for chunk in rows.chunks(ROWS_PER_INSERT) {
        let mut sql =
            String::from("INSERT INTO tasks (id, job_id, user_id, kind, seed, state, created_at, updated_at) VALUES ");
        for i in 0..chunk.len() {
            if i > 0 {
                sql.push_str(", ");
            }
            let b = 1 + i * 4;
            sql.push_str(&format!("(${}, ${}, ${}, 'global', ${}, 'queued', $1, $1)", b + 1, b + 2, b + 3, b + 4));
        }
        // Built from numbers only; one cached statement per distinct row count.
        let mut q = sqlx::query(sqlx::AssertSqlSafe(sql)).bind(now);
        for (job, seed) in chunk {
            q = q.bind(format!("{}.g{seed}", job.id)).bind(&job.id).bind(&job.user_id).bind(*seed as i64);
        }
        q.execute(&mut **tx).await?;
    }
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
