//! A job's events as Server-Sent Events: state changes, progress, each candidate as it
//! arrives, results. Stored events carry their sequence number as the SSE id, so a
//! client reconnecting with `Last-Event-ID` resumes exactly; progress is sampled.

use std::collections::VecDeque;
use std::convert::Infallible;
use std::time::Duration;

use axum::extract::{Path, State};
use axum::http::HeaderMap;
use axum::response::sse::{Event, KeepAlive, Sse};
use futures_util::Stream;
use mst_proto::{JobEvent, Progress};

use super::error::ApiError;
use super::job_id;
use crate::SharedApp;
use crate::auth::Caller;
use crate::store::users::Role;

struct Cursor {
    app: SharedApp,
    id: String,
    seq: i64,
    progress: Option<Progress>,
    pending: VecDeque<Event>,
    finished: bool,
}

/// `GET /v1/jobs/{id}/events`
#[utoipa::path(get, path = "/v1/jobs/{id}/events", tag = "jobs", params(("id" = String, Path), ("Last-Event-ID" = Option<String>, Header)),
    responses((status = 200, description = "text/event-stream of JobEvent (events: state, progress, candidate, result)", body = mst_proto::JobEvent), (status = 404, body = mst_proto::ErrorBody)),
    security(("bearer" = [])))]
pub async fn stream(
    State(app): State<SharedApp>,
    caller: Caller,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let user = caller.require(&[Role::User, Role::Admin])?;
    let id = job_id(&id)?.to_string();
    let owner = if user.role == Role::Admin { None } else { Some(user.id.as_str()) };
    if app.store.job_view(&id, owner).await?.is_none() {
        return Err(ApiError::not_found("job"));
    }
    let seq =
        headers.get("last-event-id").and_then(|v| v.to_str().ok()).and_then(|s| s.parse::<i64>().ok()).unwrap_or(0);
    let cursor = Cursor { app, id, seq, progress: None, pending: VecDeque::new(), finished: false };
    let s = futures_util::stream::unfold(cursor, |mut c| async move {
        loop {
            if let Some(e) = c.pending.pop_front() {
                return Some((Ok(e), c));
            }
            if c.finished {
                return None;
            }
            let mut shutdown = c.app.shutdown.clone();
            if *shutdown.borrow() {
                return None;
            }
            let woken = c.app.events.notified();
            if let Ok(events) = c.app.store.events_after(&c.id, c.seq).await {
                for (seq, ev) in events {
                    c.seq = seq;
                    if let JobEvent::State { state, .. } = &ev
                        && state.is_terminal()
                    {
                        c.finished = true;
                    }
                    c.pending.push_back(sse(&ev).id(seq.to_string()));
                }
            }
            if !c.finished
                && let Ok(Some(view)) = c.app.store.job_view(&c.id, None).await
                && c.progress != Some(view.progress)
            {
                c.progress = Some(view.progress);
                c.pending.push_back(sse(&JobEvent::Progress { progress: view.progress }));
            }
            if c.pending.is_empty() {
                tokio::select! {
                    _ = woken => {}
                    _ = tokio::time::sleep(Duration::from_millis(500)) => {}
                    _ = shutdown.changed() => return None,
                }
            }
        }
    });
    Ok(Sse::new(s).keep_alive(KeepAlive::new().interval(Duration::from_secs(15))))
}

fn sse(ev: &JobEvent) -> Event {
    let name = match ev {
        JobEvent::State { .. } => "state",
        JobEvent::Progress { .. } => "progress",
        JobEvent::Candidate { .. } => "candidate",
        JobEvent::Result { .. } => "result",
    };
    Event::default().event(name).data(serde_json::to_string(ev).unwrap_or_default())
}
