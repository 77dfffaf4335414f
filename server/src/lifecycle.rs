//! The job state machine, as pure functions over plain data: what happens to a job
//! given its state and a tally of its tasks, and where a task goes after a try.
//!
//! `queued → global → culling → local → succeeded | failed | cancelled`. The store reads
//! a [`Job`] and its [`Tally`], asks [`next_step`] and applies the [`Step`] with SQL; it
//! decides nothing itself. Nothing here touches the database, so every transition is a
//! unit test below.

use mst_proto::{JobState, LocalStatus, TaskKind};

/// A task's state as stored (`tasks.state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TaskState {
    Queued,
    Leased,
    Done,
    Failed,
    Cancelled,
}

impl TaskState {
    pub const ALL: [TaskState; 5] =
        [TaskState::Queued, TaskState::Leased, TaskState::Done, TaskState::Failed, TaskState::Cancelled];

    pub fn as_str(self) -> &'static str {
        match self {
            TaskState::Queued => "queued",
            TaskState::Leased => "leased",
            TaskState::Done => "done",
            TaskState::Failed => "failed",
            TaskState::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// Still to run or running: the job's current level is not over while one is.
    pub fn is_open(self) -> bool {
        matches!(self, TaskState::Queued | TaskState::Leased)
    }
}

/// What the state machine needs to know of a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    pub state: JobState,
    pub local: LocalStatus,
    /// N: how many of the best global candidates are refined and returned.
    pub top: u32,
}

/// A job's tasks of one kind, by outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Count {
    /// Queued or leased.
    pub open: u32,
    pub done: u32,
    /// Failed past retries, or cancelled: over without a result.
    pub failed: u32,
}

impl Count {
    pub fn total(self) -> u32 {
        self.open + self.done + self.failed
    }
}

/// A job's tasks, per kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub global: Count,
    pub local: Count,
}

impl Tally {
    /// Counts `n` tasks of `kind` in `state`.
    pub fn add(&mut self, kind: TaskKind, state: TaskState, n: u32) {
        let c = match kind {
            TaskKind::Global => &mut self.global,
            TaskKind::Local => &mut self.local,
        };
        match state {
            TaskState::Queued | TaskState::Leased => c.open += n,
            TaskState::Done => c.done += n,
            TaskState::Failed | TaskState::Cancelled => c.failed += n,
        }
    }

    pub fn of(&self, kind: TaskKind) -> Count {
        match kind {
            TaskKind::Global => self.global,
            TaskKind::Local => self.local,
        }
    }
}

/// What to do with a job now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Nothing: tasks are still open, or the job is finished.
    Wait,
    /// The global level is in: cull, and queue `tasks` local tasks refining the
    /// best-ranked global results (see [`crate::ranking`]).
    Refine { tasks: u32 },
    /// Finished: the results are the best N done tasks of `level`.
    Succeed { level: TaskKind },
    /// Every task of `level` failed (the job's error names the last one's).
    Fail { level: TaskKind },
}

impl Step {
    /// The states the job passes through when this step is applied, in order (each is
    /// an event clients see). Culling happens whenever the global level ends with
    /// results, whether or not local tasks follow.
    pub fn path(self) -> &'static [JobState] {
        match self {
            Step::Wait => &[],
            Step::Refine { .. } => &[JobState::Culling, JobState::Local],
            Step::Succeed { level: TaskKind::Global } => &[JobState::Culling, JobState::Succeeded],
            Step::Succeed { level: TaskKind::Local } => &[JobState::Succeeded],
            Step::Fail { .. } => &[JobState::Failed],
        }
    }

    /// The job's local status once this step is applied.
    pub fn local_after(self, job: &Job) -> LocalStatus {
        match self {
            Step::Succeed { level: TaskKind::Local } => LocalStatus::Done,
            _ => job.local,
        }
    }
}

/// The transition function: given a job and its tasks, what happens next.
pub fn next_step(job: &Job, tally: &Tally) -> Step {
    if job.state.is_terminal() || tally.global.open + tally.local.open > 0 {
        return Step::Wait;
    }
    // Local tasks exist only once the global level was culled, so their presence says
    // which level just ended.
    let level = if tally.local.total() > 0 { TaskKind::Local } else { TaskKind::Global };
    let count = tally.of(level);
    if count.done == 0 {
        return Step::Fail { level };
    }
    match level {
        TaskKind::Global if job.local == LocalStatus::Pending => Step::Refine { tasks: count.done.min(job.top) },
        _ => Step::Succeed { level },
    }
}

/// The job state a job moves to when one of its tasks is leased (the first lease of a
/// queued job starts its global level).
pub fn on_lease(state: JobState) -> Option<JobState> {
    (state == JobState::Queued).then_some(JobState::Global)
}

/// Where a task goes after a try that ended without a result (the worker failed it, or
/// its lease expired): back to the queue while tries are left and retrying can help.
pub fn after_failed_try(attempts: i64, max_attempts: i64, retryable: bool) -> TaskState {
    if retryable && attempts < max_attempts { TaskState::Queued } else { TaskState::Failed }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(state: JobState, local: LocalStatus, top: u32) -> Job {
        Job { state, local, top }
    }

    fn count(open: u32, done: u32, failed: u32) -> Count {
        Count { open, done, failed }
    }

    fn tally(global: Count, local: Count) -> Tally {
        Tally { global, local }
    }

    const NONE: Count = Count { open: 0, done: 0, failed: 0 };

    #[test]
    fn open_tasks_mean_wait() {
        let j = job(JobState::Global, LocalStatus::Pending, 2);
        assert_eq!(next_step(&j, &tally(count(1, 3, 0), NONE)), Step::Wait);
        let j = job(JobState::Local, LocalStatus::Pending, 2);
        assert_eq!(next_step(&j, &tally(count(0, 4, 0), count(1, 1, 0))), Step::Wait);
        // A queued job (nothing leased yet) waits too.
        let j = job(JobState::Queued, LocalStatus::Pending, 2);
        assert_eq!(next_step(&j, &tally(count(4, 0, 0), NONE)), Step::Wait);
    }

    #[test]
    fn a_finished_job_never_moves() {
        for state in [JobState::Succeeded, JobState::Failed, JobState::Cancelled] {
            let j = job(state, LocalStatus::Pending, 2);
            for t in [tally(count(0, 4, 0), NONE), tally(count(0, 0, 4), NONE), tally(count(0, 4, 0), count(0, 2, 0))] {
                assert_eq!(next_step(&j, &t), Step::Wait, "{state:?} {t:?}");
            }
        }
    }

    #[test]
    fn cancelled_tasks_of_a_cancelled_job_change_nothing() {
        // Cancelling closes every open task and finishes the job in one transaction.
        let mut t = Tally::default();
        t.add(TaskKind::Global, TaskState::Cancelled, 3);
        t.add(TaskKind::Global, TaskState::Done, 1);
        assert_eq!(next_step(&job(JobState::Cancelled, LocalStatus::Pending, 4), &t), Step::Wait);
    }

    #[test]
    fn globals_in_with_refinement_queue_the_top_n() {
        let j = job(JobState::Global, LocalStatus::Pending, 2);
        let step = next_step(&j, &tally(count(0, 4, 0), NONE));
        assert_eq!(step, Step::Refine { tasks: 2 });
        assert_eq!(step.path(), &[JobState::Culling, JobState::Local]);
        assert_eq!(step.local_after(&j), LocalStatus::Pending);
    }

    #[test]
    fn some_globals_failed_refines_fewer_than_n() {
        let j = job(JobState::Global, LocalStatus::Pending, 4);
        assert_eq!(next_step(&j, &tally(count(0, 3, 5), NONE)), Step::Refine { tasks: 3 });
        let j = job(JobState::Global, LocalStatus::Pending, 2);
        assert_eq!(next_step(&j, &tally(count(0, 3, 5), NONE)), Step::Refine { tasks: 2 });
    }

    #[test]
    fn all_globals_failed_fails_the_job() {
        let j = job(JobState::Global, LocalStatus::Pending, 2);
        let step = next_step(&j, &tally(count(0, 0, 4), NONE));
        assert_eq!(step, Step::Fail { level: TaskKind::Global });
        assert_eq!(step.path(), &[JobState::Failed], "no culling without candidates");
    }

    #[test]
    fn without_refinement_the_culled_globals_are_the_results() {
        for local in [LocalStatus::Skipped, LocalStatus::Unavailable] {
            let j = job(JobState::Global, local, 2);
            let step = next_step(&j, &tally(count(0, 3, 1), NONE));
            assert_eq!(step, Step::Succeed { level: TaskKind::Global }, "{local:?}");
            assert_eq!(step.path(), &[JobState::Culling, JobState::Succeeded]);
            assert_eq!(step.local_after(&j), local, "the status says why there is no refinement");
        }
    }

    #[test]
    fn local_tasks_done_succeed_with_local_results() {
        let j = job(JobState::Local, LocalStatus::Pending, 2);
        let step = next_step(&j, &tally(count(0, 4, 0), count(0, 2, 0)));
        assert_eq!(step, Step::Succeed { level: TaskKind::Local });
        assert_eq!(step.path(), &[JobState::Succeeded]);
        assert_eq!(step.local_after(&j), LocalStatus::Done);
        // Some local tasks failed: the others are the results.
        assert_eq!(next_step(&j, &tally(count(0, 4, 0), count(0, 1, 1))), Step::Succeed { level: TaskKind::Local });
    }

    #[test]
    fn all_local_tasks_failed_fails_the_job() {
        let j = job(JobState::Local, LocalStatus::Pending, 2);
        let step = next_step(&j, &tally(count(0, 4, 0), count(0, 0, 2)));
        assert_eq!(step, Step::Fail { level: TaskKind::Local });
        assert_eq!(step.local_after(&j), LocalStatus::Pending);
    }

    #[test]
    fn tally_buckets_every_task_state() {
        let mut t = Tally::default();
        for (i, s) in TaskState::ALL.into_iter().enumerate() {
            t.add(TaskKind::Local, s, i as u32 + 1);
        }
        assert_eq!(t.local, count(1 + 2, 3, 4 + 5));
        assert_eq!(t.global, NONE);
        assert_eq!(t.local.total(), 15);
    }

    #[test]
    fn the_first_lease_starts_the_global_level() {
        assert_eq!(on_lease(JobState::Queued), Some(JobState::Global));
        for s in JobState::ALL.into_iter().filter(|s| *s != JobState::Queued) {
            assert_eq!(on_lease(s), None, "{s:?}");
        }
    }

    #[test]
    fn failed_tries_retry_while_tries_are_left() {
        assert_eq!(after_failed_try(1, 3, true), TaskState::Queued);
        assert_eq!(after_failed_try(2, 3, true), TaskState::Queued);
        assert_eq!(after_failed_try(3, 3, true), TaskState::Failed);
        assert_eq!(after_failed_try(1, 3, false), TaskState::Failed, "retrying cannot help");
    }

    #[test]
    fn task_states_round_trip() {
        for s in TaskState::ALL {
            assert_eq!(TaskState::parse(s.as_str()), Some(s));
        }
        assert_eq!(TaskState::parse("Done"), None);
        assert!(TaskState::Leased.is_open() && !TaskState::Cancelled.is_open());
    }
}
