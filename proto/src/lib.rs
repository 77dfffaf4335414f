//! The wire contract shared by every MSTypography process (filled by the service issue).
