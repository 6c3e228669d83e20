//! Integration tests of the eval crate: figures, suites, export, report.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod figures;
