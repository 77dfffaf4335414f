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
use super::{Dialect, Store, Tx, now_ms};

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
    // One statement; on PostgreSQL the rows stay locked to the commit (taken in id
    // order): no other replica's batch reads these counts until this one has added.
    let mut sql = String::from("SELECT id, inflight FROM users WHERE id IN (");
    sql.push_str(&placeholders(1, users.len()));
    sql.push_str(") ORDER BY id");
    if store.dialect() == Dialect::Postgres {
        sql.push_str(" FOR UPDATE");
    }
    let mut q = sqlx::query_as::<_, (String, i64)>(sqlx::AssertSqlSafe(sql));
    for u in &users {
        q = q.bind(*u);
    }
    let counts: HashMap<String, i64> = q.fetch_all(&mut *tx).await?.into_iter().collect();
    for user in users {
        inflight.insert(user, (counts.get(user).copied().unwrap_or(0), 0));
    }
    // The cap, in submission order; then one INSERT for the jobs that fit.
    let mut fits: Vec<&NewJob> = Vec::with_capacity(jobs.len());
    let mut out: Vec<Option<Submitted>> = Vec::with_capacity(jobs.len());
    for j in jobs {
        let slot = inflight.get_mut(j.user_id.as_str()).expect("user read above");
        if slot.0 + slot.1 >= j.inflight_cap {
            out.push(Some(Submitted::TooMany));
        } else {
            slot.1 += 1;
            fits.push(j);
            out.push(None);
        }
    }
    let inserted = insert_jobs(&mut tx, &fits, now).await?;
    let created: Vec<&NewJob> = fits.iter().copied().filter(|j| inserted.contains(&j.id)).collect();
    for j in &created {
        for (size, png) in &j.masks {
            sqlx::query("INSERT INTO job_masks (job_id, size, png) VALUES ($1, $2, $3)")
                .bind(&j.id)
                .bind(*size as i64)
                .bind(png)
                .execute(&mut *tx)
                .await?;
        }
    }
    insert_tasks(&mut tx, &created, now).await?;
    insert_first_events(&mut tx, &created, now).await?;
    let mut added: HashMap<&str, i64> = HashMap::new();
    for j in &created {
        *added.entry(j.user_id.as_str()).or_default() += 1;
    }
    if !added.is_empty() {
        // One statement: inflight + CASE id WHEN user THEN n … END.
        let mut sql = String::from("UPDATE users SET inflight = inflight + CASE id");
        for i in 0..added.len() {
            sql.push_str(&format!(" WHEN ${} THEN ${}", 2 * i + 1, 2 * i + 2));
        }
        sql.push_str(" ELSE 0 END WHERE id IN (");
        sql.push_str(&placeholders(2 * added.len() + 1, added.len()));
        sql.push(')');
        let mut q = sqlx::query(sqlx::AssertSqlSafe(sql));
        for (user, n) in &added {
            q = q.bind(*user).bind(*n);
        }
        for user in added.keys() {
            q = q.bind(*user);
        }
        q.execute(&mut *tx).await?;
    }
    tx.commit().await?;
    let mut fitting = fits.iter();
    Ok(out
        .into_iter()
        .map(|o| {
            o.unwrap_or_else(|| {
                let j = fitting.next().expect("one per fitting job");
                // Not inserted: its Idempotency-Key was taken meanwhile.
                if inserted.contains(&j.id) { Submitted::Created(j.id.clone()) } else { Submitted::Conflict }
            })
        })
        .collect())
}

/// `$first, …` for `n` binds (built from numbers only).
fn placeholders(first: usize, n: usize) -> String {
    (first..first + n).map(|i| format!("${i}")).collect::<Vec<_>>().join(", ")
}

/// Rows per multi-row INSERT: within SQLite's 32,766 bound parameters at 12 a row.
const ROWS_PER_INSERT: usize = 1_000;

/// The job rows (each with its first event already counted), one statement per
/// [`ROWS_PER_INSERT`]; the ids actually inserted (a taken Idempotency-Key is not).
async fn insert_jobs(tx: &mut Tx<'_>, jobs: &[&NewJob], now: i64) -> sqlx::Result<std::collections::HashSet<String>> {
    let mut inserted = std::collections::HashSet::new();
    for chunk in jobs.chunks(ROWS_PER_INSERT / 4) {
        let mut sql = String::from(
            "INSERT INTO jobs (id, user_id, state, word, mask, spec, candidates, top_n, local_status, idem_key, \
             spec_hash, event_seq, created_at, updated_at, input) VALUES ",
        );
        for i in 0..chunk.len() {
            let b = 1 + i * 11;
            if i > 0 {
                sql.push_str(", ");
            }
            sql.push_str(&format!(
                "(${}, ${}, 'queued', ${}, ${}, ${}, ${}, ${}, ${}, ${}, ${}, 1, $1, $1, ${})",
                b + 1,
                b + 2,
                b + 3,
                b + 4,
                b + 5,
                b + 6,
                b + 7,
                b + 8,
                b + 9,
                b + 10,
                b + 11
            ));
        }
        sql.push_str(" ON CONFLICT (user_id, idem_key) DO NOTHING RETURNING id");
        // Built from numbers only; one cached statement per distinct batch size.
        let mut q = sqlx::query_scalar::<_, String>(sqlx::AssertSqlSafe(sql)).bind(now);
        for j in chunk {
            q = q
                .bind(&j.id)
                .bind(&j.user_id)
                .bind(&j.spec.word)
                .bind(&j.mask)
                .bind(serde_json::to_string(&j.spec).unwrap_or_default())
                .bind(j.spec.candidates as i64)
                .bind(j.spec.top as i64)
                .bind(j.local.as_str())
                .bind(&j.idem_key)
                .bind(&j.spec_hash)
                .bind(j.input.to_json());
        }
        inserted.extend(q.fetch_all(&mut **tx).await?);
    }
    Ok(inserted)
}

/// Every new job's first event (`queued`), in one statement per chunk.
async fn insert_first_events(tx: &mut Tx<'_>, jobs: &[&NewJob], now: i64) -> sqlx::Result<()> {
    for chunk in jobs.chunks(ROWS_PER_INSERT) {
        let mut sql = String::from("INSERT INTO events (job_id, seq, kind, data, created_at) VALUES ");
        for i in 0..chunk.len() {
            if i > 0 {
                sql.push_str(", ");
            }
            sql.push_str(&format!(
                "(${}, 1, 'state', '{{\"type\":\"state\",\"state\":\"queued\",\"message\":null}}', $1)",
                i + 2
            ));
        }
        let mut q = sqlx::query(sqlx::AssertSqlSafe(sql)).bind(now);
        for j in chunk {
            q = q.bind(&j.id);
        }
        q.execute(&mut **tx).await?;
    }
    Ok(())
}
