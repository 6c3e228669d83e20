//! The `eval` section of a run profile: suite sizes, baseline budgets, figure settings.

use planner::PlannerConfig;
use serde::{Deserialize, Serialize};
use tree_sampler::{Budget, RrtConfig, RrtStarConfig};

use crate::{EvalError, ParkingSuite, SuiteKind, TrainedOn};

/// A c2g planner variant that a profile adds to the lineup without code (`eval.variants`):
/// its row label, the cost-to-go it follows and its whole planner configuration.
///
/// ```ron
/// variants: [
///     (label: "c2g-adaptive+wide", cost: Network(adaptive), planner: (curvature_levels: 13)),
///     (label: "c2g-oracle+c2f", cost: Oracle, planner: (search_expansions: 2000,
///         search_first: true, fallback: Some((search_expansions: 5000, search_first: true)))),
/// ]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerEntry {
    /// The row label in tables, files and figures: unique, and none of the built-in labels'
    /// forms (`RS`, `RRT`, `RRT*`, `c2g-oracle`, ...) so that no two rows share one.
    pub label: String,
    /// The cost-to-go the planner follows.
    pub cost: EntryCost,
    /// The planner's configuration, fallback chain included (a coarse-to-fine chain is a
    /// config with a `fallback`). Default: the planner's defaults.
    #[serde(default)]
    pub planner: PlannerConfig,
    /// The suites it runs on; empty, the default, is every suite.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub suites: Vec<SuiteKind>,
}

/// The heuristic line's own problems (`eval.heuristic_set`): more five-obstacle problems
/// and cluttered workspaces, drawn apart from the suites', on which only the network's
/// `+search` row, the RS oracle's and the straight RS curve run. A length ratio of two
/// searches that differ by a few tenths of a per cent needs hundreds of problems to have a
/// sign; the suites, which run RRT* for a second a problem, cannot hold that many.
///
/// ```ron
/// heuristic_set: (five_obstacle_problems: 256, cluttered_workspaces: 128),
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeuristicSet {
    /// Start/goal pairs on boxes5 (`SuiteKind::HeuristicFive`). Default 0.
    pub five_obstacle_problems: usize,
    /// Workspaces from the cluttered suite's generator (`SuiteKind::HeuristicCluttered`),
    /// each with `problems_per_workspace` pairs. Default 0.
    pub cluttered_workspaces: usize,
}

impl HeuristicSet {
    /// Whether the set is empty, so that nothing runs (and nothing is written).
    #[must_use]
    pub fn is_off(&self) -> bool {
        self.five_obstacle_problems == 0 && self.cluttered_workspaces == 0
    }
}

/// The most weights `EvalConfig::search_weights` may name.
const MAX_SEARCH_WEIGHTS: usize = 8;

/// The cost-to-go of a [`PlannerEntry`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum EntryCost {
    /// The exact obstacle-free Reeds-Shepp distance (the oracle).
    Oracle,
    /// The plain-head network trained on this dataset.
    Network(TrainedOn),
    /// That network's prediction floored by the Reeds-Shepp distance.
    Floored(TrainedOn),
    /// The classical Hybrid A* heuristic, max(RS, holonomic-with-obstacles distance)
    /// (`planner::ClassicalHeuristic`, on the grid of `EvalConfig::hybrid_astar`'s
    /// `heuristic` section): the c2g planner and its search with no network.
    Classical,
    /// max(network, classical heuristic): the network's prediction, raised to the classical
    /// heuristic wherever that is larger.
    MaxClassical(TrainedOn),
}

/// How the evaluation of one profile is run. Every field has a documented default sized for
/// the `quick` profile (a few dozen problems a suite, RRT* at one second a problem), so that
/// the whole evaluation takes a minute or two on two cores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Root seed of the evaluation; every problem and every planner run derives its own seed
    /// from it and its indices. Default `0x0E7A1`.
    pub seed: u64,
    /// Number of start/goal pairs in the free-space suite. Default 24.
    pub free_problems: usize,
    /// Number of start/goal pairs in the fixed five-obstacle workspace (boxes5). Default 16.
    pub five_obstacle_problems: usize,
    /// Number of fresh cluttered workspaces drawn from the profile's generator. Default 8.
    pub cluttered_workspaces: usize,
    /// Start/goal pairs per cluttered workspace. Default 2.
    pub problems_per_workspace: usize,
    /// The generator the cluttered suite draws its workspaces from, where it should not be
    /// the training one: a profile that trains on other obstacles (longer walls, say) can
    /// keep the suite of the profile it is compared with. Its bounds and robot must be the
    /// profile's. Default `None`, the training generator, and then not serialised.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cluttered_from: Option<world::GeneratorConfig>,
    /// Problems of each hard kind (reversed heading close by, parallel beside). Default 8.
    pub hard_problems: usize,
    /// The parking suite on the profile's site (bay to bay, entrance to bay); default off,
    /// and then not serialised.
    #[serde(skip_serializing_if = "ParkingSuite::is_off")]
    pub parking: ParkingSuite,
    /// Minimum start-goal distance of random problems, in units of ρ. Default 2.0.
    pub min_separation_rho: f64,
    /// The RRT baseline: tree-sampler's defaults (3 % goal bias, as in the paper, stop at
    /// the first solution) with a 2 s budget.
    pub rrt: RrtConfig,
    /// The RRT* baseline: tree-sampler's defaults with a 1 s budget; its best path at the
    /// deadline counts.
    pub rrt_star: RrtStarConfig,
    /// Run the RRT and RRT* baselines in the free-space suite too. Default true.
    pub baselines_in_free_space: bool,
    /// Hybrid A* (planner crate), the classical baseline, on every suite: the planner's
    /// `HybridAStarConfig`; `None` leaves it out. Default: its defaults.
    pub hybrid_astar: Option<planner::HybridAStarConfig>,
    /// Run the c2g planner with the network floored by the RS distance as a variant. Default true.
    pub floored_variant: bool,
    /// Run each plain network also with the planner's analytic RS expansion switched off
    /// (`expand_every = 0`): the RS curve then only finishes the path near the goal, as in
    /// the paper, so the network alone must bring the car there. Default true.
    pub no_expansion_variant: bool,
    /// Run each plain network, and the RS oracle, also with the planner's best-first search
    /// (beyond the paper; labels `c2g-<model>+search`, `c2g-oracle+search`): a weighted A*
    /// over the same controls with the cost-to-go as its heuristic, with at most
    /// `search_expansions` node expansions. The analytic RS expansion stays on, the
    /// prediction is not floored. Default true.
    pub search_variant: bool,
    /// Node-expansion budget of the `+search` variants (`PlannerConfig::search_expansions`),
    /// in 1..=1,000,000. Default 5000.
    pub search_expansions: usize,
    /// Whether the `+search` variants search from the start at once
    /// (`PlannerConfig::search_first`) rather than only where the greedy descent fails.
    /// Default true: a greedy run that succeeds can still end with a long path along a wall,
    /// which the fallback keeps.
    pub search_first: bool,
    /// Run the adaptive-data network also with that search on the coarse lattice first
    /// (beyond the paper; label `c2g-<model>+coarse`; `PlannerConfig::refined_coarse_first`,
    /// as in `PlannerConfig::coarse_to_fine`): 1ρ steps at 5 curvatures (K = 10), falling
    /// back to the `+search` variant's fine-lattice search where it fails, each with
    /// `search_expansions` and refining its first solution. Default true.
    pub coarse_variant: bool,
    /// Also train (in `cargo xtask pipeline`) and evaluate an adaptive-data model with the
    /// lower-bound head, cost = RS × (1 + softplus). Default false.
    pub lower_bound_variant: bool,
    /// Run the uniform-trained network on every suite, not only on the hard cases. Default true.
    pub uniform_on_all_suites: bool,
    /// Worker threads for the runs; 0 means one per core. Default 0.
    pub threads: usize,
    /// Runs of each deterministic planner on each problem (every planner but RRT and RRT*,
    /// which plan against a wall-clock budget, RRT* always to its end), each from scratch,
    /// of which the record keeps the fastest: a plan of tens of microseconds timed once
    /// measures the caches and the other worker as much as the planner. No run starts once
    /// the runs took `timing_budget_s`, so a slow planner runs once; every run must plan the
    /// same path, bit for bit, or the evaluation fails (a run stopped by Hybrid A*'s
    /// `time_limit_s` ends the repeats instead). 1 to 100; 1 times each plan once.
    /// Default 5.
    pub timing_runs: usize,
    /// The seconds after which no further timing run starts (`timing_runs`), each run's
    /// setup included; finite and >= 0. Default 0.05.
    pub timing_budget_s: f64,
    /// The heuristic line across search weights: for each weight, the main network's
    /// `+search` row and the RS oracle's run again on the five-obstacle and cluttered suites
    /// and the heuristic sets with `PlannerConfig::search_weight` set to it (labels
    /// `c2g-<model>+search@w`, `c2g-oracle+search@w`), so that the report can tell whether
    /// the network's length-time front lies below the oracle's, not only at the profile's
    /// one weight ([`weight_sweep`](crate::weight_sweep)). Each finite, >= 1, distinct; at most 8;
    /// needs `search_variant`; the planner's own weight adds no rows, and nothing runs
    /// without a trained adaptive model. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub search_weights: Vec<f64>,
    /// The heuristic line's own problems ([`HeuristicSet`]); needs `search_variant`.
    /// Default none, and then not serialised.
    #[serde(skip_serializing_if = "HeuristicSet::is_off")]
    pub heuristic_set: HeuristicSet,
    /// Cells per side of the cost-to-go cross-section figures. Default 64.
    pub figure_grid: usize,
    /// Goals of the cost-to-go cross-sections as `[x, y, θ]` with x and y as fractions of the
    /// workspace bounds (θ in radians). Default four goals spread over the workspace.
    pub figure_goals: Vec<[f64; 3]>,
    /// Trajectory panels drawn per suite figure. Default 4.
    pub figure_trajectories: usize,
    /// Planner variants added after the built-in c2g rows, each with its own label, cost
    /// and configuration ([`PlannerEntry`]). Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<PlannerEntry>,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            seed: 0x0E7A1,
            free_problems: 24,
            five_obstacle_problems: 16,
            cluttered_workspaces: 8,
            problems_per_workspace: 2,
            cluttered_from: None,
            hard_problems: 8,
            parking: ParkingSuite::default(),
            min_separation_rho: 2.0,
            rrt: RrtConfig { budget: Budget::seconds(2.0), ..RrtConfig::default() },
            rrt_star: RrtStarConfig { budget: Budget::seconds(1.0), ..RrtStarConfig::default() },
            baselines_in_free_space: true,
            hybrid_astar: Some(planner::HybridAStarConfig::default()),
            floored_variant: true,
            no_expansion_variant: true,
            search_variant: true,
            search_expansions: 5000,
            search_first: true,
            coarse_variant: true,
            lower_bound_variant: false,
            uniform_on_all_suites: true,
            threads: 0,
            timing_runs: 5,
            timing_budget_s: 0.05,
            search_weights: Vec::new(),
            heuristic_set: HeuristicSet::default(),
            figure_grid: 64,
            figure_goals: vec![
                [0.5, 0.5, 0.0],
                [0.25, 0.75, std::f64::consts::FRAC_PI_2],
                [0.75, 0.3, std::f64::consts::PI],
                [0.3, 0.25, -std::f64::consts::FRAC_PI_4],
            ],
            figure_trajectories: 4,
            variants: Vec::new(),
        }
    }
}

impl EvalConfig {
    /// Checks every field that could make a run impossible or meaningless; the error names
    /// the field and its value.
    pub fn validate(&self) -> Result<(), EvalError> {
        let bad = |field: &'static str, value: String, reason: &'static str| {
            Err(EvalError::InvalidConfig { field, value, reason })
        };
        self.rrt.validate().map_err(|e| EvalError::upstream("eval.rrt", e))?;
        self.rrt_star.validate().map_err(|e| EvalError::upstream("eval.rrt_star", e))?;
        for (i, v) in self.variants.iter().enumerate() {
            let builtin = ["RS", "RRT", "RRT*", crate::HYBRID_LABEL].contains(&v.label.as_str())
                || v.label.starts_with("c2g-oracle")
                || crate::planners::is_weight_row(&v.label);
            if v.label.trim().is_empty() || builtin {
                return bad(
                    "variants.label",
                    format!("{:?}", v.label),
                    "must be non-empty, not a built-in label, and without `@` (the search_weights rows' mark)",
                );
            }
            if self.variants.iter().take(i).any(|w| w.label == v.label) {
                return bad("variants.label", format!("{:?}", v.label), "must be unique");
            }
            v.planner.validate().map_err(|e| EvalError::upstream("eval.variants.planner", e))?;
        }
        if !self.search_weights.is_empty() && !self.search_variant {
            return bad(
                "search_weights",
                format!("{:?}", self.search_weights),
                "needs search_variant, whose rows they are set beside",
            );
        }
        if !self.heuristic_set.is_off() && !self.search_variant {
            return bad(
                "heuristic_set",
                format!("{:?}", self.heuristic_set),
                "needs search_variant: the set runs the +search rows",
            );
        }
        for (i, &w) in self.search_weights.iter().enumerate() {
            let repeated = self.search_weights.iter().take(i).any(|&v| v == w);
            if !(w.is_finite() && w >= 1.0) || repeated || i >= MAX_SEARCH_WEIGHTS {
                return bad(
                    "search_weights",
                    format!("{:?}", self.search_weights),
                    "each finite and >= 1, all distinct, at most 8",
                );
            }
        }
        if !(self.min_separation_rho.is_finite() && self.min_separation_rho >= 0.0) {
            return bad(
                "min_separation_rho",
                self.min_separation_rho.to_string(),
                "must be finite and >= 0",
            );
        }
        if self.figure_grid < 2 || self.figure_grid > 1024 {
            return bad("figure_grid", self.figure_grid.to_string(), "must lie in 2..=1024");
        }
        for g in &self.figure_goals {
            let inside = (0.0..=1.0).contains(&g[0]) && (0.0..=1.0).contains(&g[1]);
            if !inside || !g[2].is_finite() {
                return bad(
                    "figure_goals",
                    format!("{g:?}"),
                    "x and y are fractions in [0, 1], θ is finite",
                );
            }
        }
        if self.search_expansions > 1_000_000
            || ((self.search_variant || self.coarse_variant) && self.search_expansions == 0)
        {
            return bad(
                "search_expansions",
                self.search_expansions.to_string(),
                "must lie in 1..=1000000 (with search_variant or coarse_variant; <= 1000000 without)",
            );
        }
        if !(1..=100).contains(&self.timing_runs) {
            return bad("timing_runs", self.timing_runs.to_string(), "must lie in 1..=100");
        }
        if !(self.timing_budget_s.is_finite() && self.timing_budget_s >= 0.0) {
            return bad(
                "timing_budget_s",
                self.timing_budget_s.to_string(),
                "must be finite and >= 0",
            );
        }
        if let Some(g) = &self.cluttered_from {
            g.validate().map_err(|e| EvalError::upstream("eval.cluttered_from", e))?;
        }
        let workspaces = self.cluttered_workspaces + self.heuristic_set.cluttered_workspaces;
        if workspaces > 0 && self.problems_per_workspace == 0 {
            return bad(
                "problems_per_workspace",
                "0".into(),
                "must be > 0 with cluttered workspaces",
            );
        }
        Ok(())
    }

    /// The total number of problems the suites will hold.
    #[must_use]
    pub fn problem_count(&self) -> usize {
        self.free_problems
            + self.five_obstacle_problems
            + self.cluttered_workspaces * self.problems_per_workspace
            + 2 * self.hard_problems
            + self.parking.problem_count()
            + self.heuristic_set.five_obstacle_problems
            + self.heuristic_set.cluttered_workspaces * self.problems_per_workspace
    }
}
