//! Integration tests of the world crate: formats, bad input, exact collision checks (against
//! parry2d as an independent oracle), point clouds and generators.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod checks;
mod formats;
mod generate;
mod oracle;
