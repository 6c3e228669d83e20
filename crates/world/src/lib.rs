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
mod mirror;
mod obstacle;
mod polygon;
mod result;
mod shortcut;
mod site;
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
pub use mirror::Mirror;
pub use obstacle::Obstacle;
pub use result::{FailureKind, PlanResult};
pub use shortcut::{Piece, shortest_chain, shortest_chain_with_tail};
pub use site::{Bay, BayRow, MAX_SITE_RECTANGLES, SiteConfig, SiteDraw};
pub use workspace::{Problem, Workspace};

/// The `rand` that `Workspace::point_cloud` and `CollisionChecker::sample_free` take a
/// generator of, re-exported so that a caller needs no version of its own.
pub use rand;
/// The seeded generator every random routine of the project uses.
pub use rand_chacha::ChaCha8Rng;

/// The reference problem `boxes5` (five boxes in a 10 m square, ρ = 1) as JSON in the shared
/// problem schema (`data/boxes5.json`, the project's one copy): eval's five-obstacle
/// workspace, and the fixture of the tests and benches.
pub const BOXES5_JSON: &str = include_str!("../data/boxes5.json");

/// The reference problem `open10` (an empty 10 m square, ρ = 1) as JSON (`data/open10.json`).
pub const OPEN10_JSON: &str = include_str!("../data/open10.json");
