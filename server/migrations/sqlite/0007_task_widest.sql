-- How far the result's most distorted glyph moved from the font's proportions
-- (`CandidateSummary::widest`, 1 when none did), so a client sees why a result's score
-- falls below its hull IoU where legibility does not say. NULL for rows stored before
-- this migration.
ALTER TABLE tasks ADD COLUMN widest DOUBLE PRECISION;
