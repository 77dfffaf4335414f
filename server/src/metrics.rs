//! Prometheus metrics, rendered by hand (text format 0.0.4): a few counters and one
//! histogram need no registry crate. Everything reported is the cluster's, not one
//! process's: queue depth and worker pools are read from the store at scrape time, and
//! each replica counts into memory and adds its counts to the store's `counters` table
//! about once a second ([`Metrics::flush`], from the scheduler loop and before each
//! scrape). A replica killed with -9 loses at most its last second of counts.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use mst_proto::{JobState, TaskKind};

use crate::store::Store;
use crate::store::presence::Pools;

/// Job latency buckets, in seconds.
const BUCKETS: [f64; 10] = [1.0, 2.0, 5.0, 10.0, 30.0, 60.0, 120.0, 300.0, 600.0, 1800.0];

/// The counters: (name, help).
const COUNTERS: [(&str, &str); 7] = [
    ("mst_jobs_submitted_total", "Jobs accepted."),
    ("mst_tasks_leased_total", "Leases handed out."),
    ("mst_tasks_completed_total", "Task results accepted."),
    ("mst_tasks_failed_total", "Task failures reported by workers."),
    ("mst_tasks_released_total", "Leases handed back unfinished."),
    ("mst_leases_expired_total", "Leases that lapsed without a heartbeat."),
    ("mst_stale_results_total", "Results ignored because their lease was not current."),
];

const STATES: [&str; 3] = ["succeeded", "failed", "cancelled"];

/// Worker pools, as `mst_workers` names them.
const POOLS: [&str; 2] = ["cpu", "gpu"];
const KINDS: [TaskKind; 2] = [TaskKind::Global, TaskKind::Local];

/// This replica's counts since its last flush.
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
    /// Leases per pool (cpu, gpu) and kind (global, local).
    leased_by: [[AtomicU64; 2]; 2],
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

/// What a scrape reports besides the counters, read from the store.
pub struct Gauges {
    pub queue: Vec<(TaskKind, i64)>,
    pub pools: Pools,
}

impl Metrics {
    /// A lease went to a worker of the GPU pool (`gpu`) or the CPU one.
    pub fn leased_to(&self, gpu: bool, kind: TaskKind) {
        let k = KINDS.iter().position(|k| *k == kind).unwrap_or(0);
        self.leased_by[gpu as usize][k].fetch_add(1, Relaxed);
    }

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

    fn counters(&self) -> [&AtomicU64; 7] {
        [
            &self.jobs_submitted,
            &self.tasks_leased,
            &self.tasks_completed,
            &self.tasks_failed,
            &self.tasks_released,
            &self.leases_expired,
            &self.stale_results,
        ]
    }

    /// Adds this replica's counts to the store's and zeroes them here. Counts the store
    /// did not take (it is unreachable) are put back for the next flush.
    pub async fn flush(&self, store: &Store) -> sqlx::Result<()> {
        let mut taken: Vec<(String, &AtomicU64, u64)> = Vec::new();
        for ((name, _), c) in COUNTERS.iter().zip(self.counters()) {
            taken.push((name.to_string(), c, c.swap(0, Relaxed)));
        }
        for (i, state) in STATES.iter().enumerate() {
            let h = &self.latency[i];
            for (j, b) in BUCKETS.iter().enumerate() {
                taken.push((format!("duration_bucket:{state}:{b}"), &h.buckets[j], h.buckets[j].swap(0, Relaxed)));
            }
            taken.push((format!("duration_count:{state}"), &h.count, h.count.swap(0, Relaxed)));
            taken.push((format!("duration_sum_ms:{state}"), &h.sum_ms, h.sum_ms.swap(0, Relaxed)));
        }
        for (pool, counts) in POOLS.iter().zip(&self.leased_by) {
            for (kind, c) in KINDS.iter().zip(counts) {
                taken.push((format!("leased:{pool}:{}", kind.as_str()), c, c.swap(0, Relaxed)));
            }
        }
        let deltas: Vec<(String, i64)> =
            taken.iter().filter(|(_, _, n)| *n > 0).map(|(name, _, n)| (name.clone(), *n as i64)).collect();
        let r = store.add_counters(&deltas).await;
        if r.is_err() {
            for (_, c, n) in taken {
                c.fetch_add(n, Relaxed);
            }
        }
        r
    }

    /// The text format, from the store's counters (after a flush) and `gauges`.
    pub fn render(stored: &[(String, i64)], gauges: &Gauges) -> String {
        let get = |name: &str| stored.iter().find(|(n, _)| n == name).map_or(0, |(_, v)| *v);
        let mut s = String::new();
        s.push_str("# HELP mst_queue_depth Tasks waiting for a worker, per kind.\n# TYPE mst_queue_depth gauge\n");
        for kind in [TaskKind::Global, TaskKind::Local] {
            let n = gauges.queue.iter().find(|(k, _)| *k == kind).map_or(0, |(_, n)| *n);
            let _ = writeln!(s, "mst_queue_depth{{kind=\"{}\"}} {n}", kind.as_str());
        }
        s.push_str(
            "# HELP mst_workers Workers that asked for work in the last 30 s, per pool.\n# TYPE mst_workers gauge\n",
        );
        let _ = writeln!(s, "mst_workers{{pool=\"cpu\"}} {}", gauges.pools.cpu);
        let _ = writeln!(s, "mst_workers{{pool=\"gpu\"}} {}", gauges.pools.gpu);
        for (name, help) in COUNTERS {
            let _ = write!(s, "# HELP {name} {help}\n# TYPE {name} counter\n{name} {}\n", get(name));
        }
        s.push_str(
            "# HELP mst_tasks_leased_by_pool_total Leases handed out, per worker pool and task kind.\n\
             # TYPE mst_tasks_leased_by_pool_total counter\n",
        );
        for pool in POOLS {
            for kind in KINDS {
                let kind = kind.as_str();
                let n = get(&format!("leased:{pool}:{kind}"));
                let _ = writeln!(s, "mst_tasks_leased_by_pool_total{{pool=\"{pool}\",kind=\"{kind}\"}} {n}");
            }
        }
        s.push_str(
            "# HELP mst_job_duration_seconds Submit to terminal state.\n# TYPE mst_job_duration_seconds histogram\n",
        );
        for state in STATES {
            // Buckets are stored per bucket; Prometheus' are cumulative and so are ours
            // (job_finished counts a job into every bucket at or above its time).
            for b in BUCKETS {
                let _ = writeln!(
                    s,
                    "mst_job_duration_seconds_bucket{{state=\"{state}\",le=\"{b}\"}} {}",
                    get(&format!("duration_bucket:{state}:{b}"))
                );
            }
            let n = get(&format!("duration_count:{state}"));
            let _ = writeln!(s, "mst_job_duration_seconds_bucket{{state=\"{state}\",le=\"+Inf\"}} {n}");
            let _ = writeln!(
                s,
                "mst_job_duration_seconds_sum{{state=\"{state}\"}} {}",
                get(&format!("duration_sum_ms:{state}")) as f64 / 1000.0
            );
            let _ = writeln!(s, "mst_job_duration_seconds_count{{state=\"{state}\"}} {n}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leases_are_counted_per_pool_and_kind() {
        let m = Metrics::default();
        m.leased_to(true, TaskKind::Local);
        m.leased_to(true, TaskKind::Local);
        m.leased_to(false, TaskKind::Global);
        let stored: Vec<(String, i64)> = POOLS
            .iter()
            .zip(&m.leased_by)
            .flat_map(|(pool, c)| {
                KINDS.iter().zip(c).map(move |(k, n)| (format!("leased:{pool}:{}", k.as_str()), n.load(Relaxed) as i64))
            })
            .collect();
        let text = Metrics::render(&stored, &Gauges { queue: vec![], pools: Pools::default() });
        assert!(text.contains("mst_tasks_leased_by_pool_total{pool=\"gpu\",kind=\"local\"} 2\n"), "{text}");
        assert!(text.contains("mst_tasks_leased_by_pool_total{pool=\"cpu\",kind=\"global\"} 1\n"), "{text}");
        assert!(text.contains("mst_tasks_leased_by_pool_total{pool=\"cpu\",kind=\"local\"} 0\n"), "{text}");
    }
}
