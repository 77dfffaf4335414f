//! The store: every piece of service state lives here, so a restarted server resumes.
//!
//! SQLite in WAL mode by default. Writes go through a pool of one connection (SQLite
//! has one writer anyway; queueing in the pool is cheaper than SQLITE_BUSY retries),
//! reads through a pool of several (WAL readers never block the writer). PostgreSQL
//! (`--database postgres://…`) is the store several replicas share. Queries are plain
//! runtime SQL with binds through sqlx's `Any` driver, written once for both; where the
//! dialects differ (row locks: `FOR UPDATE`, `SKIP LOCKED`) the query says so with
//! [`Dialect`].
//!
//! - [`database`]: the `--database` URL, the dialect;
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
//! - [`signin`]: the studio's one-time sign-in tokens (hashed);
//! - [`counters`]: the metrics counters every replica adds to;
//! - [`presence`]: which workers asked for work lately, GPU or not;
//! - [`retention`]: purging old finished jobs (`--keep-days`, the admin purge).

pub mod advance;
pub mod counters;
pub mod database;
pub mod events;
pub mod input;
pub mod job_views;
pub mod jobs;
pub mod leases;
pub mod masks;
pub mod outcomes;
pub mod presence;
pub mod retention;
pub mod signin;
pub mod submit;
pub mod task_queries;
pub mod users;

use std::path::Path;
use std::time::Duration;

use sqlx::AnyPool;
use sqlx::any::AnyPoolOptions;
use sqlx::migrate::MigrateError;

pub use database::{Database, Dialect};

pub type Db = sqlx::Any;

/// A query whose PostgreSQL form adds a row-lock clause (`FOR UPDATE`, `… SKIP LOCKED`):
/// SQLite has one writer, so a transaction there already holds everything it reads.
macro_rules! with_lock {
    ($dialect:expr, $sql:literal, $lock:literal) => {
        match $dialect {
            $crate::store::Dialect::Sqlite => $sql,
            $crate::store::Dialect::Postgres => concat!($sql, $lock),
        }
    };
}
pub(crate) use with_lock;
pub type Tx<'a> = sqlx::Transaction<'a, Db>;

/// SQLite read connections. Each is a thread: on a small machine more of them add
/// scheduling noise rather than throughput (reads take ~0.1 ms).
const READERS: u32 = 4;

/// How long a request waits for a free connection before it is answered 503.
const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(10);

#[derive(Clone)]
pub struct Store {
    /// SQLite: one connection, all writes. PostgreSQL: the pool, shared with `read`.
    pub write: AnyPool,
    /// SQLite: several read-only connections. PostgreSQL: the same pool as `write`.
    pub read: AnyPool,
    /// The database, for the LISTEN connection and messages (see [`Database::redacted`]).
    pub database: Database,
    /// Submissions, batched into shared transactions by [`submit::run`].
    submits: tokio::sync::mpsc::Sender<submit::Pending>,
}

/// Why the store could not open: each a sentence for the operator.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("cannot reach the database at {0}: {1}")]
    Unreachable(String, sqlx::Error),
    #[error(
        "the database at {0} was migrated by a newer mst-server (it has schema version {1}, this build knows up to \
         {2}): run the newer build, or restore a backup from before the upgrade"
    )]
    NewerSchema(String, i64, i64),
    #[error("migrating the database at {0}: {1}")]
    Migration(String, MigrateError),
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

impl Store {
    /// Opens (creating if needed) `DATA_DIR/mst.db`: the single-machine default.
    pub async fn open(data_dir: &Path) -> Result<Store, OpenError> {
        Store::connect(&Database::in_data_dir(data_dir)).await
    }

    /// Connects and applies this build's migrations (on PostgreSQL under the migrator's
    /// advisory lock, so replicas starting together migrate once). A database already
    /// migrated past this build is refused: an older replica beside a newer one would
    /// write rows the newer schema does not expect. Newer builds only add columns and
    /// tables, so during a rolling upgrade the old replicas keep working on the new schema
    /// until they are replaced.
    pub async fn connect(db: &Database) -> Result<Store, OpenError> {
        sqlx::any::install_default_drivers();
        let (write, read) = match db {
            Database::Sqlite { path } => {
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir)?;
                }
                let url = format!("sqlite://{}", path.display());
                let unreachable = |e| OpenError::Unreachable(db.redacted(), e);
                let write = sqlite_pool(1, true).connect(&format!("{url}?mode=rwc")).await.map_err(unreachable)?;
                migrate(&write, db).await?;
                let read = sqlite_pool(READERS, false).connect(&format!("{url}?mode=ro")).await.map_err(unreachable)?;
                (write, read)
            }
            Database::Postgres { url, max_connections } => {
                let pool = AnyPoolOptions::new()
                    .max_connections(*max_connections)
                    .min_connections(1)
                    .acquire_timeout(ACQUIRE_TIMEOUT)
                    .connect(url)
                    .await
                    .map_err(|e| OpenError::Unreachable(db.redacted(), e))?;
                migrate(&pool, db).await?;
                (pool.clone(), pool)
            }
        };
        let (tx, rx) = tokio::sync::mpsc::channel(4096);
        let store = Store { write, read, database: db.clone(), submits: tx };
        tokio::spawn(submit::run(store.clone(), rx));
        Ok(store)
    }

    /// The SQL dialect of [`Store::database`].
    pub fn dialect(&self) -> Dialect {
        self.database.dialect()
    }

    /// Flushes SQLite's WAL into the main file (on graceful shutdown); closes the pools.
    pub async fn close(&self) {
        if self.dialect() == Dialect::Sqlite {
            let _ = sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)").execute(&self.write).await;
        }
        self.read.close().await;
        self.write.close().await;
    }

    /// Runs `op` again when PostgreSQL aborted it for a deadlock between two
    /// replicas' transactions (a few times, then the error stands). SQLite has one
    /// writer and never deadlocks.
    pub async fn retrying<T, F, Fut>(&self, mut op: F) -> sqlx::Result<T>
    where
        F: FnMut() -> Fut,
        Fut: std::future::Future<Output = sqlx::Result<T>>,
    {
        let mut tries = 0;
        loop {
            match op().await {
                Err(e) if tries < 5 && is_conflict(&e) => {
                    tries += 1;
                    tracing::debug!("retrying after a conflict between transactions: {e}");
                    tokio::time::sleep(Duration::from_millis(5 << tries)).await;
                }
                other => return other,
            }
        }
    }
}

/// The dialect a transaction speaks (for [`with_lock!`] inside helpers handed a `Tx`).
pub fn dialect(tx: &Tx<'_>) -> Dialect {
    if tx.backend_name() == "PostgreSQL" { Dialect::Postgres } else { Dialect::Sqlite }
}

/// A deadlock (40P01) or serialization failure (40001): the transaction can be rerun.
pub fn is_conflict(e: &sqlx::Error) -> bool {
    matches!(e, sqlx::Error::Database(d) if matches!(d.code().as_deref(), Some("40P01" | "40001")))
}

/// The store's connections did not answer (as opposed to a query's own error): the
/// request is answered 503, and `/readyz` says not ready.
pub fn is_unavailable(e: &sqlx::Error) -> bool {
    matches!(e, sqlx::Error::Io(_) | sqlx::Error::PoolTimedOut | sqlx::Error::PoolClosed | sqlx::Error::Tls(_))
}

/// A pragma set per SQLite connection: WAL (the one writer never blocks readers),
/// `synchronous = NORMAL` (durable at checkpoints, safe in WAL), a busy timeout,
/// foreign keys, a 16 MB page cache.
fn sqlite_pool(connections: u32, writer: bool) -> AnyPoolOptions {
    AnyPoolOptions::new()
        .max_connections(connections)
        .min_connections(connections.min(2))
        .acquire_timeout(if writer { Duration::from_secs(30) } else { ACQUIRE_TIMEOUT })
        .after_connect(move |conn, _| {
            Box::pin(async move {
                use sqlx::Executor;
                if writer {
                    conn.execute("PRAGMA journal_mode = WAL").await?;
                }
                conn.execute(
                    "PRAGMA synchronous = NORMAL; PRAGMA busy_timeout = 10000; PRAGMA foreign_keys = ON; \
                     PRAGMA cache_size = -16000;",
                )
                .await?;
                Ok(())
            })
        })
}

/// This build's migrations for the dialect, with a clear refusal of a newer schema.
async fn migrate(pool: &AnyPool, db: &Database) -> Result<(), OpenError> {
    let migrator = match db.dialect() {
        Dialect::Sqlite => sqlx::migrate!("./migrations/sqlite"),
        Dialect::Postgres => sqlx::migrate!("./migrations/postgres"),
    };
    let known = migrator.iter().map(|m| m.version).max().unwrap_or(0);
    match migrator.run(pool).await {
        Ok(()) => Ok(()),
        Err(MigrateError::VersionMissing(v)) => Err(OpenError::NewerSchema(db.redacted(), v, known)),
        Err(e) => Err(OpenError::Migration(db.redacted(), e)),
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
