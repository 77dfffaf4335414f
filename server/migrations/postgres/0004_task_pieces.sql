-- See ../sqlite/0004_task_pieces.sql.
ALTER TABLE tasks ADD COLUMN pieces TEXT;
