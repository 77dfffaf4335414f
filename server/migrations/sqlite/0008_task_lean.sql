-- The result's largest slant of a glyph's strokes from the page's axes, degrees
-- (`CandidateSummary::lean`), so a client sees why a result's score falls below its hull
-- IoU where legibility and widest do not say. NULL for rows stored before this migration.
ALTER TABLE tasks ADD COLUMN lean DOUBLE PRECISION;
