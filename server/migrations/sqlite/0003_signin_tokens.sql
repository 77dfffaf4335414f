-- One-time studio sign-in tokens (issue 13): a loopback-bound server prints a sign-in
-- URL at start; the page posts its token once and gets a key of the local user. Only
-- the token's sha256 is kept; a redeemed or expired token's row is deleted.
CREATE TABLE signin_tokens (
    token_hash TEXT PRIMARY KEY,             -- sha256 hex of the token
    user_id    TEXT NOT NULL REFERENCES users (id),
    expires_at BIGINT NOT NULL,              -- Unix ms; refused from then on
    created_at BIGINT NOT NULL
);
