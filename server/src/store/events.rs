//! The per-job event log: every state change and every arriving candidate is a row,
//! so an SSE client can reconnect with `Last-Event-ID` and miss nothing, on any replica.

use mst_proto::JobEvent;
use sqlx::Row;

use super::{Store, Tx, now_ms};

impl Store {
    /// Events of `job_id` with seq > `after`, oldest first.
    pub async fn events_after(&self, job_id: &str, after: i64) -> sqlx::Result<Vec<(i64, JobEvent)>> {
        let rows = sqlx::query("SELECT seq, data FROM events WHERE job_id = $1 AND seq > $2 ORDER BY seq LIMIT 500")
            .bind(job_id)
            .bind(after)
            .fetch_all(&self.read)
            .await?;
        Ok(rows
            .into_iter()
            .filter_map(|r| {
                let data: &str = r.get("data");
                Some((r.get::<i64, _>("seq"), serde_json::from_str(data).ok()?))
            })
            .collect())
    }
}

/// Appends an event inside the caller's transaction (and bumps the job's updated_at).
pub async fn push(tx: &mut Tx<'_>, job_id: &str, event: &JobEvent) -> sqlx::Result<()> {
    let now = now_ms();
    let seq: i64 = sqlx::query_scalar(
        "UPDATE jobs SET event_seq = event_seq + 1, updated_at = $2 WHERE id = $1 RETURNING event_seq",
    )
    .bind(job_id)
    .bind(now)
    .fetch_one(&mut **tx)
    .await?;
    let kind = match event {
        JobEvent::State { .. } => "state",
        JobEvent::Progress { .. } => "progress",
        JobEvent::Candidate { .. } => "candidate",
        JobEvent::Result { .. } => "result",
    };
    sqlx::query("INSERT INTO events (job_id, seq, kind, data, created_at) VALUES ($1, $2, $3, $4, $5)")
        .bind(job_id)
        .bind(seq)
        .bind(kind)
        .bind(serde_json::to_string(event).unwrap_or_default())
        .bind(now)
        .execute(&mut **tx)
        .await?;
    Ok(())
}
