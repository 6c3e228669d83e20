//! hof-net (being built).
