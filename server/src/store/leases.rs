//! Leases: granting one, extending it (heartbeat) and handing it back (release).
//!
//! A task is leased by setting `state = 'leased'` and a fresh `lease_id` in one guarded
//! UPDATE; every later call (heartbeat, complete, fail, release) names that lease_id and
//! is applied only while it is still the task's current lease. That guard is what makes
//! completion exactly-once: a worker whose lease expired and was re-issued gets "stale".
//!
//! Leasing order: local work before global work (finish started jobs first), then the
//! user served least recently (round-robin fairness), then that user's oldest job.

use mst_proto::{JobSpec, JobState, MaskRef, TaskKind, TaskPayload};

use super::input::{InputRecord, MaskRecord};
use sqlx::Row;

use super::jobs::set_state;
use super::{Dialect, Store, decode, now_ms, random_hex};
use crate::lifecycle::{self, TaskState};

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

/// Store-level scheduler settings.
#[derive(Clone, Copy)]
pub struct Policy {
    pub ttl_ms: i64,
    pub max_attempts: i64,
    pub canvas: u32,
    /// The local level's canvas (an upload is stored at this size too).
    pub local_canvas: u32,
}

impl Policy {
    /// The canvas sizes an uploaded mask is binarised at: each level's.
    pub fn mask_sizes(&self) -> Vec<u32> {
        let mut sizes = vec![self.canvas, self.local_canvas];
        sizes.sort_unstable();
        sizes.dedup();
        sizes
    }
}

impl Store {
    /// Leases the next task a worker with `kinds` can run, or `None`.
    pub async fn lease(&self, kinds: &[TaskKind], worker: &str, p: Policy) -> sqlx::Result<Option<Leased>> {
        self.lease_waiting(kinds, worker, p, None).await
    }

    /// [`Store::lease`], taking a local task only when it has been queued since
    /// `local_queued_before` (ms) or earlier: how a CPU worker leaves local
    /// refinement to GPU workers until a task has waited for them long enough.
    pub async fn lease_waiting(
        &self,
        kinds: &[TaskKind],
        worker: &str,
        p: Policy,
        local_queued_before: Option<i64>,
    ) -> sqlx::Result<Option<Leased>> {
        self.retrying(|| self.lease_once(kinds, worker, p, local_queued_before)).await
    }

    /// The next queued task of `kind` in leasing order, in `tx`. On PostgreSQL one query
    /// with `FOR UPDATE SKIP LOCKED`: replicas leasing at once each get a different task
    /// without waiting for one another.
    /// Only tasks queued at `queued_before` (ms; a queued task's `updated_at`) or earlier.
    async fn next_queued(
        &self,
        tx: &mut super::Tx<'_>,
        kind: TaskKind,
        queued_before: i64,
    ) -> sqlx::Result<Option<sqlx::any::AnyRow>> {
        if self.dialect() == Dialect::Postgres {
            return sqlx::query(
                "SELECT t.id, t.job_id, t.seed, t.attempts, t.source_task, t.user_id FROM tasks t \
                 JOIN users u ON u.id = t.user_id WHERE t.state = 'queued' AND t.kind = $1 AND t.updated_at <= $2 \
                 ORDER BY u.last_served, u.id, t.id LIMIT 1 FOR UPDATE OF t SKIP LOCKED",
            )
            .bind(kind.as_str())
            .bind(queued_before)
            .fetch_optional(&mut **tx)
            .await;
        }
        // SQLite: the one writer holds everything; two indexed steps beat one sort.
        let user: Option<String> = sqlx::query_scalar(
            "SELECT u.id FROM users u WHERE EXISTS (SELECT 1 FROM tasks t WHERE t.state = 'queued' \
             AND t.kind = $1 AND t.user_id = u.id AND t.updated_at <= $2) ORDER BY u.last_served, u.id LIMIT 1",
        )
        .bind(kind.as_str())
        .bind(queued_before)
        .fetch_optional(&mut **tx)
        .await?;
        let Some(user) = user else { return Ok(None) };
        sqlx::query(
            "SELECT id, job_id, seed, attempts, source_task, user_id FROM tasks WHERE state = 'queued' AND kind = $1 \
             AND user_id = $2 AND updated_at <= $3 ORDER BY id LIMIT 1",
        )
        .bind(kind.as_str())
        .bind(&user)
        .bind(queued_before)
        .fetch_optional(&mut **tx)
        .await
    }

    async fn lease_once(
        &self,
        kinds: &[TaskKind],
        worker: &str,
        p: Policy,
        local_queued_before: Option<i64>,
    ) -> sqlx::Result<Option<Leased>> {
        let mut order: Vec<TaskKind> = kinds.to_vec();
        order.sort_by_key(|k| if *k == TaskKind::Local { 0 } else { 1 });
        order.dedup();
        let now = now_ms();
        let mut tx = self.write.begin().await?;
        for kind in order {
            let before = match kind {
                TaskKind::Local => local_queued_before.unwrap_or(i64::MAX),
                TaskKind::Global => i64::MAX,
            };
            let Some(row) = self.next_queued(&mut tx, kind, before).await? else { continue };
            let user: String = row.get("user_id");
            let task_id: String = row.get("id");
            let job_id: String = row.get("job_id");
            let lease_id = random_hex(8);
            let taken = sqlx::query(
                "UPDATE tasks SET state = 'leased', lease_id = $2, worker = $3, lease_deadline = $4, \
                 attempts = attempts + 1, progress_iter = 0, updated_at = $5 WHERE id = $1 AND state = 'queued'",
            )
            .bind(&task_id)
            .bind(&lease_id)
            .bind(worker)
            .bind(now + p.ttl_ms)
            .bind(now)
            .execute(&mut *tx)
            .await?
            .rows_affected();
            if taken != 1 {
                // Not queued any more (the row was locked or read before it changed).
                continue;
            }
            let job = sqlx::query("SELECT state, spec, input FROM jobs WHERE id = $1")
                .bind(&job_id)
                .fetch_one(&mut *tx)
                .await?;
            let state = decode("job state", job.get("state"), JobState::parse)?;
            if let Some(next) = lifecycle::on_lease(state) {
                set_state(&mut tx, &job_id, next).await?;
            }
            // A serve counter, not a clock: two leases in one millisecond still rotate.
            sqlx::query("UPDATE users SET last_served = (SELECT MAX(last_served) + 1 FROM users) WHERE id = $1")
                .bind(&user)
                .execute(&mut *tx)
                .await?;
            let spec: JobSpec =
                serde_json::from_str(job.get::<&str, _>("spec")).map_err(|e| sqlx::Error::Decode(Box::new(e)))?;
            // What was validated; a row from before input records: its spec.
            let input = match job.get::<Option<&str>, _>("input") {
                Some(json) => InputRecord::parse(json).map_err(|e| sqlx::Error::Decode(e.into()))?,
                None => InputRecord::legacy(&spec, &p.mask_sizes()),
            };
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
            let mask = match input.mask {
                MaskRecord::Shape { name } => MaskRef::Builtin { name },
                MaskRecord::Upload { sizes, dropped_specks, .. } => {
                    MaskRef::Stored { url: format!("/v1/worker/jobs/{job_id}/mask"), sizes, dropped_specks }
                }
            };
            return Ok(Some(Leased {
                attempt: row.get::<i64, _>("attempts") as u32 + 1,
                payload: TaskPayload {
                    word: input.word,
                    script: input.script,
                    font: input.font,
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

    /// Why a call under `lease` was not applied: the job was cancelled under it, or the
    /// lease is simply not current.
    pub(super) async fn why_not(&self, task: &str, lease: &str) -> sqlx::Result<Under> {
        let row = sqlx::query("SELECT state, lease_id FROM tasks WHERE id = $1")
            .bind(task)
            .fetch_optional(&self.write)
            .await?;
        let Some(row) = row else { return Ok(Under::Stale) };
        let state = decode("task state", row.get("state"), TaskState::parse)?;
        let same_lease = row.get::<Option<&str>, _>("lease_id") == Some(lease);
        Ok(if state == TaskState::Cancelled && same_lease { Under::Cancelled } else { Under::Stale })
    }
}

#[cfg(test)]
mod tests {
    use mst_proto::TaskKind;

    use super::Policy;
    use crate::store::users::Role;
    use crate::store::{Store, new_id};

    const POLICY: Policy = Policy { ttl_ms: 10_000, max_attempts: 3, canvas: 256, local_canvas: 512 };

    /// A job refining one global candidate: its local task queued at `queued_at`.
    async fn local_task(store: &Store, user: &str, queued_at: i64) -> String {
        let id = new_id('j');
        sqlx::query(
            "INSERT INTO jobs (id, user_id, state, word, mask, spec, candidates, top_n, local_status, created_at, \
             updated_at) VALUES ($1, $2, 'local', 'SHARK', 'shape:shark', '{\"word\":\"SHARK\"}', 1, 1, 'running', 0, 0)",
        )
        .bind(&id)
        .bind(user)
        .execute(&store.write)
        .await
        .unwrap();
        sqlx::query(
            "INSERT INTO tasks (id, job_id, user_id, kind, seed, state, result, hull_iou, score, created_at, \
             updated_at) VALUES ($1, $2, $3, 'global', 0, 'done', '{}', 0.5, 0.5, 0, 0)",
        )
        .bind(format!("{id}.g0"))
        .bind(&id)
        .bind(user)
        .execute(&store.write)
        .await
        .unwrap();
        sqlx::query(
            "INSERT INTO tasks (id, job_id, user_id, kind, seed, state, source_task, created_at, updated_at) \
             VALUES ($1, $2, $3, 'local', 0, 'queued', $4, $5, $5)",
        )
        .bind(format!("{id}.l0"))
        .bind(&id)
        .bind(user)
        .bind(format!("{id}.g0"))
        .bind(queued_at)
        .execute(&store.write)
        .await
        .unwrap();
        format!("{id}.l0")
    }

    /// A CPU worker's local lease waits for the task's age, counted from when it was queued.
    #[tokio::test]
    async fn a_local_task_goes_to_a_cpu_worker_only_once_it_has_waited() {
        let dir = std::env::temp_dir().join(format!("mst-lease-{}", crate::store::random_hex(6)));
        let store = Store::open(&dir).await.unwrap();
        let (user, _) = store.create_user("alice", Role::User).await.unwrap().unwrap();
        let task = local_task(&store, &user.id, 50_000).await;
        let local = [TaskKind::Local];
        assert!(store.lease_waiting(&local, "cpu", POLICY, Some(49_999)).await.unwrap().is_none(), "too young");
        let leased = store.lease_waiting(&local, "cpu", POLICY, Some(50_000)).await.unwrap().expect("old enough");
        assert_eq!(leased.task_id, task);
        // Without a cutoff (a GPU worker, or none present) at once.
        let second = local_task(&store, &user.id, i64::MAX - 1).await;
        assert_eq!(store.lease(&local, "gpu", POLICY).await.unwrap().map(|t| t.task_id), Some(second));
        drop(store);
        let _ = std::fs::remove_dir_all(dir);
    }
}
