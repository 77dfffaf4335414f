//! One-time sign-in tokens for the studio: the link a loopback-bound server prints at
//! start (`crate::signin`). Only a token's sha256 is stored. Redeeming deletes the row
//! in the statement that reads it, inside the transaction that mints the key, so a
//! token works once — two racing redeems cannot both see it — and never after expiry.

use sqlx::Row;

use super::users::{Role, User, hash_key, new_key};
use super::{Store, now_ms, random_hex};

/// What redeeming a token gave.
#[derive(Debug)]
pub enum Redeemed {
    /// The token was good: its user and a new API key for them (shown once).
    Key(User, String),
    /// Unknown, used already, or expired (its row is gone now in every case).
    Refused,
}

impl Store {
    /// Forgets every sign-in token: a (re)start ends the links printed before it.
    pub async fn clear_signin_tokens(&self) -> sqlx::Result<()> {
        sqlx::query("DELETE FROM signin_tokens").execute(&self.write).await.map(|_| ())
    }

    /// A new one-time token for `user_id`, refused `ttl_ms` from now. 256 random bits.
    pub async fn create_signin_token(&self, user_id: &str, ttl_ms: i64) -> sqlx::Result<String> {
        let token = random_hex(32);
        let now = now_ms();
        sqlx::query("INSERT INTO signin_tokens (token_hash, user_id, expires_at, created_at) VALUES ($1, $2, $3, $4)")
            .bind(hash_key(&token))
            .bind(user_id)
            .bind(now.saturating_add(ttl_ms))
            .bind(now)
            .execute(&self.write)
            .await?;
        Ok(token)
    }

    /// Spends a token: deletes it and, if it was known and unexpired, mints an API key
    /// for its user in the same transaction.
    pub async fn redeem_signin_token(&self, token: &str) -> sqlx::Result<Redeemed> {
        let mut tx = self.write.begin().await?;
        let row = sqlx::query("DELETE FROM signin_tokens WHERE token_hash = $1 RETURNING user_id, expires_at")
            .bind(hash_key(token))
            .fetch_optional(&mut *tx)
            .await?;
        let now = now_ms();
        let Some(row) = row.filter(|r| r.get::<i64, _>("expires_at") > now) else {
            tx.commit().await?;
            return Ok(Redeemed::Refused);
        };
        let user_id: String = row.get("user_id");
        let user = sqlx::query("SELECT id, name, role FROM users WHERE id = $1")
            .bind(&user_id)
            .fetch_optional(&mut *tx)
            .await?
            .and_then(|r| {
                Some(User { id: r.get("id"), name: r.get("name"), role: Role::parse(r.get::<&str, _>("role"))? })
            });
        let Some(user) = user else {
            tx.commit().await?;
            return Ok(Redeemed::Refused);
        };
        let key = new_key();
        sqlx::query("INSERT INTO api_keys (key_hash, user_id, created_at) VALUES ($1, $2, $3)")
            .bind(hash_key(&key))
            .bind(&user.id)
            .bind(now)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(Redeemed::Key(user, key))
    }

    /// The user named `name`, if there is one.
    pub async fn user_by_name(&self, name: &str) -> sqlx::Result<Option<User>> {
        let row = sqlx::query("SELECT id, name, role FROM users WHERE name = $1")
            .bind(name)
            .fetch_optional(&self.read)
            .await?;
        Ok(row.and_then(|r| {
            Some(User { id: r.get("id"), name: r.get("name"), role: Role::parse(r.get::<&str, _>("role"))? })
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    async fn store() -> (Store, std::path::PathBuf) {
        let dir = std::env::temp_dir().join(format!("mst-signin-{}", random_hex(6)));
        (Store::open(&dir).await.unwrap(), dir)
    }

    #[tokio::test]
    async fn a_token_works_once_and_is_stored_only_as_its_hash() {
        let (store, dir) = store().await;
        let (admin, _) = store.create_user("admin", Role::Admin).await.unwrap().unwrap();
        let token = store.create_signin_token(&admin.id, 60_000).await.unwrap();
        assert_eq!(token.len(), 64);
        let stored: Vec<String> =
            sqlx::query_scalar("SELECT token_hash FROM signin_tokens").fetch_all(&store.read).await.unwrap();
        assert_eq!(stored, vec![hash_key(&token)], "the hash, never the token");

        let Redeemed::Key(user, key) = store.redeem_signin_token(&token).await.unwrap() else { panic!("refused") };
        assert_eq!((user.id.as_str(), user.role), (admin.id.as_str(), Role::Admin));
        assert_eq!(store.user_by_key(&key).await.unwrap().map(|u| u.id), Some(admin.id.clone()), "the key works");
        assert!(matches!(store.redeem_signin_token(&token).await.unwrap(), Redeemed::Refused), "a second use");
        assert!(matches!(store.redeem_signin_token("0").await.unwrap(), Redeemed::Refused), "an unknown token");
        let left: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM signin_tokens").fetch_one(&store.read).await.unwrap();
        assert_eq!(left, 0);
        store.close().await;
        let _ = std::fs::remove_dir_all(dir);
    }

    #[tokio::test]
    async fn an_expired_or_cleared_token_is_refused_and_mints_nothing() {
        let (store, dir) = store().await;
        let (admin, _) = store.create_user("admin", Role::Admin).await.unwrap().unwrap();
        let keys = || async {
            sqlx::query_scalar::<_, i64>("SELECT COUNT(*) FROM api_keys").fetch_one(&store.read).await.unwrap()
        };
        let before = keys().await;
        let expired = store.create_signin_token(&admin.id, -1).await.unwrap();
        assert!(matches!(store.redeem_signin_token(&expired).await.unwrap(), Redeemed::Refused));
        let cleared = store.create_signin_token(&admin.id, 60_000).await.unwrap();
        store.clear_signin_tokens().await.unwrap();
        assert!(matches!(store.redeem_signin_token(&cleared).await.unwrap(), Redeemed::Refused));
        assert_eq!(keys().await, before, "no key was minted");
        store.close().await;
        let _ = std::fs::remove_dir_all(dir);
    }
}
