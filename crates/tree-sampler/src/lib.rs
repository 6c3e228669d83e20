//! RRT and RRT* with Reeds-Shepp steering, the paper's two-phase trees and its training-pair
//! samplers (same-branch, cross-vertex, adaptive), and the ratio histogram.
//!
//! The crate writes no files: it returns planning outcomes and triplets, and callers store
//! them.
#![doc = include_str!("../README.md")]

mod dataset;
mod error;
mod grow;
mod histogram;
mod index;
mod planner;
mod report;
mod samples;
mod shorten;
mod tree;
mod two_phase;

pub use dataset::{
    GenConfig, GenStats, RatioBasis, WorkspaceSamples, check_triplet, generate_samples,
};
pub use error::TreeError;
pub use grow::Neighbours;
pub use histogram::{Histogram, ratio_histogram};
pub use planner::{
    Budget, CostSample, PlanOutcome, Rrt, RrtConfig, RrtStar, RrtStarConfig, Solution,
};
pub use report::{AnytimeSummary, SeedFigures, median_of};
pub use samples::{SampleKind, SamplerCounts, Triplet};
pub use shorten::Shorten;
pub use tree::Tree;
pub use two_phase::{TwoPhaseTree, build_trees};
