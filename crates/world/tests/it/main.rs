//! Integration tests of the world crate: formats, bad input, exact collision checks (against
//! parry2d as an independent oracle and against dense references), point clouds, generators,
//! ROS maps and planning on the example map.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod checks;
mod dense;
mod formats;
mod generate;
mod maps;
mod oracle;
mod plan;
mod site;
