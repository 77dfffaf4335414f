-- The whole service state, PostgreSQL dialect of ../sqlite/0001_init.sql: the same
-- tables, columns and indexes. Every integer is BIGINT (the store reads i64), ids and
-- the text columns the store orders by use the "C" collation (byte order, as SQLite
-- compares), so cursors and FIFO order do not depend on the database's locale.

CREATE TABLE users (
    id          TEXT COLLATE "C" PRIMARY KEY,
    name        TEXT NOT NULL UNIQUE,
    role        TEXT NOT NULL,
    inflight    BIGINT NOT NULL DEFAULT 0,
    last_served BIGINT NOT NULL DEFAULT 0,
    created_at  BIGINT NOT NULL
);

CREATE TABLE api_keys (
    key_hash   TEXT PRIMARY KEY,
    user_id    TEXT COLLATE "C" NOT NULL REFERENCES users (id),
    created_at BIGINT NOT NULL
);

CREATE TABLE jobs (
    id            TEXT COLLATE "C" PRIMARY KEY,
    user_id       TEXT COLLATE "C" NOT NULL REFERENCES users (id),
    state         TEXT NOT NULL,
    word          TEXT NOT NULL,
    mask          TEXT NOT NULL,
    spec          TEXT NOT NULL,
    candidates    BIGINT NOT NULL,
    top_n         BIGINT NOT NULL,
    local_tasks   BIGINT NOT NULL DEFAULT 0,
    local_status  TEXT NOT NULL,
    results_level TEXT,
    idem_key      TEXT,
    spec_hash     TEXT,
    error_code    TEXT,
    error_message TEXT,
    event_seq     BIGINT NOT NULL DEFAULT 0,
    created_at    BIGINT NOT NULL,
    updated_at    BIGINT NOT NULL,
    finished_at   BIGINT,
    UNIQUE (user_id, idem_key)
);
CREATE INDEX jobs_by_user ON jobs (user_id, id);
CREATE INDEX jobs_by_state ON jobs (state);

CREATE TABLE tasks (
    id             TEXT COLLATE "C" PRIMARY KEY,
    job_id         TEXT COLLATE "C" NOT NULL REFERENCES jobs (id),
    user_id        TEXT COLLATE "C" NOT NULL,
    kind           TEXT NOT NULL,
    seed           BIGINT NOT NULL,
    source_task    TEXT COLLATE "C",
    state          TEXT NOT NULL,
    attempts       BIGINT NOT NULL DEFAULT 0,
    lease_id       TEXT,
    worker         TEXT,
    lease_deadline BIGINT,
    progress_iter  BIGINT NOT NULL DEFAULT 0,
    progress_total BIGINT NOT NULL DEFAULT 0,
    result         TEXT,
    hull_iou       DOUBLE PRECISION,
    score          DOUBLE PRECISION,
    loss           DOUBLE PRECISION,
    elapsed_ms     BIGINT,
    error          TEXT,
    completions    BIGINT NOT NULL DEFAULT 0,
    created_at     BIGINT NOT NULL,
    updated_at     BIGINT NOT NULL
);
CREATE INDEX tasks_by_job ON tasks (job_id, state, kind);
CREATE INDEX tasks_queue ON tasks (state, kind, user_id, id);
CREATE INDEX tasks_leases ON tasks (state, lease_deadline);

CREATE TABLE events (
    job_id     TEXT COLLATE "C" NOT NULL REFERENCES jobs (id),
    seq        BIGINT NOT NULL,
    kind       TEXT NOT NULL,
    data       TEXT NOT NULL,
    created_at BIGINT NOT NULL,
    PRIMARY KEY (job_id, seq)
);
