//! The error type of this crate: why a plan could not be made, as a typed reason.

use rs_curves::Pose;

/// Why the planner could not produce a trajectory.
///
/// Planning failures (no feasible control, oscillation, stall, step cap, an exhausted
/// search) are variants like any other, so that a caller can report the reason (the
/// `failure` field of world's `PlanResult`) and count failures by kind.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A field of the planner configuration is out of its valid range.
    #[error("planner config field `{field}` = {value} is invalid: {reason}")]
    InvalidConfig {
        /// The field name as it appears in the serde form of `PlannerConfig`.
        field: &'static str,
        /// The offending value, printed.
        value: String,
        /// What the valid range is.
        reason: &'static str,
    },
    /// A field of one of the configuration's fallbacks (`PlannerConfig::fallback`) is out of
    /// its valid range.
    #[error("fallback {depth} of the planner config: {source}")]
    InvalidFallback {
        /// 1 for the first fallback, 2 for its own, ...
        depth: usize,
        /// What is wrong with it.
        source: Box<PlanError>,
    },
    /// The turning radius must be finite and strictly positive.
    #[error("turning radius rho = {rho} is invalid: it must be finite and > 0")]
    InvalidRadius {
        /// The radius that was given.
        rho: f64,
    },
    /// A coordinate of the start or goal is NaN or infinite.
    #[error("{which} pose field `{field}` = {value} is not finite")]
    NonFinitePose {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// `x`, `y` or `theta`.
        field: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// The start or goal pose lies outside the workspace bounds (the whole footprint must
    /// be inside them).
    #[error("{which} pose {pose:?} is out of the workspace bounds")]
    OutOfBounds {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// The pose.
        pose: Pose,
    },
    /// The start or goal pose collides with an obstacle.
    #[error("{which} pose {pose:?} is in collision")]
    InCollision {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// The pose.
        pose: Pose,
    },
    /// The cost-to-go was built for another turning radius than the planner's: a network
    /// trained at one ρ predicts wrong costs for a car with another.
    #[error(
        "cost-to-go `{cost}` was built for rho = {cost_rho} but the planner drives rho = {planner_rho}; \
         build the cost-to-go with the problem's rho"
    )]
    RhoMismatch {
        /// The cost-to-go's name.
        cost: String,
        /// The turning radius the cost-to-go was built for.
        cost_rho: f64,
        /// The planner's turning radius.
        planner_rho: f64,
    },
    /// The collision checker was built for another turning radius than the planner's: its
    /// RS finishes would be checked along curves the car does not drive.
    #[error(
        "the collision checker was built for rho = {checker_rho} but the planner drives rho = \
         {planner_rho}; build both with the problem's rho"
    )]
    CheckerRhoMismatch {
        /// The checker's turning radius.
        checker_rho: f64,
        /// The planner's turning radius.
        planner_rho: f64,
    },
    /// Every sampled control either collides, leaves the bounds or has a non-finite cost.
    #[error("no feasible control at step {step} from {pose:?} ({candidates} candidates tried)")]
    NoFeasibleControl {
        /// Planner steps taken before this one.
        step: usize,
        /// The pose the car was stuck at.
        pose: Pose,
        /// How many controls were tried.
        candidates: usize,
    },
    /// The car came back to the same discretised pose too often: the cost-to-go has a local
    /// minimum or a cycle here.
    #[error("oscillation at step {step}: pose {pose:?} visited {visits} times (limit {limit})")]
    Oscillation {
        /// Planner steps taken.
        step: usize,
        /// The pose that was revisited.
        pose: Pose,
        /// How often its cell was visited.
        visits: u32,
        /// `PlannerConfig::max_revisits`.
        limit: u32,
    },
    /// The cost-to-go stopped falling: `stall_steps` steps in a row found nothing lower
    /// than the lowest cost seen, so the car is circling a local minimum.
    #[error(
        "stalled at step {step} at {pose:?}: {stall_steps} steps without a cost-to-go below \
         {best_cost:.3}"
    )]
    Stalled {
        /// Planner steps taken.
        step: usize,
        /// Where the car is.
        pose: Pose,
        /// The lowest cost-to-go seen.
        best_cost: f64,
        /// `PlannerConfig::stall_steps`.
        stall_steps: usize,
    },
    /// The step cap was reached before the goal.
    #[error(
        "step cap of {max_steps} reached at {pose:?}, {position_error:.3} m and \
         {heading_error:.3} rad from the goal"
    )]
    StepCap {
        /// `PlannerConfig::max_steps`.
        max_steps: usize,
        /// Where the car ended.
        pose: Pose,
        /// Distance of the final position from the goal's.
        position_error: f64,
        /// Absolute heading difference to the goal, radians.
        heading_error: f64,
    },
    /// The best-first search (`PlannerConfig::search_expansions`) found no path: it popped
    /// its whole budget of nodes, or every lattice cell it could reach, without a
    /// collision-free finish. As a fallback it names the greedy descent's failure; run first
    /// (`PlannerConfig::search_first`) it has none.
    #[error(
        "search exhausted: the best-first search found no path in {expansions} expansions \
         (budget {budget}{}){}",
        exhausted_how(.expansions, .budget),
        after_greedy(.greedy)
    )]
    SearchExhausted {
        /// Nodes the search popped.
        expansions: usize,
        /// `PlannerConfig::search_expansions`.
        budget: usize,
        /// Why the greedy descent failed before the search ran; `None` when the search ran
        /// first (`PlannerConfig::search_first`).
        greedy: Option<Box<PlanError>>,
    },
    /// The heuristic says the goal cannot be reached from the start: for the classical
    /// heuristic (`ClassicalHeuristic`), no chain of free cells of its obstacle grid (obstacles
    /// grown by the footprint's inscribed radius) joins the start's cell to the goal's. Hybrid
    /// A* fails with this at once, before it expands a node.
    #[error(
        "goal {goal:?} is unreachable from start {start:?}: the heuristic `{heuristic}` is not \
         finite at the start"
    )]
    Unreachable {
        /// The heuristic's name.
        heuristic: String,
        /// The start pose.
        start: Pose,
        /// The goal pose.
        goal: Pose,
    },
    /// Hybrid A* ran out of its wall-clock limit (`HybridAStarConfig::time_limit_s`).
    #[error(
        "time limit of {limit_s} s reached after {elapsed_s:.3} s and {expansions} expansions \
         without a path"
    )]
    TimeLimit {
        /// Nodes expanded before the limit.
        expansions: usize,
        /// Time spent, s.
        elapsed_s: f64,
        /// The limit, s.
        limit_s: f64,
    },
    /// The network refused to generate a cost-to-go for this workspace (a model trained on
    /// workspaces of another size, a broken model file, ...).
    #[cfg(feature = "network")]
    #[error("network: {0}")]
    Network(#[source] hof_net::NetError),
    /// Reeds-Shepp curves rejected an input (a bug if it happens after validation).
    #[error("Reeds-Shepp: {0}")]
    Rs(#[from] rs_curves::RsError),
    /// The world crate rejected an input (a workspace, bounds, a collision checker or the
    /// heuristic's grid built on the way to planning), so that `?` composes in a function
    /// returning `PlanError`.
    #[error("world: {0}")]
    World(#[from] world::WorldError),
}

/// What ended an exhausted search: the budget, or an empty open list.
fn after_greedy(greedy: &Option<Box<PlanError>>) -> String {
    match greedy {
        Some(g) => format!(" after the greedy descent failed: {g}"),
        None => String::new(),
    }
}

fn exhausted_how(expansions: &usize, budget: &usize) -> &'static str {
    if expansions < budget { ", every reachable lattice cell tried" } else { "" }
}

impl PlanError {
    /// Planner steps taken before the failure, where the failure happened while planning.
    #[must_use]
    pub fn steps(&self) -> Option<usize> {
        match self {
            PlanError::NoFeasibleControl { step, .. }
            | PlanError::Oscillation { step, .. }
            | PlanError::Stalled { step, .. } => Some(*step),
            PlanError::StepCap { max_steps, .. } => Some(*max_steps),
            PlanError::SearchExhausted { greedy, .. } => greedy.as_ref().and_then(|g| g.steps()),
            _ => None,
        }
    }

    /// Whether the planner ran and found no path (a dead end, a cycle, a local minimum, the
    /// step cap, an exhausted search; for Hybrid A* also a goal its heuristic calls
    /// unreachable and the wall-clock limit), as opposed to an input or a configuration it
    /// refused.
    #[must_use]
    pub fn is_planning_failure(&self) -> bool {
        matches!(
            self,
            PlanError::NoFeasibleControl { .. }
                | PlanError::Oscillation { .. }
                | PlanError::Stalled { .. }
                | PlanError::StepCap { .. }
                | PlanError::SearchExhausted { .. }
                | PlanError::Unreachable { .. }
                | PlanError::TimeLimit { .. }
        )
    }

    /// The kind of failure, as the result record stores it.
    #[must_use]
    pub fn failure_kind(&self) -> world::FailureKind {
        use world::FailureKind as K;
        match self {
            PlanError::InvalidConfig { .. } | PlanError::InvalidFallback { .. } => K::InvalidConfig,
            PlanError::InvalidRadius { .. } => K::InvalidRadius,
            PlanError::NonFinitePose { .. } => K::NonFinitePose,
            PlanError::OutOfBounds { .. } => K::OutOfBounds,
            PlanError::InCollision { .. } => K::InCollision,
            PlanError::RhoMismatch { .. } => K::RhoMismatch,
            PlanError::CheckerRhoMismatch { .. } => K::CheckerRhoMismatch,
            PlanError::NoFeasibleControl { .. } => K::NoFeasibleControl,
            PlanError::Oscillation { .. } => K::Oscillation,
            PlanError::Stalled { .. } => K::Stalled,
            PlanError::StepCap { .. } => K::StepCap,
            PlanError::SearchExhausted { .. } => K::SearchExhausted,
            PlanError::Unreachable { .. } => K::Unreachable,
            PlanError::TimeLimit { .. } => K::TimeLimit,
            #[cfg(feature = "network")]
            PlanError::Network(_) => K::Network,
            PlanError::Rs(_) => K::ReedsShepp,
            PlanError::World(_) => K::World,
        }
    }

    /// A short stable name of the failure kind (`"no_feasible_control"`, ...), for counting:
    /// [`PlanError::failure_kind`]'s name.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        self.failure_kind().as_str()
    }
}
