-- See ../sqlite/0006_task_legibility.sql.
ALTER TABLE tasks ADD COLUMN legibility DOUBLE PRECISION;
