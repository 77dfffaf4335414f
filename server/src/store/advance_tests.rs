//! Advancement against a real (temporary) SQLite store: the step is applied as the
//! state machine says, and a store holding a value this build does not know is an error.

use mst_proto::JobState;

use crate::store::Store;
use crate::store::users::Role;

async fn store() -> (Store, String, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("mst-advance-{}", crate::store::random_hex(6)));
    let store = Store::open(&dir).await.unwrap();
    let (user, _) = store.create_user("alice", Role::User).await.unwrap().unwrap();
    (store, user.id, dir)
}

/// A job in `state` with global tasks already done, scored as given (seed = index).
async fn job(store: &Store, user: &str, state: &str, local: &str, top: i64, scores: &[(f64, f64)]) -> String {
    let id = crate::store::new_id('j');
    sqlx::query(
        "INSERT INTO jobs (id, user_id, state, word, mask, spec, candidates, top_n, local_status, created_at, \
         updated_at) VALUES ($1, $2, $3, 'SHARK', 'shape:shark', '{\"word\":\"SHARK\"}', $4, $5, $6, 0, 0)",
    )
    .bind(&id)
    .bind(user)
    .bind(state)
    .bind(scores.len() as i64)
    .bind(top)
    .bind(local)
    .execute(&store.write)
    .await
    .unwrap();
    for (seed, (hull, score)) in scores.iter().enumerate() {
        sqlx::query(
            "INSERT INTO tasks (id, job_id, user_id, kind, seed, state, result, hull_iou, score, created_at, \
             updated_at) VALUES ($1, $2, $3, 'global', $4, 'done', '{}', $5, $6, 0, 0)",
        )
        .bind(format!("{id}.g{seed}"))
        .bind(&id)
        .bind(user)
        .bind(seed as i64)
        .bind(hull)
        .bind(score)
        .execute(&store.write)
        .await
        .unwrap();
    }
    id
}

#[tokio::test]
async fn culling_refines_the_best_scores_not_the_best_hulls() {
    let (store, user, dir) = store().await;
    // Hull IoU and score disagree; seeds 1 and 2 tie on score (the lower seed wins).
    let id = job(&store, &user, "global", "pending", 2, &[(0.9, 0.1), (0.2, 0.6), (0.8, 0.6), (0.1, 0.9)]).await;
    let fx = store.reconcile().await.unwrap();
    assert!(fx.queued && fx.finished.is_empty());
    let local: Vec<(String, i64)> =
        sqlx::query_as("SELECT source_task, seed FROM tasks WHERE job_id = $1 AND kind = 'local' ORDER BY id")
            .bind(&id)
            .fetch_all(&store.read)
            .await
            .unwrap();
    assert_eq!(local.iter().map(|(_, s)| *s).collect::<Vec<_>>(), vec![3, 1], "by score, then seed");
    assert_eq!(local[0].0, format!("{id}.g3"));
    let view = store.job_view(&id, None).await.unwrap().unwrap();
    assert_eq!((view.state, view.progress.local.total), (JobState::Local, 2));
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn an_unknown_stored_value_is_an_error_not_a_failed_job() {
    let (store, user, dir) = store().await;
    let bad_local = job(&store, &user, "global", "maybe", 2, &[(0.5, 0.5)]).await;
    let err = store.reconcile().await.err().expect("an unknown local status stops advancement");
    assert!(err.to_string().contains("unknown local status 'maybe'"), "{err}");
    let state: String = sqlx::query_scalar("SELECT state FROM jobs WHERE id = $1")
        .bind(&bad_local)
        .fetch_one(&store.read)
        .await
        .unwrap();
    assert_eq!(state, "global", "nothing was guessed or written");
    let bad_state = job(&store, &user, "paused", "pending", 2, &[(0.5, 0.5)]).await;
    let err = store.job_view(&bad_state, None).await.expect_err("the view refuses an unknown state");
    assert!(err.to_string().contains("unknown job state 'paused'"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}
