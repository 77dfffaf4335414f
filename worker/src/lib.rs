//! MSTypography engine.
