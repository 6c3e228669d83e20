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
    /// Why the run failed, when it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// How many times the path changes between forward and reverse, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_switches: Option<u32>,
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
