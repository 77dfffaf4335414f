//! Retention: finished jobs older than a cut-off are deleted with everything they own
//! (tasks with their candidates, events, stored masks), so the store does not grow
//! forever. Run by the scheduler under `--keep-days` and by the admin purge.

use super::{Store, now_ms};

/// Jobs deleted per transaction: short transactions, so leasing never waits long.
const BATCH: i64 = 200;

/// What a purge deleted.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, serde::Serialize, utoipa::ToSchema)]
pub struct Purged {
    pub jobs: u64,
    pub tasks: u64,
    pub events: u64,
}

impl Store {
    /// Deletes jobs that finished more than `older_than_ms` ago. Jobs in flight are
    /// never touched, whatever their age.
    pub async fn purge_finished(&self, older_than_ms: i64) -> sqlx::Result<Purged> {
        let cutoff = now_ms() - older_than_ms;
        let mut total = Purged::default();
        loop {
            let batch = self.retrying(|| self.purge_batch(cutoff)).await?;
            total.jobs += batch.jobs;
            total.tasks += batch.tasks;
            total.events += batch.events;
            if batch.jobs < BATCH as u64 {
                return Ok(total);
            }
        }
    }

    async fn purge_batch(&self, cutoff: i64) -> sqlx::Result<Purged> {
        let mut tx = self.write.begin().await?;
        let ids: Vec<String> = sqlx::query_scalar(
            "SELECT id FROM jobs WHERE finished_at IS NOT NULL AND finished_at < $1 \
             AND state IN ('succeeded', 'failed', 'cancelled') ORDER BY finished_at LIMIT $2",
        )
        .bind(cutoff)
        .bind(BATCH)
        .fetch_all(&mut *tx)
        .await?;
        let mut out = Purged::default();
        for id in &ids {
            out.events +=
                sqlx::query("DELETE FROM events WHERE job_id = $1").bind(id).execute(&mut *tx).await?.rows_affected();
            out.tasks +=
                sqlx::query("DELETE FROM tasks WHERE job_id = $1").bind(id).execute(&mut *tx).await?.rows_affected();
            sqlx::query("DELETE FROM job_masks WHERE job_id = $1").bind(id).execute(&mut *tx).await?;
            out.jobs += sqlx::query("DELETE FROM jobs WHERE id = $1").bind(id).execute(&mut *tx).await?.rows_affected();
        }
        tx.commit().await?;
        Ok(out)
    }
}
