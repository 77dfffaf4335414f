//! How a task's try ends, under its lease: a result (complete), a failure the worker
//! reports (fail), or silence (the lease expires). Each is applied in the same
//! transaction as the job's advancement, so a crash can never split them.

use mst_proto::{CandidateSummary, ErrorCode, JobEvent, JobState, TaskKind};
use sqlx::Row;

use super::advance::{Effects, advance};
use super::job_views::candidate_view;
use super::jobs::finish_job;
use super::leases::{Policy, Under};
use super::{Store, decode, events, now_ms, with_lock};
use crate::lifecycle::{TaskState, after_failed_try};

/// What a worker says when it could not run a task.
pub struct Failure<'a> {
    pub message: &'a str,
    pub retryable: bool,
    /// The client-error code when the job's input cannot run.
    pub code: Option<ErrorCode>,
}

impl Store {
    /// Accepts a result under a current lease, then advances the job.
    pub async fn complete(
        &self,
        task: &str,
        lease: &str,
        s: &CandidateSummary,
        candidate: &serde_json::Value,
    ) -> sqlx::Result<(Under, Effects)> {
        self.retrying(|| self.complete_once(task, lease, s, candidate)).await
    }

    async fn complete_once(
        &self,
        task: &str,
        lease: &str,
        s: &CandidateSummary,
        candidate: &serde_json::Value,
    ) -> sqlx::Result<(Under, Effects)> {
        let now = now_ms();
        let mut tx = self.write.begin().await?;
        let row = sqlx::query(
            "UPDATE tasks SET state = 'done', result = $3, hull_iou = $4, score = $5, loss = $6, elapsed_ms = $7, \
             completions = completions + 1, lease_deadline = NULL, error = NULL, updated_at = $8, pieces = $9, \
             legibility = $10, widest = $11, lean = $12 \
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
        .bind(s.pieces.map(|p| serde_json::to_string(&p).unwrap_or_default()))
        .bind(s.legibility.map(|l| l as f64))
        .bind(s.widest.map(|w| w as f64))
        .bind(s.lean.map(|l| l as f64))
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            drop(tx);
            return Ok((self.why_not(task, lease).await?, Effects::default()));
        };
        let job: String = row.get("job_id");
        if decode("task kind", row.get("kind"), TaskKind::parse)? == TaskKind::Global {
            events::push(&mut tx, &job, &JobEvent::Candidate { candidate: candidate_view(&job, s.clone()) }).await?;
        }
        let mut fx = Effects::default();
        advance(&mut tx, &job, &mut fx).await?;
        tx.commit().await?;
        Ok((Under::Ok, fx))
    }

    /// A worker could not run the task: retry it (bounded) or fail it, then advance.
    /// When the job's input is what cannot run (`code`, a client error, not
    /// retryable), no other task of the job can run either: the job fails at once
    /// with that code, and its open tasks are revoked.
    pub async fn fail(
        &self,
        task: &str,
        lease: &str,
        failure: Failure<'_>,
        p: Policy,
    ) -> sqlx::Result<(Under, Effects)> {
        self.retrying(|| self.fail_once(task, lease, &failure, p)).await
    }

    async fn fail_once(
        &self,
        task: &str,
        lease: &str,
        failure: &Failure<'_>,
        p: Policy,
    ) -> sqlx::Result<(Under, Effects)> {
        let mut tx = self.write.begin().await?;
        let row = sqlx::query(
            "SELECT t.job_id, t.attempts, j.user_id, j.created_at FROM tasks t JOIN jobs j ON j.id = t.job_id \
             WHERE t.id = $1 AND t.lease_id = $2 AND t.state = 'leased'",
        )
        .bind(task)
        .bind(lease)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            drop(tx);
            return Ok((self.why_not(task, lease).await?, Effects::default()));
        };
        let job: String = row.get("job_id");
        let &Failure { message, retryable, code } = failure;
        if let Some(code) = code.filter(|c| !retryable && (400..500).contains(&c.status())) {
            let now = now_ms();
            sqlx::query(
                "UPDATE tasks SET state = 'failed', lease_id = NULL, lease_deadline = NULL, error = $2, updated_at = $3 \
                 WHERE id = $1",
            )
            .bind(task)
            .bind(message)
            .bind(now)
            .execute(&mut *tx)
            .await?;
            sqlx::query(
                "UPDATE tasks SET state = 'cancelled', updated_at = $2 WHERE job_id = $1 AND state IN ('queued', 'leased')",
            )
            .bind(&job)
            .bind(now)
            .execute(&mut *tx)
            .await?;
            let user: String = row.get("user_id");
            finish_job(&mut tx, &job, &user, JobState::Failed, Some((code, message.to_string())), None).await?;
            tx.commit().await?;
            let age = now - row.get::<i64, _>("created_at");
            return Ok((Under::Ok, Effects { finished: vec![(JobState::Failed, age)], queued: false }));
        }
        let next = after_failed_try(row.get("attempts"), p.max_attempts, retryable);
        sqlx::query(
            "UPDATE tasks SET state = $2, lease_id = NULL, lease_deadline = NULL, error = $3, updated_at = $4 WHERE id = $1",
        )
        .bind(task)
        .bind(next.as_str())
        .bind(message)
        .bind(now_ms())
        .execute(&mut *tx)
        .await?;
        let mut fx = Effects { queued: next == TaskState::Queued, ..Effects::default() };
        advance(&mut tx, &job, &mut fx).await?;
        tx.commit().await?;
        Ok((Under::Ok, fx))
    }

    /// Expired leases go back to the queue, or fail once out of tries. Returns the
    /// number of leases expired and the effects.
    pub async fn expire(&self, p: Policy) -> sqlx::Result<(u64, Effects)> {
        self.retrying(|| self.expire_once(p)).await
    }

    async fn expire_once(&self, p: Policy) -> sqlx::Result<(u64, Effects)> {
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
        // SKIP LOCKED on PostgreSQL: a task whose lease is being extended or ended right
        // now is alive, and every replica runs this sweep: each takes different rows.
        let rows = sqlx::query(with_lock!(
            self.dialect(),
            "SELECT id, job_id, attempts FROM tasks WHERE state = 'leased' AND lease_deadline < $1",
            " FOR UPDATE SKIP LOCKED"
        ))
        .bind(now)
        .fetch_all(&mut *tx)
        .await?;
        let mut jobs = Vec::new();
        for r in &rows {
            // Silence is retryable: the worker may have died, not the task.
            let next = after_failed_try(r.get("attempts"), p.max_attempts, true);
            sqlx::query(
                "UPDATE tasks SET state = $2, lease_id = NULL, lease_deadline = NULL, error = $3, updated_at = $4 \
                 WHERE id = $1 AND state = 'leased' AND lease_deadline < $4",
            )
            .bind(r.get::<&str, _>("id"))
            .bind(next.as_str())
            .bind(if next == TaskState::Queued {
                "The worker stopped answering (its lease expired); the task was queued again."
            } else {
                "The worker stopped answering (its lease expired) too many times."
            })
            .bind(now)
            .execute(&mut *tx)
            .await?;
            fx.queued |= next == TaskState::Queued;
            jobs.push(r.get::<String, _>("job_id"));
        }
        jobs.sort();
        jobs.dedup();
        for job in jobs {
            advance(&mut tx, &job, &mut fx).await?;
        }
        tx.commit().await?;
        Ok((rows.len() as u64, fx))
    }
}
