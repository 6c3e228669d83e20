//! dataset-io (being built).
