//! Prometheus metrics, rendered by hand (text format 0.0.4): a few counters and one
//! histogram need no registry crate. Queue depth is read from the store at scrape time,
//! so every replica reports the same truth.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use mst_proto::JobState;

/// Job latency buckets, in seconds.
const BUCKETS: [f64; 10] = [1.0, 2.0, 5.0, 10.0, 30.0, 60.0, 120.0, 300.0, 600.0, 1800.0];

#[derive(Default)]
pub struct Metrics {
    pub jobs_submitted: AtomicU64,
    pub tasks_leased: AtomicU64,
    pub tasks_completed: AtomicU64,
    pub tasks_failed: AtomicU64,
    pub tasks_released: AtomicU64,
    pub leases_expired: AtomicU64,
    pub stale_results: AtomicU64,
    /// Per terminal state (succeeded, failed, cancelled): bucket counts, count, sum ms.
    latency: [Hist; 3],
}

#[derive(Default)]
struct Hist {
    buckets: [AtomicU64; BUCKETS.len()],
    count: AtomicU64,
    sum_ms: AtomicU64,
}

fn state_index(s: JobState) -> usize {
    match s {
        JobState::Succeeded => 0,
        JobState::Failed => 1,
        _ => 2,
    }
}

impl Metrics {
    pub fn job_finished(&self, state: JobState, ms: i64) {
        let h = &self.latency[state_index(state)];
        let secs = ms.max(0) as f64 / 1000.0;
        for (i, b) in BUCKETS.iter().enumerate() {
            if secs <= *b {
                h.buckets[i].fetch_add(1, Relaxed);
            }
        }
        h.count.fetch_add(1, Relaxed);
        h.sum_ms.fetch_add(ms.max(0) as u64, Relaxed);
    }

    pub fn render(&self, queue: &[(mst_proto::TaskKind, i64)]) -> String {
        let mut s = String::new();
        s.push_str("# HELP mst_queue_depth Tasks waiting for a worker, per kind.\n# TYPE mst_queue_depth gauge\n");
        for kind in [mst_proto::TaskKind::Global, mst_proto::TaskKind::Local] {
            let n = queue.iter().find(|(k, _)| *k == kind).map_or(0, |(_, n)| *n);
            let _ = writeln!(s, "mst_queue_depth{{kind=\"{}\"}} {n}", kind.as_str());
        }
        let counters = [
            ("mst_jobs_submitted_total", "Jobs accepted.", &self.jobs_submitted),
            ("mst_tasks_leased_total", "Leases handed out.", &self.tasks_leased),
            ("mst_tasks_completed_total", "Task results accepted.", &self.tasks_completed),
            ("mst_tasks_failed_total", "Task failures reported by workers.", &self.tasks_failed),
            ("mst_tasks_released_total", "Leases handed back unfinished.", &self.tasks_released),
            ("mst_leases_expired_total", "Leases that lapsed without a heartbeat.", &self.leases_expired),
            ("mst_stale_results_total", "Results ignored because their lease was not current.", &self.stale_results),
        ];
        for (name, help, v) in counters {
            let _ = write!(s, "# HELP {name} {help}\n# TYPE {name} counter\n{name} {}\n", v.load(Relaxed));
        }
        s.push_str(
            "# HELP mst_job_duration_seconds Submit to terminal state.\n# TYPE mst_job_duration_seconds histogram\n",
        );
        for (i, state) in ["succeeded", "failed", "cancelled"].iter().enumerate() {
            let h = &self.latency[i];
            for (j, b) in BUCKETS.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "mst_job_duration_seconds_bucket{{state=\"{state}\",le=\"{b}\"}} {}",
                    h.buckets[j].load(Relaxed)
                );
            }
            let n = h.count.load(Relaxed);
            let _ = writeln!(s, "mst_job_duration_seconds_bucket{{state=\"{state}\",le=\"+Inf\"}} {n}");
            let _ = writeln!(
                s,
                "mst_job_duration_seconds_sum{{state=\"{state}\"}} {}",
                h.sum_ms.load(Relaxed) as f64 / 1000.0
            );
            let _ = writeln!(s, "mst_job_duration_seconds_count{{state=\"{state}\"}} {n}");
        }
        s
    }
}
