//! Submission with group commit. Each job is one job row (with its validated input
//! record), an upload's binarised canvases, its K task rows (one multi-row INSERT) and
//! its first event; jobs arriving together share one transaction
//! (up to [`BATCH`]), so the single writer commits once per batch instead of once per
//! job. The per-user in-flight cap is checked inside that transaction, against counts
//! read in it: on SQLite nothing else writes while the batch holds the writer; on
//! PostgreSQL the batch holds its users' rows locked (`FOR UPDATE`) to the commit.

use std::collections::HashMap;

use tokio::sync::{mpsc, oneshot};

use super::jobs::{NewJob, Submitted, insert_tasks};
use super::{Store, Tx, now_ms, with_lock};

/// Most jobs per transaction.
const BATCH: usize = 128;

pub(super) type Pending = (NewJob, oneshot::Sender<sqlx::Result<Submitted>>);

impl Store {
    /// Inserts a job and its K global tasks atomically, honouring idempotency and the
    /// per-user in-flight cap.
    pub async fn submit(&self, job: NewJob) -> sqlx::Result<Submitted> {
        if let Some(key) = &job.idem_key
            && let Some(found) = self.by_idem_key(&job.user_id, key, &job.spec_hash).await?
        {
            return Ok(found);
        }
        let (user, key, hash) = (job.user_id.clone(), job.idem_key.clone(), job.spec_hash.clone());
        let (tx, rx) = oneshot::channel();
        self.submits.send((job, tx)).await.map_err(|_| sqlx::Error::PoolClosed)?;
        match rx.await.map_err(|_| sqlx::Error::PoolClosed)?? {
            // Lost a race with the same Idempotency-Key: the other insert won.
            Submitted::Conflict => {
                let key = key.as_deref().unwrap_or_default();
                Ok(self.by_idem_key(&user, key, &hash).await?.unwrap_or(Submitted::Conflict))
            }
            other => Ok(other),
        }
    }
}

/// The batcher: owns submission writes until the channel closes.
pub(super) async fn run(store: Store, mut rx: mpsc::Receiver<Pending>) {
    let mut batch: Vec<Pending> = Vec::with_capacity(BATCH);
    while let Some(first) = rx.recv().await {
        batch.push(first);
        while batch.len() < BATCH {
            match rx.try_recv() {
                Ok(p) => batch.push(p),
                Err(_) => break,
            }
        }
        let jobs: Vec<&NewJob> = batch.iter().map(|(j, _)| j).collect();
        match store.retrying(|| insert_batch(&store, &jobs)).await {
            Ok(outcomes) => {
                for ((_, reply), o) in batch.drain(..).zip(outcomes) {
                    let _ = reply.send(Ok(o));
                }
            }
            Err(e) if batch.len() > 1 => {
                // One bad job must not sink the others: retry them one by one.
                tracing::warn!("batch of {} failed ({e}); retrying singly", batch.len());
                for (job, reply) in batch.drain(..) {
                    let one = [&job];
                    let r = store.retrying(|| insert_batch(&store, &one)).await.map(|mut o| o.remove(0));
                    let _ = reply.send(r);
                }
            }
            Err(e) => {
                for (_, reply) in batch.drain(..) {
                    let _ = reply.send(Err(sqlx::Error::Protocol(e.to_string())));
                }
            }
        }
    }
}

/// One transaction for `jobs`. `Submitted::Conflict` here means "the idempotency key
/// was taken meanwhile" and is resolved by the caller.
async fn insert_batch(store: &Store, jobs: &[&NewJob]) -> sqlx::Result<Vec<Submitted>> {
    let now = now_ms();
    let mut tx = store.write.begin().await?;
    let mut inflight: HashMap<&str, (i64, i64)> = HashMap::new(); // user → (current, added)
    // Users in one order, so two replicas' batches lock their rows without deadlock.
    let mut users: Vec<&str> = jobs.iter().map(|j| j.user_id.as_str()).collect();
    users.sort_unstable();
    users.dedup();
    for user in users {
        // On PostgreSQL the row stays locked to the commit: no other replica's batch
        // reads this count until this one has added to it.
        let n: i64 =
            sqlx::query_scalar(with_lock!(store.dialect, "SELECT inflight FROM users WHERE id = $1", " FOR UPDATE"))
                .bind(user)
                .fetch_optional(&mut *tx)
                .await?
                .unwrap_or(0);
        inflight.insert(user, (n, 0));
    }
    let mut out = Vec::with_capacity(jobs.len());
    for j in jobs {
        let slot = inflight.get_mut(j.user_id.as_str()).expect("user read above");
        if slot.0 + slot.1 >= j.inflight_cap {
            out.push(Submitted::TooMany);
            continue;
        }
        if !insert_one(&mut tx, j, now).await? {
            out.push(Submitted::Conflict);
            continue;
        }
        slot.1 += 1;
        out.push(Submitted::Created(j.id.clone()));
    }
    for (user, (_, added)) in inflight {
        if added > 0 {
            sqlx::query("UPDATE users SET inflight = inflight + $2 WHERE id = $1")
                .bind(user)
                .bind(added)
                .execute(&mut *tx)
                .await?;
        }
    }
    tx.commit().await?;
    Ok(out)
}

/// The job row (its first event already counted), its tasks, its first event.
async fn insert_one(tx: &mut Tx<'_>, job: &NewJob, now: i64) -> sqlx::Result<bool> {
    let spec_json = serde_json::to_string(&job.spec).unwrap_or_default();
    let inserted = sqlx::query(
        "INSERT INTO jobs (id, user_id, state, word, mask, spec, candidates, top_n, local_status, idem_key, \
         spec_hash, event_seq, created_at, updated_at, input) \
         VALUES ($1, $2, 'queued', $3, $4, $5, $6, $7, $8, $9, $10, 1, $11, $11, $12) \
         ON CONFLICT (user_id, idem_key) DO NOTHING",
    )
    .bind(&job.id)
    .bind(&job.user_id)
    .bind(&job.spec.word)
    .bind(&job.mask)
    .bind(&spec_json)
    .bind(job.spec.candidates as i64)
    .bind(job.spec.top as i64)
    .bind(job.local.as_str())
    .bind(&job.idem_key)
    .bind(&job.spec_hash)
    .bind(now)
    .bind(job.input.to_json())
    .execute(&mut **tx)
    .await?
    .rows_affected();
    if inserted == 0 {
        return Ok(false);
    }
    for (size, png) in &job.masks {
        sqlx::query("INSERT INTO job_masks (job_id, size, png) VALUES ($1, $2, $3)")
            .bind(&job.id)
            .bind(*size as i64)
            .bind(png)
            .execute(&mut **tx)
            .await?;
    }
    insert_tasks(tx, job, now).await?;
    sqlx::query(
        "INSERT INTO events (job_id, seq, kind, data, created_at) VALUES ($1, 1, 'state', \
         '{\"type\":\"state\",\"state\":\"queued\",\"message\":null}', $2)",
    )
    .bind(&job.id)
    .bind(now)
    .execute(&mut **tx)
    .await?;
    Ok(true)
}
