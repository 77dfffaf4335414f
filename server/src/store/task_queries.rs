//! Read-only task queries: queue depth (metrics), the admin audit of a job's tasks, and
//! the task behind a candidate or result download.

use mst_proto::{JobState, TaskKind};
use sqlx::Row;

use super::{Store, decode};
use crate::lifecycle::TaskState;
use crate::ranking::rank_order;

impl Store {
    /// Queued tasks per kind (for /metrics).
    pub async fn queue_depth(&self) -> sqlx::Result<Vec<(TaskKind, i64)>> {
        let rows: Vec<(String, i64)> =
            sqlx::query_as("SELECT kind, COUNT(*) FROM tasks WHERE state = 'queued' GROUP BY kind")
                .fetch_all(&self.read)
                .await?;
        rows.into_iter().map(|(k, n)| Ok((decode("task kind", &k, TaskKind::parse)?, n))).collect()
    }

    /// Every task of a job (admin view: attempts, completions, state, worker).
    pub async fn job_tasks(&self, job: &str) -> sqlx::Result<Vec<serde_json::Value>> {
        let rows = sqlx::query(
            "SELECT id, kind, seed, state, attempts, completions, worker, error FROM tasks WHERE job_id = $1 \
             ORDER BY kind, seed",
        )
        .bind(job)
        .fetch_all(&self.read)
        .await?;
        rows.iter()
            .map(|r| {
                Ok(serde_json::json!({
                    "id": r.get::<String, _>("id"),
                    "kind": decode("task kind", r.get("kind"), TaskKind::parse)?.as_str(),
                    "seed": r.get::<i64, _>("seed"),
                    "state": decode("task state", r.get("state"), TaskState::parse)?.as_str(),
                    "attempts": r.get::<i64, _>("attempts"),
                    "completions": r.get::<i64, _>("completions"),
                    "worker": r.get::<Option<String>, _>("worker"),
                    "error": r.get::<Option<String>, _>("error"),
                }))
            })
            .collect()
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
        let state = decode("job state", row.get("state"), JobState::parse)?;
        if state != JobState::Succeeded || rank == 0 || rank as i64 > row.get::<i64, _>("top_n") {
            return Ok(None);
        }
        let level = super::job_views::results_level(row.get("results_level"))?;
        sqlx::query_scalar(concat!(
            "SELECT id FROM tasks WHERE job_id = $1 AND kind = $2 AND state = 'done' ORDER BY ",
            rank_order!(),
            " LIMIT 1 OFFSET $3"
        ))
        .bind(job)
        .bind(level.as_str())
        .bind(rank as i64 - 1)
        .fetch_optional(&self.read)
        .await
    }
}
