//! The error type of this crate.

use rs_curves::RsError;
use world::WorldError;

/// What can go wrong while planning, growing trees or drawing training triplets.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TreeError {
    /// A configuration field holds a value the algorithms cannot use.
    #[error("config field `{field}` = {value} is invalid: {reason}")]
    InvalidConfig {
        /// The field's name, as spelt in the config file.
        field: &'static str,
        /// The offending value, printed.
        value: String,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The start or goal of a query is in collision or outside the bounds.
    #[error("{which} pose ({x}, {y}, {theta}) is in collision or outside the workspace bounds")]
    PoseNotFree {
        /// `start` or `goal`.
        which: &'static str,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
        /// Its heading.
        theta: f64,
    },
    /// Random sampling found no collision-free pose; the workspace is (nearly) full.
    #[error("no collision-free pose found in {tries} random tries: the workspace is too cluttered")]
    NoFreeSpace {
        /// How many poses were tried.
        tries: usize,
    },
    /// The trees hold too few edges to draw the pairs asked for (a very cluttered
    /// workspace, or tiny phase budgets).
    #[error(
        "trees with {vertices} vertices yielded {found} of the {wanted} same-branch pairs wanted"
    )]
    NoPairs {
        /// Vertices over all trees.
        vertices: usize,
        /// Pairs wanted.
        wanted: usize,
        /// Pairs found.
        found: usize,
    },
    /// A triplet breaks one of the dataset invariants.
    #[error("invalid triplet: {reason}")]
    InvalidTriplet {
        /// Which invariant failed, with the numbers.
        reason: String,
    },
    /// An internal invariant broke; this is a bug in this crate, please report it.
    #[error("internal inconsistency (a bug in tree-sampler): {reason}")]
    Inconsistent {
        /// What was found.
        reason: String,
    },
    /// A Reeds-Shepp query failed (a non-finite pose or radius).
    #[error(transparent)]
    Rs(#[from] RsError),
    /// Building the collision checker failed.
    #[error(transparent)]
    World(#[from] WorldError),
}

impl TreeError {
    /// Shorthand for [`TreeError::InvalidConfig`].
    pub(crate) fn config(
        field: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> TreeError {
        TreeError::InvalidConfig { field, value: value.to_string(), reason }
    }
}
