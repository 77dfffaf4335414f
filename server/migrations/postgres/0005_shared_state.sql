-- See ../sqlite/0005_shared_state.sql.
CREATE TABLE workers (
    name    TEXT PRIMARY KEY,
    gpu     BIGINT NOT NULL,
    seen_at BIGINT NOT NULL
);
CREATE INDEX workers_by_pool ON workers (gpu, seen_at);

CREATE TABLE counters (
    name  TEXT PRIMARY KEY,
    value BIGINT NOT NULL
);

CREATE INDEX jobs_by_finish ON jobs (finished_at);
