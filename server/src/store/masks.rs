//! An uploaded mask's canvases, binarised once at submit (`job_masks`), and a job's
//! input record as workers and downloads read it.

use sqlx::Row;

use super::Store;
use super::input::InputRecord;

impl Store {
    /// A job's owner and validated input: the stored record, or for a row written
    /// before records existed, one made from its `spec` (an upload's canvases then at
    /// `sizes`).
    pub async fn job_input(&self, id: &str, sizes: &[u32]) -> sqlx::Result<Option<(String, InputRecord)>> {
        let row = sqlx::query("SELECT user_id, spec, input FROM jobs WHERE id = $1")
            .bind(id)
            .fetch_optional(&self.read)
            .await?;
        let Some(row) = row else { return Ok(None) };
        let record = match row.get::<Option<&str>, _>("input") {
            Some(json) => InputRecord::parse(json).map_err(|e| sqlx::Error::Decode(e.into()))?,
            None => {
                let spec =
                    serde_json::from_str(row.get::<&str, _>("spec")).map_err(|e| sqlx::Error::Decode(e.into()))?;
                InputRecord::legacy(&spec, sizes)
            }
        };
        Ok(Some((row.get("user_id"), record)))
    }

    /// The `size`² canvas of a job's uploaded mask, as stored at submit.
    pub async fn stored_mask(&self, id: &str, size: u32) -> sqlx::Result<Option<Vec<u8>>> {
        sqlx::query_scalar("SELECT png FROM job_masks WHERE job_id = $1 AND size = $2")
            .bind(id)
            .bind(size as i64)
            .fetch_optional(&self.read)
            .await
    }

    /// Stores canvases made later (for a row from before `job_masks`); a canvas
    /// stored meanwhile by another request is kept.
    pub async fn store_masks(&self, id: &str, masks: &[(u32, Vec<u8>)]) -> sqlx::Result<()> {
        let mut tx = self.write.begin().await?;
        for (size, png) in masks {
            sqlx::query("INSERT INTO job_masks (job_id, size, png) VALUES ($1, $2, $3) ON CONFLICT DO NOTHING")
                .bind(id)
                .bind(*size as i64)
                .bind(png)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await
    }
}

#[cfg(test)]
mod tests {
    use mst_proto::{MaskRef, TaskKind};

    use crate::store::leases::Policy;
    use crate::store::users::Role;
    use crate::store::{Store, new_id};

    const POLICY: Policy = Policy { ttl_ms: 10_000, max_attempts: 3, canvas: 256, local_canvas: 512 };

    /// A queued job row with one queued global task; `input` NULL is a row stored
    /// before input records (migration 0002).
    async fn job(store: &Store, user: &str, spec: &str, input: Option<&str>) -> String {
        let id = new_id('j');
        sqlx::query(
            "INSERT INTO jobs (id, user_id, state, word, mask, spec, candidates, top_n, local_status, created_at, \
             updated_at, input) VALUES ($1, $2, 'queued', 'FISH', 'upload', $3, 1, 1, 'skipped', 0, 0, $4)",
        )
        .bind(&id)
        .bind(user)
        .bind(spec)
        .bind(input)
        .execute(&store.write)
        .await
        .unwrap();
        sqlx::query(
            "INSERT INTO tasks (id, job_id, user_id, kind, seed, state, created_at, updated_at) \
             VALUES ($1, $2, $3, 'global', 0, 'queued', 0, 0)",
        )
        .bind(format!("{id}.g0"))
        .bind(&id)
        .bind(user)
        .execute(&store.write)
        .await
        .unwrap();
        id
    }

    #[tokio::test]
    async fn workers_are_handed_the_stored_input_and_old_rows_still_load() {
        let dir = std::env::temp_dir().join(format!("mst-input-{}", crate::store::random_hex(6)));
        let store = Store::open(&dir).await.unwrap();
        let (user, _) = store.create_user("alice", Role::User).await.unwrap().unwrap();
        // A row from before input records: read from its spec, the upload at each level's size.
        let old = job(&store, &user.id, r#"{"word":"FISH","script":"latin"}"#, None).await;
        let lease = store.lease(&[TaskKind::Global], "w", POLICY).await.unwrap().expect("a lease");
        assert_eq!(lease.job_id, old);
        assert_eq!((lease.payload.word.as_str(), lease.payload.script.as_deref()), ("FISH", Some("latin")));
        let url = format!("/v1/worker/jobs/{old}/mask");
        assert_eq!(lease.payload.mask, MaskRef::Stored { url, sizes: vec![256, 512], dropped_specks: 0 });
        // A row with a record: the record is what workers get (here it differs from the spec).
        let input = r#"{"version":1,"word":"CAT","script":null,"font":null,"mask":{"source":"shape","name":"cat"}}"#;
        let new = job(&store, &user.id, r#"{"word":"FISH"}"#, Some(input)).await;
        let lease = store.lease(&[TaskKind::Global], "w", POLICY).await.unwrap().expect("a lease");
        assert_eq!(lease.job_id, new);
        assert_eq!(lease.payload.word, "CAT");
        assert_eq!(lease.payload.mask, MaskRef::Builtin { name: "cat".into() });
        // Canvases: stored once, read back, never overwritten.
        store.store_masks(&old, &[(256, vec![1, 2, 3])]).await.unwrap();
        store.store_masks(&old, &[(256, vec![9])]).await.unwrap();
        assert_eq!(store.stored_mask(&old, 256).await.unwrap(), Some(vec![1, 2, 3]));
        assert_eq!(store.stored_mask(&old, 512).await.unwrap(), None);
        store.close().await;
        let _ = std::fs::remove_dir_all(&dir);
    }
}
