-- Issue 14: state every server replica shares, so nothing assumes one server process.
--
-- workers: who asked for work lately, and whether it renders on a GPU. While a GPU
-- worker was seen in the presence window, local tasks are kept for the GPU pool.
CREATE TABLE workers (
    name    TEXT PRIMARY KEY,
    gpu     BIGINT NOT NULL,            -- 1: a GPU worker
    seen_at BIGINT NOT NULL             -- Unix ms of its last lease request
);
CREATE INDEX workers_by_pool ON workers (gpu, seen_at);

-- counters: the Prometheus counters and the job-duration histogram, summed over every
-- replica (each flushes its increments here about once a second).
CREATE TABLE counters (
    name  TEXT PRIMARY KEY,
    value BIGINT NOT NULL
);

-- Retention (--keep-days, the admin purge) finds old finished jobs by this.
CREATE INDEX jobs_by_finish ON jobs (finished_at);
