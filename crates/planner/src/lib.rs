//! The c2g planner: drives a Reeds-Shepp car down a cost-to-go, one sampled control at a time.
//!
#![doc = include_str!("../README.md")]

mod config;
mod cost;
mod error;
mod heuristic;
mod hybrid_astar;
mod lattice;
mod planner;
mod trajectory;

pub use config::{MAX_FALLBACKS, PlannerConfig};
#[cfg(feature = "network")]
pub use cost::NetworkCost;
pub use cost::{CostToGo, EuclideanCost, Floored, RsCost};
pub use error::PlanError;
pub use heuristic::{ClassicalHeuristic, HeuristicConfig, MaxCost};
pub use hybrid_astar::{HybridAStar, HybridAStarConfig, HybridStats};
pub use planner::{Control, Planner, Step};
pub use trajectory::{Arc, Finish, Trajectory, TrajectorySample, plan_result};
