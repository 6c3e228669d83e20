//! Exact, fast Reeds-Shepp and Dubins curves; the crate documentation is its README below.
#![doc = include_str!("../README.md")]

mod batch;
mod curves;
mod error;
mod path;
mod pose;
mod solver;

pub use curves::{Dubins, MAX_RANGE, ReedsShepp};
pub use error::RsError;
pub use path::{PathSample, RsPath};
pub use pose::{Gear, Pose, Segment, SegmentKind, advance, normalize_angle};
