//! The store: every piece of service state lives here, so a restarted server resumes.
//!
//! SQLite in WAL mode by default. Writes go through a pool of one connection (SQLite
//! has one writer anyway; queueing in the pool is cheaper than SQLITE_BUSY retries),
//! reads through a pool of several (WAL readers never block the writer). Queries are
//! plain runtime SQL with binds, written to run unchanged on PostgreSQL.
//!
//! - [`users`]: users, roles, hashed API keys;
//! - [`input`]: a job's validated input record (versioned JSON in `jobs.input`);
//! - [`masks`]: an upload's canvases, binarised once at submit (`job_masks`);
//! - [`submit`]: submission, group-committed (one transaction per batch of jobs);
//! - [`jobs`]: the submitted record, cancel, a job's terminal and state moves;
//! - [`job_views`]: what clients read: one job's view and pages of them;
//! - [`leases`]: granting a lease, heartbeats, hand-backs (the lease guard);
//! - [`outcomes`]: a task's end under its lease (complete, fail, expiry);
//! - [`advance`]: moving a job along, as [`crate::lifecycle::next_step`] says;
//! - [`task_queries`]: read-only task queries (results to download, the admin audit);
//! - [`events`]: the per-job event log behind the SSE stream;
//! - [`signin`]: the studio's one-time sign-in tokens (hashed).

pub mod advance;
pub mod events;
pub mod input;
pub mod job_views;
pub mod jobs;
pub mod leases;
pub mod masks;
pub mod outcomes;
pub mod signin;
pub mod submit;
pub mod task_queries;
pub mod users;

use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous};

pub type Db = sqlx::Sqlite;

/// Read connections. Each is a thread: on a small machine more of them add scheduling
/// noise rather than throughput (reads take ~0.1 ms).
const READERS: u32 = 4;
pub type Tx<'a> = sqlx::Transaction<'a, Db>;

#[derive(Clone)]
pub struct Store {
    /// One connection: all writes.
    pub write: SqlitePool,
    /// Several connections: reads.
    pub read: SqlitePool,
    /// Submissions, batched into shared transactions by [`submit::run`].
    submits: tokio::sync::mpsc::Sender<submit::Pending>,
}

impl Store {
    /// Opens (creating if needed) `DATA_DIR/mst.db` and applies the embedded migrations.
    pub async fn open(data_dir: &Path) -> anyhow::Result<Store> {
        std::fs::create_dir_all(data_dir)?;
        let url = format!("sqlite://{}", data_dir.join("mst.db").display());
        let opts = SqliteConnectOptions::from_str(&url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(Duration::from_secs(10))
            .foreign_keys(true)
            .pragma("cache_size", "-16000");
        let write = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .acquire_timeout(Duration::from_secs(30))
            .connect_with(opts.clone())
            .await?;
        sqlx::migrate!("./migrations").run(&write).await?;
        let read = SqlitePoolOptions::new()
            .max_connections(READERS)
            .min_connections(2)
            .connect_with(opts.read_only(true))
            .await?;
        let (tx, rx) = tokio::sync::mpsc::channel(4096);
        let store = Store { write, read, submits: tx };
        tokio::spawn(submit::run(store.clone(), rx));
        Ok(store)
    }

    /// Flushes the WAL into the main file (on graceful shutdown).
    pub async fn close(&self) {
        let _ = sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)").execute(&self.write).await;
        self.read.close().await;
        self.write.close().await;
    }
}

/// Decodes an enum column. A value this build does not know means a corrupt store or
/// one written by a newer build: that is an error (logged where it surfaces), never a
/// guess such as "failed".
pub fn decode<T>(column: &str, raw: &str, parse: impl Fn(&str) -> Option<T>) -> sqlx::Result<T> {
    parse(raw).ok_or_else(|| sqlx::Error::Decode(format!("the store holds an unknown {column} '{raw}'").into()))
}

/// Unix milliseconds.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_millis() as i64).unwrap_or(0)
}

/// Random lowercase hex of `bytes` bytes.
pub fn random_hex(bytes: usize) -> String {
    use rand::RngCore;
    let mut buf = vec![0u8; bytes];
    rand::rng().fill_bytes(&mut buf);
    hex(&buf)
}

pub fn hex(bytes: &[u8]) -> String {
    const D: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(D[(b >> 4) as usize] as char);
        s.push(D[(b & 15) as usize] as char);
    }
    s
}

/// A time-sortable id: prefix, 12 hex digits of milliseconds, 4 of a per-millisecond
/// sequence (so ids made by this process strictly increase), 4 random.
/// Sorting ids sorts by creation time, which gives cursors and FIFO order for free.
pub fn new_id(prefix: char) -> String {
    static LAST: std::sync::Mutex<(i64, u32)> = std::sync::Mutex::new((0, 0));
    let (ms, seq) = {
        let mut last = LAST.lock().unwrap_or_else(|e| e.into_inner());
        let now = now_ms().max(last.0);
        *last = if now == last.0 { (now, last.1 + 1) } else { (now, 0) };
        if last.1 > 0xffff {
            *last = (now + 1, 0);
        }
        *last
    };
    format!("{prefix}{ms:012x}{seq:04x}{}", random_hex(2))
}

/// Whether `s` is shaped like an id [`new_id`] makes (so odd paths never reach SQL).
pub fn is_id(prefix: char, s: &str) -> bool {
    s.len() == 21 && s.starts_with(prefix) && s[1..].bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// Whether `s` is a task id: `JOB.gN` or `JOB.lN`.
pub fn is_task_id(s: &str) -> bool {
    let Some((job, rest)) = s.split_once('.') else { return false };
    is_id('j', job)
        && rest.len() >= 2
        && rest.len() <= 14 // 'g' + a seed up to bounds::MAX_SEED (13 digits)
        && (rest.starts_with('g') || rest.starts_with('l'))
        && rest[1..].bytes().all(|b| b.is_ascii_digit())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_well_formed_and_strictly_increasing() {
        let ids: Vec<String> = (0..2000).map(|_| new_id('j')).collect();
        assert!(ids.iter().all(|id| is_id('j', id)), "{}", ids[0]);
        assert!(ids.windows(2).all(|w| w[0] < w[1]), "sorting ids sorts by creation");
        let task = format!("{}.g12", ids[0]);
        assert!(is_task_id(&task));
    }

    #[test]
    fn malformed_ids_are_refused() {
        for bad in
            ["", "j", "../../etc/passwd", "j01a272b54c6cea53568Z", "u01a272b54c6cea535680", "j01a272b54c6cea535680x"]
        {
            assert!(!is_id('j', bad), "{bad}");
        }
        for bad in [
            "j01a272b54c6cea535680",
            "j01a272b54c6cea535680.x1",
            "j01a272b54c6cea535680.g",
            "j01a272b54c6cea535680.g12345678901234",
            "j01a272b54c6cea535680.g12a",
            "x.g1",
        ] {
            assert!(!is_task_id(bad), "{bad}");
        }
        for good in ["j01a272b54c6cea535680.g0", "j01a272b54c6cea535680.l3", "j01a272b54c6cea535680.g1099511627776"] {
            assert!(is_task_id(good), "{good}");
        }
    }
}
