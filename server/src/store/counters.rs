//! Counters every replica adds to: `/metrics` on any replica reports the cluster's
//! totals (see [`crate::metrics`]).

use super::Store;

impl Store {
    /// Adds `deltas` to the named counters, creating those not seen before.
    pub async fn add_counters(&self, deltas: &[(String, i64)]) -> sqlx::Result<()> {
        if deltas.is_empty() {
            return Ok(());
        }
        self.retrying(|| async {
            let mut tx = self.write.begin().await?;
            for (name, n) in deltas {
                sqlx::query(
                    "INSERT INTO counters (name, value) VALUES ($1, $2) \
                     ON CONFLICT (name) DO UPDATE SET value = counters.value + excluded.value",
                )
                .bind(name)
                .bind(*n)
                .execute(&mut *tx)
                .await?;
            }
            tx.commit().await
        })
        .await
    }

    /// Every counter's value.
    pub async fn counters(&self) -> sqlx::Result<Vec<(String, i64)>> {
        sqlx::query_as("SELECT name, value FROM counters ORDER BY name").fetch_all(&self.read).await
    }
}
