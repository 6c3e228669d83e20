//! world (being built).
