//! The space a car-like robot moves in; the crate documentation is its README below.
#![doc = include_str!("../README.md")]

mod bounds;
mod checker;
mod error;
mod footprint;
mod generator;
mod geom;
mod holonomic;
mod map;
mod obstacle;
mod polygon;
mod result;
mod workspace;

pub use bounds::Bounds;
pub use checker::CollisionChecker;
pub use error::WorldError;
pub use footprint::Footprint;
pub use generator::{GeneratorConfig, ObstacleMix};
pub use holonomic::{DistanceField, HolonomicGrid, MAX_HOLONOMIC_NODES};
pub use map::{
    FREE, GridMap, MAX_MAP_CELLS, MapMode, MapYaml, OCCUPIED, OccupancyGrid, UNKNOWN, UnknownCells,
};
pub use obstacle::Obstacle;
pub use result::PlanResult;
pub use workspace::{Problem, Workspace};
