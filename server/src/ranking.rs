//! The one ranking key: candidates are ordered by the `score` the worker reports
//! (`CandidateSummary::score`, higher first), ties by seed (lower first).
//!
//! Culling (which global results get local tasks) and result listing (ranks 1..N, in
//! the view, the events and the download URLs) use this same order, so the candidates
//! refined are the ones a client sees ranked best. The engine defines what `score`
//! means; the server only mirrors its order. Both forms live here: the SQL fragment for
//! queries over the `tasks` table and the comparator for rows already read.

use std::cmp::Ordering;

use mst_proto::CandidateSummary;

/// `ORDER BY` terms over `tasks` columns (a macro so queries can `concat!` it).
macro_rules! rank_order {
    () => {
        "score DESC, seed ASC"
    };
}
pub(crate) use rank_order;

/// The same order as [`rank_order!`], for summaries in memory.
pub fn cmp(a: &CandidateSummary, b: &CandidateSummary) -> Ordering {
    b.score.total_cmp(&a.score).then(a.seed.cmp(&b.seed))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(seed: u64, hull_iou: f32, score: f32) -> CandidateSummary {
        CandidateSummary {
            seed,
            hull_iou,
            score,
            legibility: None,
            widest: None,
            lean: None,
            loss: None,
            elapsed_ms: 0,
            pieces: None,
        }
    }

    /// Scores that disagree with hull IoU, and a tie broken by seed.
    fn sample() -> Vec<CandidateSummary> {
        vec![summary(4, 0.9, 0.2), summary(1, 0.1, 0.8), summary(3, 0.5, 0.5), summary(2, 0.7, 0.5)]
    }

    #[test]
    fn ranks_by_score_then_seed_not_by_hull() {
        let mut s = sample();
        s.sort_by(cmp);
        assert_eq!(s.iter().map(|c| c.seed).collect::<Vec<_>>(), vec![1, 2, 3, 4]);
    }

    /// The SQL fragment and the comparator must agree: run the fragment on SQLite.
    #[tokio::test]
    async fn sql_and_comparator_agree() {
        let db = sqlx::SqlitePool::connect("sqlite::memory:").await.unwrap();
        sqlx::query("CREATE TABLE tasks (seed BIGINT, hull_iou DOUBLE PRECISION, score DOUBLE PRECISION)")
            .execute(&db)
            .await
            .unwrap();
        for c in sample() {
            sqlx::query("INSERT INTO tasks VALUES ($1, $2, $3)")
                .bind(c.seed as i64)
                .bind(c.hull_iou as f64)
                .bind(c.score as f64)
                .execute(&db)
                .await
                .unwrap();
        }
        let sql: Vec<i64> = sqlx::query_scalar(concat!("SELECT seed FROM tasks ORDER BY ", rank_order!()))
            .fetch_all(&db)
            .await
            .unwrap();
        let mut s = sample();
        s.sort_by(cmp);
        assert_eq!(sql, s.iter().map(|c| c.seed as i64).collect::<Vec<_>>());
    }
}
