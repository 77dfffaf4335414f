//! Worker presence: who asked for work lately, and whether it renders on a GPU. The
//! scheduler keeps local refinement for the GPU pool while a GPU worker was seen in the
//! presence window; in the store, so every replica sees every worker.

use super::Store;

/// Workers seen within this long count as present (GPU preference, `/metrics`).
pub const PRESENT_MS: i64 = 30_000;

/// Workers present now, per pool.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Pools {
    pub cpu: i64,
    pub gpu: i64,
}

impl Store {
    /// Records that `worker` asked for work at `now`.
    pub async fn worker_seen(&self, worker: &str, gpu: bool, now: i64) -> sqlx::Result<()> {
        sqlx::query(
            "INSERT INTO workers (name, gpu, seen_at) VALUES ($1, $2, $3) \
             ON CONFLICT (name) DO UPDATE SET gpu = excluded.gpu, seen_at = excluded.seen_at",
        )
        .bind(worker)
        .bind(gpu as i64)
        .bind(now)
        .execute(&self.write)
        .await?;
        Ok(())
    }

    /// When a GPU worker last asked for work (0: never).
    pub async fn gpu_last_seen(&self) -> sqlx::Result<i64> {
        let ms: Option<i64> =
            sqlx::query_scalar("SELECT MAX(seen_at) FROM workers WHERE gpu = 1").fetch_one(&self.read).await?;
        Ok(ms.unwrap_or(0))
    }

    /// Workers seen within [`PRESENT_MS`] of `now`, per pool.
    pub async fn pools(&self, now: i64) -> sqlx::Result<Pools> {
        let rows: Vec<(i64, i64)> = sqlx::query_as("SELECT gpu, COUNT(*) FROM workers WHERE seen_at > $1 GROUP BY gpu")
            .bind(now - PRESENT_MS)
            .fetch_all(&self.read)
            .await?;
        let mut p = Pools::default();
        for (gpu, n) in rows {
            if gpu == 1 { p.gpu = n } else { p.cpu = n }
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn presence_is_per_worker_and_windowed() {
        let dir = std::env::temp_dir().join(format!("mst-presence-{}", std::process::id()));
        let store = Store::open(&dir).await.unwrap();
        assert_eq!(store.gpu_last_seen().await.unwrap(), 0);
        store.worker_seen("cpu-a", false, 1_000).await.unwrap();
        store.worker_seen("gpu-a", true, 2_000).await.unwrap();
        store.worker_seen("gpu-a", true, 50_000).await.unwrap();
        assert_eq!(store.gpu_last_seen().await.unwrap(), 50_000);
        assert_eq!(store.pools(40_000).await.unwrap(), Pools { cpu: 0, gpu: 1 });
        assert_eq!(store.pools(20_000).await.unwrap(), Pools { cpu: 1, gpu: 1 });
        // A worker that changes pool (restarted without a GPU) counts once, in its new one.
        store.worker_seen("gpu-a", false, 51_000).await.unwrap();
        assert_eq!(store.pools(52_000).await.unwrap(), Pools { cpu: 1, gpu: 0 });
        let _ = std::fs::remove_dir_all(&dir);
    }
}
