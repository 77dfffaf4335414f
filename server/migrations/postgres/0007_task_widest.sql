-- See ../sqlite/0007_task_widest.sql.
ALTER TABLE tasks ADD COLUMN widest DOUBLE PRECISION;
