//! Tasks and leases, and the job advancement they drive.
//!
//! A task is leased by setting `state = 'leased'` and a fresh `lease_id` in one guarded
//! UPDATE; every later call (heartbeat, complete, fail, release) names that lease_id and
//! is applied only while it is still the task's current lease. That guard is what makes
//! completion exactly-once: a worker whose lease expired and was re-issued gets "stale".
//!
//! Leasing order: local work before global work (finish started jobs first), then the
//! user served least recently (round-robin fairness), then that user's oldest job.

use mst_proto::{CandidateSummary, ErrorCode, JobEvent, JobSpec, JobState, MaskRef, TaskKind, TaskPayload};
use sqlx::Row;

use super::jobs::{candidate_view, finish_job, result_view, set_state};
use super::{Store, Tx, events, now_ms, random_hex};

/// A lease as the store hands it out (the API adds ttl/heartbeat from config).
pub struct Leased {
    pub task_id: String,
    pub lease_id: String,
    pub job_id: String,
    pub kind: TaskKind,
    pub attempt: u32,
    pub payload: TaskPayload,
}

/// Outcome of a call made under a lease.
#[derive(Debug, PartialEq, Eq)]
pub enum Under {
    Ok,
    /// The lease is not current: the job was cancelled.
    Cancelled,
    /// The lease is not current: it expired, was re-issued, or the task is finished.
    Stale,
}

/// What happened to jobs during a call, for metrics (job latency in ms when finished).
#[derive(Default)]
pub struct Effects {
    pub finished: Vec<(JobState, i64)>,
    /// New tasks were queued (wake long-polling workers).
    pub queued: bool,
}

/// Store-level scheduler settings.
#[derive(Clone, Copy)]
pub struct Policy {
    pub ttl_ms: i64,
    pub max_attempts: i64,
    /// Whether the engine has a local level (else culling → succeeded, "unavailable").
    pub local_available: bool,
    pub canvas: u32,
}

impl Store {
    /// Leases the next task a worker with `kinds` can run, or `None`.
    pub async fn lease(&self, kinds: &[TaskKind], worker: &str, p: Policy) -> sqlx::Result<Option<Leased>> {
        let mut order: Vec<TaskKind> = kinds.to_vec();
        order.sort_by_key(|k| if *k == TaskKind::Local { 0 } else { 1 });
        order.dedup();
        let now = now_ms();
        let mut tx = self.write.begin().await?;
        for kind in order {
            // Users with queued work of this kind, least recently served first.
            let user: Option<String> = sqlx::query_scalar(
                "SELECT u.id FROM users u WHERE EXISTS (SELECT 1 FROM tasks t WHERE t.state = 'queued' \
                 AND t.kind = $1 AND t.user_id = u.id) ORDER BY u.last_served, u.id LIMIT 1",
            )
            .bind(kind.as_str())
            .fetch_optional(&mut *tx)
            .await?;
            let Some(user) = user else { continue };
            let row = sqlx::query(
                "SELECT id, job_id, seed, attempts, source_task FROM tasks WHERE state = 'queued' AND kind = $1 \
                 AND user_id = $2 ORDER BY id LIMIT 1",
            )
            .bind(kind.as_str())
            .bind(&user)
            .fetch_one(&mut *tx)
            .await?;
            let task_id: String = row.get("id");
            let job_id: String = row.get("job_id");
            let lease_id = random_hex(8);
            sqlx::query(
                "UPDATE tasks SET state = 'leased', lease_id = $2, worker = $3, lease_deadline = $4, \
                 attempts = attempts + 1, progress_iter = 0, updated_at = $5 WHERE id = $1 AND state = 'queued'",
            )
            .bind(&task_id)
            .bind(&lease_id)
            .bind(worker)
            .bind(now + p.ttl_ms)
            .bind(now)
            .execute(&mut *tx)
            .await?;
            // A serve counter, not a clock: two leases in one millisecond still rotate.
            sqlx::query("UPDATE users SET last_served = (SELECT MAX(last_served) + 1 FROM users) WHERE id = $1")
                .bind(&user)
                .execute(&mut *tx)
                .await?;
            let state: String =
                sqlx::query_scalar("SELECT state FROM jobs WHERE id = $1").bind(&job_id).fetch_one(&mut *tx).await?;
            if state == "queued" {
                set_state(&mut tx, &job_id, JobState::Global).await?;
            }
            let spec_row = sqlx::query("SELECT spec FROM jobs WHERE id = $1").bind(&job_id).fetch_one(&mut *tx).await?;
            let spec: JobSpec =
                serde_json::from_str(spec_row.get::<&str, _>("spec")).map_err(|e| sqlx::Error::Decode(Box::new(e)))?;
            let candidate = match row.get::<Option<String>, _>("source_task") {
                Some(src) => {
                    let json: Option<String> = sqlx::query_scalar("SELECT result FROM tasks WHERE id = $1")
                        .bind(&src)
                        .fetch_one(&mut *tx)
                        .await?;
                    json.and_then(|j| serde_json::from_str(&j).ok())
                }
                None => None,
            };
            tx.commit().await?;
            let mask = match &spec.shape {
                Some(name) => MaskRef::Builtin { name: name.clone() },
                None => MaskRef::Upload { url: format!("/v1/worker/jobs/{job_id}/mask") },
            };
            return Ok(Some(Leased {
                attempt: row.get::<i64, _>("attempts") as u32 + 1,
                payload: TaskPayload {
                    word: spec.word,
                    script: spec.script,
                    font: spec.font,
                    mask,
                    canvas: p.canvas,
                    seed: row.get::<i64, _>("seed") as u64,
                    iterations: spec.iterations,
                    candidate,
                },
                task_id,
                lease_id,
                job_id,
                kind,
            }));
        }
        Ok(None)
    }

    /// Extends a lease and records progress.
    pub async fn heartbeat(&self, task: &str, lease: &str, iter: u32, total: u32, p: Policy) -> sqlx::Result<Under> {
        let now = now_ms();
        let n = sqlx::query(
            "UPDATE tasks SET lease_deadline = $3, progress_iter = $4, progress_total = $5, updated_at = $6 \
             WHERE id = $1 AND lease_id = $2 AND state = 'leased'",
        )
        .bind(task)
        .bind(lease)
        .bind(now + p.ttl_ms)
        .bind(iter as i64)
        .bind(total as i64)
        .bind(now)
        .execute(&self.write)
        .await?
        .rows_affected();
        if n == 1 { Ok(Under::Ok) } else { self.why_not(task, lease).await }
    }

    async fn why_not(&self, task: &str, lease: &str) -> sqlx::Result<Under> {
        let row = sqlx::query("SELECT state, lease_id FROM tasks WHERE id = $1")
            .bind(task)
            .fetch_optional(&self.write)
            .await?;
        Ok(match row {
            Some(r)
                if r.get::<&str, _>("state") == "cancelled" && r.get::<Option<&str>, _>("lease_id") == Some(lease) =>
            {
                Under::Cancelled
            }
            _ => Under::Stale,
        })
    }

    /// Accepts a result under a current lease, then advances the job.
    pub async fn complete(
        &self,
        task: &str,
        lease: &str,
        s: &CandidateSummary,
        candidate: &serde_json::Value,
        p: Policy,
    ) -> sqlx::Result<(Under, Effects)> {
        let now = now_ms();
        let mut tx = self.write.begin().await?;
        let row = sqlx::query(
            "UPDATE tasks SET state = 'done', result = $3, hull_iou = $4, score = $5, loss = $6, elapsed_ms = $7, \
             completions = completions + 1, lease_deadline = NULL, updated_at = $8 \
             WHERE id = $1 AND lease_id = $2 AND state = 'leased' RETURNING job_id, kind",
        )
        .bind(task)
        .bind(lease)
        .bind(serde_json::to_string(candidate).unwrap_or_default())
        .bind(s.hull_iou as f64)
        .bind(s.score as f64)
        .bind(s.loss.map(|l| l as f64))
        .bind(s.elapsed_ms as i64)
        .bind(now)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            drop(tx);
            return Ok((self.why_not(task, lease).await?, Effects::default()));
        };
        let job: String = row.get("job_id");
        if row.get::<&str, _>("kind") == "global" {
            events::push(&mut tx, &job, &JobEvent::Candidate { candidate: candidate_view(&job, s.clone()) }).await?;
        }
        let mut fx = Effects::default();
        advance(&mut tx, &job, p, &mut fx).await?;
        tx.commit().await?;
        Ok((Under::Ok, fx))
    }

    /// A worker could not run the task: retry it (bounded) or fail it, then advance.
    pub async fn fail(
        &self,
        task: &str,
        lease: &str,
        message: &str,
        retryable: bool,
        p: Policy,
    ) -> sqlx::Result<(Under, Effects)> {
        let mut tx = self.write.begin().await?;
        let row =
            sqlx::query("SELECT job_id, attempts FROM tasks WHERE id = $1 AND lease_id = $2 AND state = 'leased'")
                .bind(task)
                .bind(lease)
                .fetch_optional(&mut *tx)
                .await?;
        let Some(row) = row else {
            drop(tx);
            return Ok((self.why_not(task, lease).await?, Effects::default()));
        };
        let job: String = row.get("job_id");
        let again = retryable && row.get::<i64, _>("attempts") < p.max_attempts;
        sqlx::query(
            "UPDATE tasks SET state = $2, lease_id = NULL, lease_deadline = NULL, error = $3, updated_at = $4 WHERE id = $1",
        )
        .bind(task)
        .bind(if again { "queued" } else { "failed" })
        .bind(message)
        .bind(now_ms())
        .execute(&mut *tx)
        .await?;
        let mut fx = Effects { queued: again, ..Effects::default() };
        advance(&mut tx, &job, p, &mut fx).await?;
        tx.commit().await?;
        Ok((Under::Ok, fx))
    }

    /// Hands a lease back unfinished (worker shutdown): queued again, the try not counted.
    pub async fn release(&self, task: &str, lease: &str) -> sqlx::Result<Under> {
        let n = sqlx::query(
            "UPDATE tasks SET state = 'queued', lease_id = NULL, lease_deadline = NULL, attempts = attempts - 1, \
             progress_iter = 0, updated_at = $3 WHERE id = $1 AND lease_id = $2 AND state = 'leased'",
        )
        .bind(task)
        .bind(lease)
        .bind(now_ms())
        .execute(&self.write)
        .await?
        .rows_affected();
        if n == 1 { Ok(Under::Ok) } else { self.why_not(task, lease).await }
    }

    /// Expired leases go back to the queue, or fail once out of tries. Returns the
    /// number of leases expired and the effects.
    pub async fn expire(&self, p: Policy) -> sqlx::Result<(u64, Effects)> {
        let now = now_ms();
        let mut fx = Effects::default();
        // The common case, nothing expired, costs one indexed read and no write lock.
        let any: Option<String> =
            sqlx::query_scalar("SELECT id FROM tasks WHERE state = 'leased' AND lease_deadline < $1 LIMIT 1")
                .bind(now)
                .fetch_optional(&self.read)
                .await?;
        if any.is_none() {
            return Ok((0, fx));
        }
        let mut tx = self.write.begin().await?;
        let rows = sqlx::query("SELECT id, job_id, attempts FROM tasks WHERE state = 'leased' AND lease_deadline < $1")
            .bind(now)
            .fetch_all(&mut *tx)
            .await?;
        let mut jobs = Vec::new();
        for r in &rows {
            let again = r.get::<i64, _>("attempts") < p.max_attempts;
            sqlx::query(
                "UPDATE tasks SET state = $2, lease_id = NULL, lease_deadline = NULL, error = $3, updated_at = $4 \
                 WHERE id = $1 AND state = 'leased'",
            )
            .bind(r.get::<&str, _>("id"))
            .bind(if again { "queued" } else { "failed" })
            .bind("The worker stopped answering (its lease expired) too many times.")
            .bind(now)
            .execute(&mut *tx)
            .await?;
            fx.queued |= again;
            jobs.push(r.get::<String, _>("job_id"));
        }
        jobs.dedup();
        for job in jobs {
            advance(&mut tx, &job, p, &mut fx).await?;
        }
        tx.commit().await?;
        Ok((rows.len() as u64, fx))
    }

    /// Re-checks every unfinished job that has no open task (a restart between a task's
    /// end and its job's advancement cannot happen — they share a transaction — but a
    /// sweep is cheap insurance and covers imported or hand-edited stores).
    pub async fn reconcile(&self, p: Policy) -> sqlx::Result<Effects> {
        let jobs: Vec<String> = sqlx::query_scalar(
            "SELECT j.id FROM jobs j WHERE j.state IN ('global', 'culling', 'local') AND NOT EXISTS \
             (SELECT 1 FROM tasks t WHERE t.job_id = j.id AND t.state IN ('queued', 'leased')) LIMIT 100",
        )
        .fetch_all(&self.read)
        .await?;
        let mut fx = Effects::default();
        for job in jobs {
            let mut tx = self.write.begin().await?;
            advance(&mut tx, &job, p, &mut fx).await?;
            tx.commit().await?;
        }
        Ok(fx)
    }

    /// Queued tasks per kind (for /metrics).
    pub async fn queue_depth(&self) -> sqlx::Result<Vec<(String, i64)>> {
        sqlx::query_as("SELECT kind, COUNT(*) FROM tasks WHERE state = 'queued' GROUP BY kind")
            .fetch_all(&self.read)
            .await
    }

    /// Every task of a job (admin view: attempts, completions, state, worker).
    pub async fn job_tasks(&self, job: &str) -> sqlx::Result<Vec<serde_json::Value>> {
        let rows = sqlx::query(
            "SELECT id, kind, seed, state, attempts, completions, worker, error FROM tasks WHERE job_id = $1 ORDER BY kind, seed",
        )
        .bind(job)
        .fetch_all(&self.read)
        .await?;
        Ok(rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "id": r.get::<String, _>("id"),
                    "kind": r.get::<String, _>("kind"),
                    "seed": r.get::<i64, _>("seed"),
                    "state": r.get::<String, _>("state"),
                    "attempts": r.get::<i64, _>("attempts"),
                    "completions": r.get::<i64, _>("completions"),
                    "worker": r.get::<Option<String>, _>("worker"),
                    "error": r.get::<Option<String>, _>("error"),
                })
            })
            .collect())
    }

    /// The stored candidate JSON of a task.
    pub async fn task_result(&self, task: &str) -> sqlx::Result<Option<String>> {
        Ok(sqlx::query_scalar("SELECT result FROM tasks WHERE id = $1 AND state = 'done'")
            .bind(task)
            .fetch_optional(&self.read)
            .await?
            .flatten())
    }

    /// The task id of result `rank` (1-based) of a succeeded job.
    pub async fn result_task(&self, job: &str, rank: u32) -> sqlx::Result<Option<String>> {
        let row = sqlx::query("SELECT state, results_level, top_n FROM jobs WHERE id = $1")
            .bind(job)
            .fetch_optional(&self.read)
            .await?;
        let Some(row) = row else { return Ok(None) };
        if row.get::<&str, _>("state") != "succeeded" || rank == 0 || rank as i64 > row.get::<i64, _>("top_n") {
            return Ok(None);
        }
        let level: String = row.get::<Option<String>, _>("results_level").unwrap_or_else(|| "global".into());
        sqlx::query_scalar(
            "SELECT id FROM tasks WHERE job_id = $1 AND kind = $2 AND state = 'done' ORDER BY score DESC, seed LIMIT 1 OFFSET $3",
        )
        .bind(job)
        .bind(level)
        .bind(rank as i64 - 1)
        .fetch_optional(&self.read)
        .await
    }
}

/// Moves a job along once its current stage has no open task:
/// global done → culling → local tasks (or succeeded with the culled top N);
/// local done → succeeded with results ranked by final score.
async fn advance(tx: &mut Tx<'_>, job: &str, p: Policy, fx: &mut Effects) -> sqlx::Result<()> {
    let row = sqlx::query("SELECT state, user_id, top_n, local_status, created_at FROM jobs WHERE id = $1")
        .bind(job)
        .fetch_one(&mut **tx)
        .await?;
    let state = JobState::parse(row.get("state")).unwrap_or(JobState::Failed);
    if state.is_terminal() {
        return Ok(());
    }
    let user: String = row.get("user_id");
    let top: i64 = row.get("top_n");
    let local_status: String = row.get("local_status");
    let age = now_ms() - row.get::<i64, _>("created_at");
    let open: i64 =
        sqlx::query_scalar("SELECT COUNT(*) FROM tasks WHERE job_id = $1 AND state IN ('queued', 'leased')")
            .bind(job)
            .fetch_one(&mut **tx)
            .await?;
    if open > 0 {
        return Ok(());
    }
    let has_local: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM tasks WHERE job_id = $1 AND kind = 'local'")
        .bind(job)
        .fetch_one(&mut **tx)
        .await?;
    let level = if has_local > 0 { "local" } else { "global" };
    let done: Vec<(String, i64, f64)> = sqlx::query_as(
        "SELECT id, seed, hull_iou FROM tasks WHERE job_id = $1 AND kind = $2 AND state = 'done' ORDER BY hull_iou DESC, seed",
    )
    .bind(job)
    .bind(level)
    .fetch_all(&mut **tx)
    .await?;
    if done.is_empty() {
        let last: Option<String> = sqlx::query_scalar(
            "SELECT error FROM tasks WHERE job_id = $1 AND kind = $2 AND error IS NOT NULL ORDER BY updated_at DESC LIMIT 1",
        )
        .bind(job)
        .bind(level)
        .fetch_optional(&mut **tx)
        .await?
        .flatten();
        let msg =
            format!("Every {level} task failed; the last error was: {}", last.unwrap_or_else(|| "unknown".into()));
        finish_job(tx, job, &user, JobState::Failed, Some((ErrorCode::Internal, msg)), None).await?;
        fx.finished.push((JobState::Failed, age));
        return Ok(());
    }
    if level == "global" {
        set_state(tx, job, JobState::Culling).await?;
        let refine = local_status == "pending";
        if refine && p.local_available {
            let now = now_ms();
            for (rank, (src, seed, _)) in done.iter().take(top as usize).enumerate() {
                sqlx::query(
                    "INSERT INTO tasks (id, job_id, user_id, kind, seed, source_task, state, created_at, updated_at) \
                     VALUES ($1, $2, $3, 'local', $4, $5, 'queued', $6, $6)",
                )
                .bind(format!("{job}.l{}", rank + 1))
                .bind(job)
                .bind(&user)
                .bind(seed)
                .bind(src)
                .bind(now)
                .execute(&mut **tx)
                .await?;
            }
            sqlx::query("UPDATE jobs SET local_tasks = $2 WHERE id = $1")
                .bind(job)
                .bind(done.len().min(top as usize) as i64)
                .execute(&mut **tx)
                .await?;
            set_state(tx, job, JobState::Local).await?;
            fx.queued = true;
            return Ok(());
        }
        if refine {
            // TODO(local level): see mst::service::LOCAL_AVAILABLE — until the engine has
            // `mst::local`, the culled global candidates are the results, said explicitly.
            sqlx::query("UPDATE jobs SET local_status = 'unavailable' WHERE id = $1")
                .bind(job)
                .execute(&mut **tx)
                .await?;
        }
    } else {
        sqlx::query("UPDATE jobs SET local_status = 'done' WHERE id = $1").bind(job).execute(&mut **tx).await?;
    }
    push_results(tx, job, level, top).await?;
    finish_job(tx, job, &user, JobState::Succeeded, None, Some(level)).await?;
    fx.finished.push((JobState::Succeeded, age));
    Ok(())
}

async fn push_results(tx: &mut Tx<'_>, job: &str, level: &str, top: i64) -> sqlx::Result<()> {
    let rows = sqlx::query(
        "SELECT seed, hull_iou, score, loss, elapsed_ms FROM tasks WHERE job_id = $1 AND kind = $2 AND state = 'done' \
         ORDER BY score DESC, seed LIMIT $3",
    )
    .bind(job)
    .bind(level)
    .bind(top)
    .fetch_all(&mut **tx)
    .await?;
    for (i, r) in rows.iter().enumerate() {
        let s = CandidateSummary {
            seed: r.get::<i64, _>("seed") as u64,
            hull_iou: r.get::<f64, _>("hull_iou") as f32,
            score: r.get::<f64, _>("score") as f32,
            loss: r.get::<Option<f64>, _>("loss").map(|l| l as f32),
            elapsed_ms: r.get::<Option<i64>, _>("elapsed_ms").unwrap_or(0).max(0) as u64,
        };
        events::push(tx, job, &JobEvent::Result { result: result_view(job, i as u32 + 1, level, s) }).await?;
    }
    Ok(())
}
