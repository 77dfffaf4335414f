-- The word's legibility as the ranking read it (`CandidateSummary::legibility`, 0..=1),
-- so a client sees why a result's score falls below its hull IoU. NULL where no
-- recognizer reads the script, and for rows stored before this migration.
ALTER TABLE tasks ADD COLUMN legibility DOUBLE PRECISION;
