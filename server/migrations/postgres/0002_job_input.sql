-- See ../sqlite/0002_job_input.sql.
ALTER TABLE jobs ADD COLUMN input TEXT;

CREATE TABLE job_masks (
    job_id TEXT COLLATE "C" NOT NULL REFERENCES jobs (id),
    size   BIGINT NOT NULL,
    png    BYTEA NOT NULL,
    PRIMARY KEY (job_id, size)
);
