-- What the server validated, stored once at submit (issue 10: validate once into a
-- typed, versioned input; issue 13: an upload is binarised once, never decoded again).
--
-- jobs.input: the validated input record as JSON, versioned:
--   {"version": 1, "word": "...", "script": "latin" | null, "font": "..." | null,
--    "mask": {"source": "shape", "name": "shark"}
--          | {"source": "upload", "sizes": [256, 512], "sha256": "..."}}
-- NULL on rows stored before this migration: those are read from `spec` and `mask`.
ALTER TABLE jobs ADD COLUMN input TEXT;

-- An uploaded mask as binarised at submit, one canvas per size a level needs (the
-- global canvas, the local level's), each a grey PNG, black object on white: every
-- task, every download and every worker reads these. BYTEA: a blob on SQLite (any
-- type name holds one) and the byte type on PostgreSQL.
CREATE TABLE job_masks (
    job_id TEXT NOT NULL REFERENCES jobs (id),
    size   INTEGER NOT NULL,
    png    BYTEA NOT NULL,
    PRIMARY KEY (job_id, size)
);
