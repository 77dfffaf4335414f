-- Issue 12: a mask in several pieces. What the worker reported of the pieces a candidate
-- used (`CandidateSummary::pieces`, as JSON: {"used": 2, "left_out": 0, "dropped_specks": 1});
-- NULL for a one-piece mask with nothing dropped, and for rows stored before this migration.
ALTER TABLE tasks ADD COLUMN pieces TEXT;
