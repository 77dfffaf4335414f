-- The whole service state. Portable SQL: the same schema runs on PostgreSQL
-- (TEXT, BIGINT, INTEGER, DOUBLE PRECISION; no AUTOINCREMENT, no SQLite-only syntax).
-- Times are Unix milliseconds (BIGINT), ids are time-sortable text.

CREATE TABLE users (
    id          TEXT PRIMARY KEY,
    name        TEXT NOT NULL UNIQUE,
    role        TEXT NOT NULL,              -- user | admin | worker
    inflight    INTEGER NOT NULL DEFAULT 0, -- jobs not yet terminal (the per-user cap)
    last_served BIGINT NOT NULL DEFAULT 0,  -- serve counter at this user's last lease (fairness)
    created_at  BIGINT NOT NULL
);

CREATE TABLE api_keys (
    key_hash   TEXT PRIMARY KEY,            -- sha256 hex of the bearer key
    user_id    TEXT NOT NULL REFERENCES users (id),
    created_at BIGINT NOT NULL
);

CREATE TABLE jobs (
    id            TEXT PRIMARY KEY,
    user_id       TEXT NOT NULL REFERENCES users (id),
    state         TEXT NOT NULL,
    word          TEXT NOT NULL,
    mask          TEXT NOT NULL,            -- shape:NAME | upload
    spec          TEXT NOT NULL,            -- the JobSpec as JSON
    candidates    INTEGER NOT NULL,
    top_n         INTEGER NOT NULL,
    local_tasks   INTEGER NOT NULL DEFAULT 0, -- local tasks created after culling
    local_status  TEXT NOT NULL,            -- pending | done | skipped | unavailable
    results_level TEXT,                     -- global | local, once succeeded
    idem_key      TEXT,
    spec_hash     TEXT,
    error_code    TEXT,
    error_message TEXT,
    event_seq     INTEGER NOT NULL DEFAULT 0,
    created_at    BIGINT NOT NULL,
    updated_at    BIGINT NOT NULL,
    finished_at   BIGINT,
    UNIQUE (user_id, idem_key)
);
CREATE INDEX jobs_by_user ON jobs (user_id, id);
CREATE INDEX jobs_by_state ON jobs (state);

CREATE TABLE tasks (
    id             TEXT PRIMARY KEY,        -- JOB.gSEED | JOB.lRANK
    job_id         TEXT NOT NULL REFERENCES jobs (id),
    user_id        TEXT NOT NULL,
    kind           TEXT NOT NULL,           -- global | local
    seed           BIGINT NOT NULL,
    source_task    TEXT,                    -- the global task a local task refines
    state          TEXT NOT NULL,           -- queued | leased | done | failed | cancelled
    attempts       INTEGER NOT NULL DEFAULT 0,
    lease_id       TEXT,
    worker         TEXT,
    lease_deadline BIGINT,
    progress_iter  INTEGER NOT NULL DEFAULT 0,
    progress_total INTEGER NOT NULL DEFAULT 0,
    result         TEXT,                    -- engine Candidate JSON
    hull_iou       DOUBLE PRECISION,
    score          DOUBLE PRECISION,
    loss           DOUBLE PRECISION,
    elapsed_ms     BIGINT,
    error          TEXT,
    completions    INTEGER NOT NULL DEFAULT 0,  -- accepted completions: must end at 0 or 1
    created_at     BIGINT NOT NULL,
    updated_at     BIGINT NOT NULL
);
-- (job_id, state, ...): a job view reads only its non-queued tasks, so a queued job's
-- view touches no task row at all.
CREATE INDEX tasks_by_job ON tasks (job_id, state, kind);
-- Leasing walks this in order: a user's oldest job first (task ids start with the
-- time-sortable job id), with no sort.
CREATE INDEX tasks_queue ON tasks (state, kind, user_id, id);
CREATE INDEX tasks_leases ON tasks (state, lease_deadline);

CREATE TABLE events (
    job_id     TEXT NOT NULL REFERENCES jobs (id),
    seq        INTEGER NOT NULL,
    kind       TEXT NOT NULL,
    data       TEXT NOT NULL,               -- a proto JobEvent as JSON
    created_at BIGINT NOT NULL,
    PRIMARY KEY (job_id, seq)
);
