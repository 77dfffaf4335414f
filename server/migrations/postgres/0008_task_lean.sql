-- See ../sqlite/0008_task_lean.sql.
ALTER TABLE tasks ADD COLUMN lean DOUBLE PRECISION;
