//! Exact Reeds-Shepp (and Dubins) curves for a car with minimum turning radius ρ.
//!
//! The crate does no IO and knows nothing of obstacles or networks.

mod error;
mod pose;

pub use error::RsError;
pub use pose::{Gear, Pose, Segment, SegmentKind, advance, normalize_angle};
