//! The one JSON result record that every planner's command line prints.

use serde::{Deserialize, Serialize};

use crate::error::WorldError;

/// What one planner run on one [`crate::Problem`] produced.
///
/// JSON, one object per run; `length`, `failure` and `gear_switches` are left out when
/// absent (and read as absent when missing). Unknown keys are errors on reading.
///
/// ```json
/// {"problem": "boxes5", "planner": "rrt_star", "success": true, "length": 12.3,
///  "planning_time_s": 1.0, "iterations": 860, "waypoints": [[1.0, 1.0, 0.0], ...],
///  "gear_switches": 1}
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanResult {
    /// The problem's name.
    pub problem: String,
    /// Which planner ran, e.g. `rrt`, `rrt_star`, `c2g`.
    pub planner: String,
    /// Whether a collision-free path from start to goal was found.
    pub success: bool,
    /// Path length in metres, when a path was found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Wall-clock planning time in seconds.
    pub planning_time_s: f64,
    /// Planner iterations (tree extensions, control steps).
    pub iterations: u64,
    /// The path as poses `[x, y, theta]`, start first (empty on failure).
    #[serde(default)]
    pub waypoints: Vec<[f64; 3]>,
    /// Why the run failed, when it did: the message, with its details.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// The kind of that failure, a stable name to count by (absent in records written
    /// before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_kind: Option<FailureKind>,
    /// How many times the path changes between forward and reverse, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_switches: Option<u32>,
}

/// Why a planner run failed, as a stable name (`snake_case` in JSON). The planner's
/// `PlanError::kind` names are these; the tree planners and eval add their own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum FailureKind {
    /// A planner setting out of range.
    InvalidConfig,
    /// A turning radius that is not finite and positive.
    InvalidRadius,
    /// A start or goal with a NaN or infinite field.
    NonFinitePose,
    /// A start or goal outside the workspace bounds.
    OutOfBounds,
    /// A start or goal in collision.
    InCollision,
    /// A cost-to-go built for another turning radius.
    RhoMismatch,
    /// A collision checker built for another turning radius.
    CheckerRhoMismatch,
    /// Every sampled control collides or has a non-finite cost.
    NoFeasibleControl,
    /// The car kept revisiting the same cell.
    Oscillation,
    /// No progress on the cost-to-go for too many steps.
    Stalled,
    /// The step limit was reached away from the goal.
    StepCap,
    /// The search spent its expansion budget or its open list.
    SearchExhausted,
    /// The heuristic says the goal cannot be reached from the start (Hybrid A*'s grid).
    Unreachable,
    /// A wall-clock limit was reached without a path (Hybrid A*).
    TimeLimit,
    /// The network could not generate a cost-to-go.
    Network,
    /// Reeds-Shepp curves rejected an input.
    ReedsShepp,
    /// The world crate rejected an input.
    World,
    /// A sampling planner (RRT, RRT*) found no solution within its budget.
    NoSolution,
    /// The optimal obstacle-free Reeds-Shepp curve collides.
    PathCollides,
    /// Anything else.
    Other,
}

impl FailureKind {
    /// The stable name, as in JSON (`"no_feasible_control"`, ...).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            FailureKind::InvalidConfig => "invalid_config",
            FailureKind::InvalidRadius => "invalid_radius",
            FailureKind::NonFinitePose => "non_finite_pose",
            FailureKind::OutOfBounds => "out_of_bounds",
            FailureKind::InCollision => "in_collision",
            FailureKind::RhoMismatch => "rho_mismatch",
            FailureKind::CheckerRhoMismatch => "checker_rho_mismatch",
            FailureKind::NoFeasibleControl => "no_feasible_control",
            FailureKind::Oscillation => "oscillation",
            FailureKind::Stalled => "stalled",
            FailureKind::StepCap => "step_cap",
            FailureKind::SearchExhausted => "search_exhausted",
            FailureKind::Unreachable => "unreachable",
            FailureKind::TimeLimit => "time_limit",
            FailureKind::Network => "network",
            FailureKind::ReedsShepp => "reeds_shepp",
            FailureKind::World => "world",
            FailureKind::NoSolution => "no_solution",
            FailureKind::PathCollides => "path_collides",
            FailureKind::Other => "other",
        }
    }

    /// A short phrase for tables: the stable name with spaces (`"no feasible control"`),
    /// or, for the two kinds not named after an error, the sentence the records have always
    /// carried (`"no solution within the budget"`, `"the optimal RS curve collides"`).
    #[must_use]
    pub fn label(self) -> String {
        match self {
            FailureKind::NoSolution => "no solution within the budget".into(),
            FailureKind::PathCollides => "the optimal RS curve collides".into(),
            other => other.as_str().replace('_', " "),
        }
    }
}

impl std::fmt::Display for FailureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PlanResult {
    /// Compact one-line JSON (the form planners print, one record per line).
    #[must_use]
    pub fn to_json(&self) -> String {
        // Plain numbers, strings and arrays always serialise.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Pretty JSON.
    #[must_use]
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses one record.
    pub fn from_json_str(s: &str) -> Result<PlanResult, WorldError> {
        serde_json::from_str(s)
            .map_err(|e| WorldError::Parse { format: "JSON", message: e.to_string() })
    }
}
