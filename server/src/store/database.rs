//! Which database the store runs on: `--database URL`.
//!
//! `sqlite://PATH` (the default, `DATA_DIR/mst.db`) is the single-machine store: one
//! writer connection, several readers, WAL. `postgres://…` is the shared store that
//! several server replicas run on; its pool size is the URL's `max_connections`
//! parameter (default: twice the cores, at least 4), and TLS (`sslmode`, `sslrootcert`, …) and everything else in
//! the URL go to the driver as they are.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use sqlx::postgres::PgConnectOptions;

/// The SQL dialect a query is written for, where the two differ (row locks).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    Sqlite,
    Postgres,
}

/// A parsed `--database` URL.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Database {
    Sqlite { path: PathBuf },
    Postgres { url: String, max_connections: u32 },
}

/// Connections per replica on PostgreSQL unless the URL says otherwise: twice this
/// machine's cores, at least 4. More connections than the server can drive only queue
/// inside PostgreSQL (measured on 2 cores with two replicas and 64 clients: GET-job p99
/// 15–17 ms with 4 a replica, 19–20 ms with 8, 31–35 ms with 16).
fn default_pg_connections() -> u32 {
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get() as u32);
    (2 * cores).clamp(4, 64)
}

impl Database {
    /// The default: `DATA_DIR/mst.db`.
    pub fn in_data_dir(data: &Path) -> Database {
        Database::Sqlite { path: data.join("mst.db") }
    }

    /// Parses `--database`: the error is a sentence naming what is wrong.
    ///
    /// ```
    /// use mst_server::store::database::Database;
    /// let db = Database::parse("postgres://mst@db:5432/mst?max_connections=8&sslmode=require").unwrap();
    /// assert_eq!(db.redacted(), "postgres://mst@db:5432/mst?sslmode=require");
    /// assert!(Database::parse("mysql://db/mst").unwrap_err().contains("sqlite:// or postgres://"));
    /// ```
    pub fn parse(url: &str) -> Result<Database, String> {
        if let Some(path) = url.strip_prefix("sqlite://") {
            if path.is_empty() {
                return Err("--database sqlite:// needs a file path, e.g. sqlite://./data/mst.db".into());
            }
            return Ok(Database::Sqlite { path: PathBuf::from(path) });
        }
        if !(url.starts_with("postgres://") || url.starts_with("postgresql://")) {
            return Err(format!("--database must start with sqlite:// or postgres://, not '{}'", scheme_of(url)));
        }
        let mut parsed = url::Url::parse(url).map_err(|e| format!("--database is not a valid URL: {e}"))?;
        let mut max_connections = default_pg_connections();
        let mut kept: Vec<(String, String)> = Vec::new();
        for (k, v) in parsed.query_pairs() {
            if k == "max_connections" {
                max_connections = v
                    .parse::<u32>()
                    .ok()
                    .filter(|n| (1..=1000).contains(n))
                    .ok_or_else(|| format!("--database: max_connections must be 1 to 1000, not '{v}'"))?;
            } else {
                kept.push((k.into_owned(), v.into_owned()));
            }
        }
        parsed.set_query(None);
        if !kept.is_empty() {
            parsed.query_pairs_mut().extend_pairs(kept);
        }
        let url = parsed.to_string();
        PgConnectOptions::from_str(&url).map_err(|e| format!("--database: {e}"))?;
        Ok(Database::Postgres { url, max_connections })
    }

    pub fn dialect(&self) -> Dialect {
        match self {
            Database::Sqlite { .. } => Dialect::Sqlite,
            Database::Postgres { .. } => Dialect::Postgres,
        }
    }

    /// The URL without its password, for logs and error messages.
    pub fn redacted(&self) -> String {
        match self {
            Database::Sqlite { path } => format!("sqlite://{}", path.display()),
            Database::Postgres { url, .. } => match url::Url::parse(url) {
                Ok(mut u) => {
                    if u.password().is_some() {
                        let _ = u.set_password(Some("***"));
                    }
                    u.to_string()
                }
                Err(_) => "postgres://…".into(),
            },
        }
    }
}

/// The part before `://`, or a short prefix, for the error message.
fn scheme_of(url: &str) -> String {
    match url.split_once("://") {
        Some((scheme, _)) => format!("{scheme}://"),
        None => url.chars().take(24).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqlite_and_postgres_urls() {
        assert_eq!(Database::parse("sqlite:///tmp/x.db").unwrap(), Database::Sqlite { path: "/tmp/x.db".into() });
        let Database::Postgres { url, max_connections } =
            Database::parse("postgres://u:secret@h:5433/d?sslmode=disable").unwrap()
        else {
            panic!("postgres")
        };
        assert_eq!(url, "postgres://u:secret@h:5433/d?sslmode=disable");
        assert_eq!(max_connections, default_pg_connections());
        let db = Database::parse("postgres://u:secret@h/d?max_connections=4").unwrap();
        assert_eq!(db.redacted(), "postgres://u:***@h/d");
        assert!(matches!(db, Database::Postgres { max_connections: 4, .. }));
    }

    #[test]
    fn bad_urls_are_named() {
        for (bad, says) in [
            ("sqlite://", "needs a file path"),
            ("mysql://h/d", "not 'mysql://'"),
            ("./data/mst.db", "sqlite:// or postgres://"),
            ("postgres://h/d?max_connections=0", "max_connections must be 1 to 1000"),
            ("postgres://h/d?sslmode=sometimes", "--database:"),
            ("postgres://[::1/d", "not a valid URL"),
        ] {
            let e = Database::parse(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
