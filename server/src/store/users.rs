//! Users, roles and API keys. Keys are shown once and stored as sha256 hashes.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use sqlx::Row;

use super::{Store, new_id, now_ms, random_hex};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    User,
    Admin,
    Worker,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::User => "user",
            Role::Admin => "admin",
            Role::Worker => "worker",
        }
    }
    pub fn parse(s: &str) -> Option<Role> {
        match s {
            "user" => Some(Role::User),
            "admin" => Some(Role::Admin),
            "worker" => Some(Role::Worker),
            _ => None,
        }
    }
}

#[derive(Debug, Clone)]
pub struct User {
    pub id: String,
    pub name: String,
    pub role: Role,
}

pub fn hash_key(key: &str) -> String {
    super::hex(&Sha256::digest(key.as_bytes()))
}

/// A fresh bearer key: `mst_` + 32 random hex digits (128 bits).
pub fn new_key() -> String {
    format!("mst_{}", random_hex(16))
}

impl Store {
    pub async fn user_count(&self) -> sqlx::Result<i64> {
        sqlx::query_scalar("SELECT COUNT(*) FROM users").fetch_one(&self.read).await
    }

    /// Creates a user with one key; returns the user and the plain key (shown once).
    /// `Ok(None)` when the name is taken.
    pub async fn create_user(&self, name: &str, role: Role) -> sqlx::Result<Option<(User, String)>> {
        let id = new_id('u');
        let key = new_key();
        let now = now_ms();
        let mut tx = self.write.begin().await?;
        let inserted = sqlx::query(
            "INSERT INTO users (id, name, role, created_at) VALUES ($1, $2, $3, $4) ON CONFLICT (name) DO NOTHING",
        )
        .bind(&id)
        .bind(name)
        .bind(role.as_str())
        .bind(now)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if inserted == 0 {
            return Ok(None);
        }
        sqlx::query("INSERT INTO api_keys (key_hash, user_id, created_at) VALUES ($1, $2, $3)")
            .bind(hash_key(&key))
            .bind(&id)
            .bind(now)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(Some((User { id, name: name.to_string(), role }, key)))
    }

    /// Makes `key` a key of user `name` with `role` (creating the user if needed), as
    /// every replica does at start with a deployment's admin secret: idempotent, and safe
    /// when replicas start together.
    pub async fn ensure_key(&self, name: &str, role: Role, key: &str) -> sqlx::Result<()> {
        self.retrying(|| async {
            let mut tx = self.write.begin().await?;
            sqlx::query(
                "INSERT INTO users (id, name, role, created_at) VALUES ($1, $2, $3, $4) ON CONFLICT (name) DO NOTHING",
            )
            .bind(new_id('u'))
            .bind(name)
            .bind(role.as_str())
            .bind(now_ms())
            .execute(&mut *tx)
            .await?;
            let (id, stored_role): (String, String) =
                sqlx::query_as("SELECT id, role FROM users WHERE name = $1").bind(name).fetch_one(&mut *tx).await?;
            if stored_role != role.as_str() {
                return Err(sqlx::Error::Protocol(format!(
                    "user '{name}' exists with role {stored_role}, not {}",
                    role.as_str()
                )));
            }
            sqlx::query(
                "INSERT INTO api_keys (key_hash, user_id, created_at) VALUES ($1, $2, $3) ON CONFLICT (key_hash) DO NOTHING",
            )
            .bind(hash_key(key))
            .bind(&id)
            .bind(now_ms())
            .execute(&mut *tx)
            .await?;
            tx.commit().await
        })
        .await
    }

    /// Replaces every key of user `name` (creating the user if needed) with a new one.
    /// Used for the embedded workers' internal key at each start.
    pub async fn rotate_key(&self, name: &str, role: Role) -> sqlx::Result<String> {
        if let Some((_, key)) = self.create_user(name, role).await? {
            return Ok(key);
        }
        let key = new_key();
        let mut tx = self.write.begin().await?;
        let id: String =
            sqlx::query_scalar("SELECT id FROM users WHERE name = $1").bind(name).fetch_one(&mut *tx).await?;
        sqlx::query("DELETE FROM api_keys WHERE user_id = $1").bind(&id).execute(&mut *tx).await?;
        sqlx::query("INSERT INTO api_keys (key_hash, user_id, created_at) VALUES ($1, $2, $3)")
            .bind(hash_key(&key))
            .bind(&id)
            .bind(now_ms())
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(key)
    }

    /// The user a bearer key belongs to.
    pub async fn user_by_key(&self, key: &str) -> sqlx::Result<Option<User>> {
        let row = sqlx::query(
            "SELECT u.id, u.name, u.role FROM api_keys k JOIN users u ON u.id = k.user_id WHERE k.key_hash = $1",
        )
        .bind(hash_key(key))
        .fetch_optional(&self.read)
        .await?;
        Ok(row.and_then(|r| {
            Some(User { id: r.get("id"), name: r.get("name"), role: Role::parse(r.get::<&str, _>("role"))? })
        }))
    }
}

impl Store {
    /// Row counts of every table (admin stats; tests use it to show nothing changed).
    pub async fn table_counts(&self) -> sqlx::Result<Vec<(&'static str, i64)>> {
        let mut out = Vec::new();
        for (name, sql) in [
            ("users", "SELECT COUNT(*) FROM users"),
            ("api_keys", "SELECT COUNT(*) FROM api_keys"),
            ("jobs", "SELECT COUNT(*) FROM jobs"),
            ("tasks", "SELECT COUNT(*) FROM tasks"),
            ("events", "SELECT COUNT(*) FROM events"),
            ("inflight", "SELECT CAST(COALESCE(SUM(inflight), 0) AS BIGINT) FROM users"),
        ] {
            out.push((name, sqlx::query_scalar(sql).fetch_one(&self.read).await?));
        }
        Ok(out)
    }
}
