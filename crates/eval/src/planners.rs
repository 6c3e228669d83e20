//! The planners under test and how one run of one planner on one problem is made: the
//! optimal Reeds-Shepp curve, RRT, RRT*, and the c2g planner over a cost-to-go (the exact
//! RS oracle, or a trained network, plain or floored by RS), greedy as in the paper or with
//! the best-first search fallback.

use std::sync::Arc;
use std::time::Instant;

use planner::{
    ClassicalHeuristic, CostToGo, Floored, MaxCost, Planner, PlannerConfig, RsCost, plan_result,
};
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use tree_sampler::{PlanOutcome, Rrt, RrtStar};
use world::{CollisionChecker, FailureKind, PlanResult, Problem, Workspace};

use crate::suite::SuiteKind;
use crate::{EntryCost, EvalConfig, EvalError, PlannerEntry};

/// Spacing of the waypoints of RS and RRT/RRT* paths, in units of ρ (as the c2g planner's
/// default samples).
const WAYPOINT_STEP_RHO: f64 = 0.05;

/// A cost-to-go made ready for one workspace ([`CostModel::prepare`]): each call gives a
/// run its own copy.
pub type Prepared<'a> =
    Box<dyn Fn() -> Result<Box<dyn CostToGo + Send>, EvalError> + Send + Sync + 'a>;

/// A trained cost-to-go model: for one workspace it generates the cost-to-go the c2g
/// planner follows (the paper's function-generating network run once per workspace).
pub trait CostModel: Send + Sync {
    /// Generates the cost-to-go of `workspace` for turning radius `rho`.
    fn instantiate(
        &self,
        workspace: &Workspace,
        rho: f64,
    ) -> Result<Box<dyn CostToGo + Send>, EvalError>;

    /// The cost-to-go of each of `workspaces` for `rho`, in their order, made ready for the
    /// runs on it: each [`Prepared`] call gives the same costs as
    /// [`CostModel::instantiate`] on that workspace. The default generates nothing ahead
    /// (each call instantiates); a model that shares work between workspaces does it here
    /// ([`crate::HofModel`]: one pass over the head for all of them).
    fn prepare<'a>(
        &'a self,
        workspaces: &[&'a Workspace],
        rho: f64,
    ) -> Result<Vec<Prepared<'a>>, EvalError> {
        Ok(workspaces
            .iter()
            .map(|&ws| Box::new(move || self.instantiate(ws, rho)) as Prepared<'a>)
            .collect())
    }
}

/// A run's network cost-to-go made ahead for its workspace, with the share of the batch's
/// generation time that counts as that workspace's setup (the batch's seconds over its
/// workspaces).
pub(crate) struct Ready<'a> {
    /// Gives the run its copy.
    pub make: &'a Prepared<'a>,
    /// Seconds of the batch per workspace.
    pub setup_s: f64,
}

/// Which dataset a network was trained on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainedOn {
    /// The paper's adaptive sampling.
    Adaptive,
    /// Uniform sampling (the paper's baseline).
    Uniform,
}

impl TrainedOn {
    /// `adaptive` or `uniform`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            TrainedOn::Adaptive => "adaptive",
            TrainedOn::Uniform => "uniform",
        }
    }
}

/// A model with the name it is reported under.
#[derive(Clone)]
pub struct NamedModel {
    /// Label used in planner names, e.g. `adaptive`, `uniform`, `adaptive-lb`.
    pub label: String,
    /// The dataset it was trained on.
    pub trained_on: TrainedOn,
    /// Whether it is the lower-bound head variant (cost = RS × (1 + softplus)).
    pub lower_bound_head: bool,
    /// The model.
    pub model: Arc<dyn CostModel>,
}

impl std::fmt::Debug for NamedModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NamedModel")
            .field("label", &self.label)
            .field("trained_on", &self.trained_on)
            .field("lower_bound_head", &self.lower_bound_head)
            .finish_non_exhaustive()
    }
}

/// One planner of the comparison.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum PlannerKind {
    /// The optimal obstacle-free Reeds-Shepp curve, successful when it is collision-free.
    ReedsShepp,
    /// RRT with RS steering (first solution).
    Rrt,
    /// RRT* with RS steering (best path at the time budget).
    RrtStar,
    /// Hybrid A* with the classical heuristic (`EvalConfig::hybrid_astar`); its time
    /// includes the per-workspace grid and the per-goal Dijkstra, its `iterations` are its
    /// expansions.
    HybridAStar,
    /// The c2g planner following the exact RS distance (the free-space oracle).
    C2gOracle {
        /// Whether the best-first search fallback runs where the greedy descent fails
        /// (`EvalConfig::search_expansions`); absent in records written before it existed.
        #[serde(default, skip_serializing_if = "is_false")]
        search: bool,
    },
    /// The c2g planner following model `model` (an index into [`Lineup::models`]).
    C2g {
        /// Index of the model.
        model: usize,
        /// Whether the prediction is floored by the RS distance.
        floored: bool,
        /// Whether the analytic RS expansion every few steps is switched off, so that the
        /// RS curve only finishes the path once a stop rule fires near the goal (the paper's
        /// planner; the network has to bring the car there).
        #[serde(default)]
        no_expansion: bool,
        /// Whether the best-first search fallback runs where the greedy descent fails
        /// (`EvalConfig::search_expansions`); absent in records written before it existed.
        #[serde(default, skip_serializing_if = "is_false")]
        search: bool,
        /// Whether that search runs on the coarse lattice first
        /// (`PlannerConfig::coarse_first`); absent in records written before it existed.
        #[serde(default, skip_serializing_if = "is_false")]
        coarse: bool,
    },
    /// Variant `index` of [`Lineup::variants`] (the profile's `eval.variants`).
    Entry {
        /// Index of the variant.
        index: usize,
    },
}

/// The suites the `search_weights` rows run on: those with obstacles, and the heuristic
/// line's own sets.
pub(crate) const WEIGHT_SUITES: [SuiteKind; 4] = [
    SuiteKind::FiveObstacles,
    SuiteKind::Cluttered,
    SuiteKind::HeuristicFive,
    SuiteKind::HeuristicCluttered,
];

/// The label of a `+search` row (`base`) run again at search weight `weight`
/// (`EvalConfig::search_weights`): `c2g-oracle+search@1.25`.
#[must_use]
pub(crate) fn weight_label(base: &str, weight: f64) -> String {
    format!("{base}@{weight}")
}

/// Whether `label` is one of the `search_weights` rows ([`weight_label`]), which the report
/// shows in a table of their own rather than among the planners' bars and comparisons.
#[must_use]
pub(crate) fn is_weight_row(label: &str) -> bool {
    label.contains('@')
}

/// Leaves a `false` search flag out of the records, so that they read as before it existed.
fn is_false(b: &bool) -> bool {
    !*b
}

/// Everything needed to run the comparison.
#[derive(Debug, Clone)]
pub struct Lineup {
    /// The trained models (may be empty: then only the model-free planners run).
    pub models: Vec<NamedModel>,
    /// Settings of the c2g planner (the profile's `planner` section).
    pub planner: PlannerConfig,
    /// The profile's own variants (`EvalConfig::variants`), run after the built-in c2g rows.
    pub variants: Vec<PlannerEntry>,
}

impl Lineup {
    /// The lineup of an evaluation: `models`, the profile's `planner` settings, and the
    /// profile's variants (`EvalConfig::variants`) followed by the rows of its
    /// `search_weights`: per weight, the main network's search and the RS oracle's with
    /// that weight, on the five-obstacle and cluttered suites and the heuristic sets
    /// (`WEIGHT_SUITES`). A weight equal to `planner.search_weight` adds nothing: the
    /// `+search` rows run at it already.
    /// Without a main network (the adaptive plain model) there is nothing to compare, and
    /// no weight adds a row.
    #[must_use]
    pub fn new(models: Vec<NamedModel>, planner: PlannerConfig, cfg: &EvalConfig) -> Lineup {
        let mut variants = cfg.variants.clone();
        let main =
            models.iter().find(|m| m.trained_on == TrainedOn::Adaptive && !m.lower_bound_head);
        let Some(m) = main else { return Lineup { models, planner, variants } };
        let mut search = planner.clone();
        search.search_expansions = cfg.search_expansions;
        search.search_first = cfg.search_first;
        for &w in cfg.search_weights.iter().filter(|&&w| w != planner.search_weight) {
            let planner = PlannerConfig { search_weight: w, ..search.clone() };
            variants.push(PlannerEntry {
                label: weight_label(&format!("c2g-{}+search", m.label), w),
                cost: EntryCost::Network(TrainedOn::Adaptive),
                planner: planner.clone(),
                suites: WEIGHT_SUITES.to_vec(),
            });
            variants.push(PlannerEntry {
                label: weight_label(crate::ORACLE_SEARCH_LABEL, w),
                cost: EntryCost::Oracle,
                planner,
                suites: WEIGHT_SUITES.to_vec(),
            });
        }
        Lineup { models, planner, variants }
    }

    /// The label of a planner in tables and files: `RS`, `RRT`, `RRT*`, `c2g-oracle`,
    /// `c2g-oracle+search`, `c2g-<model>`, `c2g-<model>-noexp`, `c2g-<model>+floor`,
    /// `c2g-<model>+search`.
    #[must_use]
    pub fn label(&self, kind: &PlannerKind) -> String {
        match kind {
            PlannerKind::ReedsShepp => "RS".into(),
            PlannerKind::Rrt => "RRT".into(),
            PlannerKind::RrtStar => "RRT*".into(),
            PlannerKind::HybridAStar => "Hybrid A*".into(),
            PlannerKind::C2gOracle { search } => {
                format!("c2g-oracle{}", if *search { "+search" } else { "" })
            }
            PlannerKind::Entry { index } => {
                self.variants.get(*index).map_or_else(|| "?".into(), |v| v.label.clone())
            }
            PlannerKind::C2g { model, floored, no_expansion, search, coarse } => {
                let name = self.models.get(*model).map_or("?", |m| m.label.as_str());
                let floor = if *floored { "+floor" } else { "" };
                let noexp = if *no_expansion { "-noexp" } else { "" };
                // `coarse` runs the fine search as its fallback, with or without `search`.
                let search = match (*search, *coarse) {
                    (_, true) => "+coarse",
                    (true, false) => "+search",
                    (false, false) => "",
                };
                format!("c2g-{name}{noexp}{floor}{search}")
            }
        }
    }

    /// The plain-head model trained on `on`, the first in lineup order.
    #[must_use]
    pub fn model_for(&self, on: TrainedOn) -> Option<&NamedModel> {
        self.models.get(self.model_index(on)?)
    }

    /// The index in [`Lineup::models`] of [`Lineup::model_for`]'s model.
    #[must_use]
    pub fn model_index(&self, on: TrainedOn) -> Option<usize> {
        self.models.iter().position(|m| m.trained_on == on && !m.lower_bound_head)
    }

    /// The index in [`Lineup::models`] of the network planner `kind` follows, if it
    /// follows one (a c2g row over a model, or a variant whose cost names one).
    #[must_use]
    pub fn network_of(&self, kind: &PlannerKind) -> Option<usize> {
        match kind {
            PlannerKind::C2g { model, .. } => Some(*model),
            PlannerKind::Entry { index } => match self.variants.get(*index)?.cost {
                EntryCost::Oracle | EntryCost::Classical => None,
                EntryCost::Network(on) | EntryCost::Floored(on) | EntryCost::MaxClassical(on) => {
                    self.model_index(on)
                }
            },
            _ => None,
        }
    }

    /// The planners run on a suite of `kind`, in table order.
    #[must_use]
    pub fn planners_for(&self, kind: SuiteKind, cfg: &EvalConfig) -> Vec<PlannerKind> {
        if kind.is_heuristic_set() {
            return self.heuristic_set_planners(kind, cfg);
        }
        let mut out = Vec::new();
        for (i, m) in self.models.iter().enumerate() {
            let main = m.trained_on == TrainedOn::Adaptive && !m.lower_bound_head;
            if !main && !kind.is_hard() && !cfg.uniform_on_all_suites {
                continue;
            }
            let c2g = |floored, no_expansion, search, coarse| PlannerKind::C2g {
                model: i,
                floored,
                no_expansion,
                search,
                coarse,
            };
            out.push(c2g(false, false, false, false));
            if cfg.floored_variant && !m.lower_bound_head {
                out.push(c2g(true, false, false, false));
            }
            if cfg.no_expansion_variant && !m.lower_bound_head {
                out.push(c2g(false, true, false, false));
            }
            if cfg.search_variant && !m.lower_bound_head {
                out.push(c2g(false, false, true, false));
            }
            if cfg.coarse_variant && main {
                out.push(c2g(false, false, true, true));
            }
        }
        for (index, v) in self.variants.iter().enumerate() {
            let model_ok = match v.cost {
                EntryCost::Oracle => true,
                EntryCost::Classical => true,
                EntryCost::Network(on) | EntryCost::Floored(on) | EntryCost::MaxClassical(on) => {
                    self.model_for(on).is_some()
                }
            };
            if model_ok && (v.suites.is_empty() || v.suites.contains(&kind)) {
                out.push(PlannerKind::Entry { index });
            }
        }
        out.push(PlannerKind::C2gOracle { search: false });
        if cfg.search_variant {
            out.push(PlannerKind::C2gOracle { search: true });
        }
        out.push(PlannerKind::ReedsShepp);
        if cfg.hybrid_astar.is_some() {
            out.push(PlannerKind::HybridAStar);
        }
        let baselines =
            !kind.is_hard() && (kind != SuiteKind::FreeSpace || cfg.baselines_in_free_space);
        if baselines {
            out.push(PlannerKind::Rrt);
            out.push(PlannerKind::RrtStar);
        }
        out
    }

    /// The planners of a heuristic set: the main network's search and the oracle's, each
    /// also at the `search_weights`, and the straight curve that tells which problems need
    /// a search at all. Nothing but the curve without `search_variant`.
    fn heuristic_set_planners(&self, kind: SuiteKind, cfg: &EvalConfig) -> Vec<PlannerKind> {
        let mut out = Vec::new();
        if cfg.search_variant {
            if let Some(model) = self.model_index(TrainedOn::Adaptive) {
                out.push(PlannerKind::C2g {
                    model,
                    floored: false,
                    no_expansion: false,
                    search: true,
                    coarse: false,
                });
            }
            out.push(PlannerKind::C2gOracle { search: true });
            for (index, v) in self.variants.iter().enumerate() {
                if is_weight_row(&v.label) && v.suites.contains(&kind) {
                    out.push(PlannerKind::Entry { index });
                }
            }
        }
        out.push(PlannerKind::ReedsShepp);
        out
    }
}

/// A failed run's record.
fn failure(
    problem: &Problem,
    label: &str,
    time_s: f64,
    kind: FailureKind,
    reason: String,
) -> PlanResult {
    PlanResult {
        problem: problem.name.clone(),
        planner: label.to_string(),
        success: false,
        length: None,
        planning_time_s: time_s,
        iterations: 0,
        waypoints: Vec::new(),
        failure: Some(reason),
        failure_kind: Some(kind),
        gear_switches: None,
    }
}

fn pose3(p: &Pose) -> [f64; 3] {
    [p.x, p.y, p.theta]
}

/// What a run measured beside its result record.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunStats {
    /// Seconds spent once per workspace before planning, not part of the record's planning
    /// time: generating the network's cost-to-go, or building the classical heuristic's
    /// grid (0 for the other planners, whose time includes all their work).
    pub setup_s: f64,
    /// Node expansions, for the planners that search (Hybrid A*, and c2g with
    /// `search_expansions > 0`) and found a path.
    pub expansions: Option<u64>,
    /// Seconds of the per-goal precompute (the classical heuristic's `set_goal`: its 2-D
    /// Dijkstra, or deferred only the field's reset), which the planning time includes; for
    /// the planners that have one.
    pub precompute_s: Option<f64>,
    /// How many runs timed it (`EvalConfig::timing_runs`); `None` for RRT and RRT*, which
    /// are timed once, and from a bare `run_one`.
    pub timing_runs: Option<u32>,
}

/// Runs one planner on one problem on the calling thread and returns its record and what
/// else it measured ([`RunStats`]: the per-workspace setup, reported apart since the paper
/// times the trajectory and the function is generated once per workspace; expansions; the
/// per-goal precompute). The record's time is this thread's wall-clock time around the
/// planning call. `seed` drives RRT and RRT*.
///
/// Errors are reserved for broken setups (an invalid ρ, a model that cannot be
/// instantiated); a planner that fails to find a path gives a record with `success: false`
/// and the reason.
pub fn run_one(
    kind: &PlannerKind,
    lineup: &Lineup,
    cfg: &EvalConfig,
    problem: &Problem,
    checker: &CollisionChecker,
    seed: u64,
) -> Result<(PlanResult, RunStats), EvalError> {
    run_one_with(kind, lineup, cfg, problem, checker, seed, None)
}

/// [`run_one`], where a c2g planner over a network takes its cost-to-go from `ready` when
/// given (made for this problem's workspace by [`Lineup::network_of`]'s model), and counts
/// `ready.setup_s` into its setup; the same record otherwise.
pub(crate) fn run_one_with(
    kind: &PlannerKind,
    lineup: &Lineup,
    cfg: &EvalConfig,
    problem: &Problem,
    checker: &CollisionChecker,
    seed: u64,
    ready: Option<&Ready<'_>>,
) -> Result<(PlanResult, RunStats), EvalError> {
    let label = lineup.label(kind);
    let rho = problem.rho;
    let (start, goal) = (problem.start, problem.goal);
    let plain = RunStats::default();
    match kind {
        PlannerKind::ReedsShepp => {
            let t0 = Instant::now();
            let rs = ReedsShepp::new(rho).map_err(|e| EvalError::upstream("rs-curves", e))?;
            let path =
                rs.shortest_path(&start, &goal).map_err(|e| EvalError::upstream("rs-curves", e))?;
            let free = checker.path_free(&start, &path);
            let time_s = t0.elapsed().as_secs_f64();
            if !free {
                return Ok((
                    failure(
                        problem,
                        &label,
                        time_s,
                        FailureKind::PathCollides,
                        "the optimal RS curve collides".into(),
                    ),
                    plain,
                ));
            }
            let waypoints = path
                .sample(&start, WAYPOINT_STEP_RHO * rho)
                .iter()
                .map(|s| pose3(&s.pose))
                .collect();
            let record = PlanResult {
                problem: problem.name.clone(),
                planner: label,
                success: true,
                length: Some(path.length()),
                planning_time_s: time_s,
                iterations: 1,
                waypoints,
                failure: None,
                failure_kind: None,
                gear_switches: Some(path.gear_switches() as u32),
            };
            Ok((record, plain))
        }
        PlannerKind::Rrt => {
            let t0 = Instant::now();
            let out = Rrt::new(cfg.rrt, checker).and_then(|p| p.plan(&start, &goal, seed));
            Ok((tree_record(problem, &label, out, t0.elapsed().as_secs_f64(), rho), plain))
        }
        PlannerKind::HybridAStar => {
            let config = cfg.hybrid_astar.clone().unwrap_or_default();
            let t0 = Instant::now();
            let mut hybrid = match planner::HybridAStar::new(config, rho) {
                Ok(h) => h,
                Err(e) => {
                    let time_s = t0.elapsed().as_secs_f64();
                    return Ok((
                        failure(problem, &label, time_s, e.failure_kind(), e.to_string()),
                        plain,
                    ));
                }
            };
            let outcome = hybrid.plan_problem(problem);
            let time_s = t0.elapsed().as_secs_f64();
            let mut record = plan_result(problem, &label, &outcome, time_s);
            record.planning_time_s = time_s;
            let stats = hybrid.stats();
            record.iterations = stats.expansions as u64;
            let run = RunStats {
                setup_s: 0.0,
                expansions: outcome.is_ok().then_some(stats.expansions as u64),
                precompute_s: Some(stats.precompute_s),
                timing_runs: None,
            };
            Ok((record, run))
        }
        PlannerKind::RrtStar => {
            let t0 = Instant::now();
            let out = RrtStar::new(cfg.rrt_star, checker).and_then(|p| p.plan(&start, &goal, seed));
            Ok((tree_record(problem, &label, out, t0.elapsed().as_secs_f64(), rho), plain))
        }
        PlannerKind::C2gOracle { search } => {
            let mut config = lineup.planner.clone();
            if *search {
                config.search_expansions = cfg.search_expansions;
                config.search_first = cfg.search_first;
            }
            let mut cost = RsCost::new(rho).map_err(|e| EvalError::upstream("planner", e))?;
            Ok(c2g_record(problem, &label, &config, checker, &mut cost, 0.0))
        }
        PlannerKind::C2g { model, floored, no_expansion, search, coarse } => {
            let mut config = lineup.planner.clone();
            if *no_expansion {
                config.expand_every = 0;
            }
            // The coarse search falls back to the `+search` variant's fine one.
            if *search || *coarse {
                config.search_expansions = cfg.search_expansions;
                config.search_first = cfg.search_first;
            }
            if *coarse {
                config = config.refined_coarse_first(cfg.search_expansions);
            }
            let m = lineup.models.get(*model).ok_or_else(|| EvalError::Inconsistent {
                what: format!("planner {label} names model {model}, which the lineup lacks"),
            })?;
            let cost = if *floored {
                EntryCost::Floored(m.trained_on)
            } else {
                EntryCost::Network(m.trained_on)
            };
            run_with_cost(cost, Some(m), ready, cfg, problem, &label, &config, checker)
        }
        PlannerKind::Entry { index } => {
            let v = lineup.variants.get(*index).ok_or_else(|| EvalError::Inconsistent {
                what: format!("planner variant {index} is not in the lineup"),
            })?;
            let model = match v.cost {
                EntryCost::Oracle | EntryCost::Classical => None,
                EntryCost::Network(on) | EntryCost::Floored(on) | EntryCost::MaxClassical(on) => {
                    Some(lineup.model_for(on).ok_or_else(|| EvalError::Inconsistent {
                        what: format!("planner {label} needs a {} model", on.as_str()),
                    })?)
                }
            };
            run_with_cost(v.cost, model, ready, cfg, problem, &label, &v.planner, checker)
        }
    }
}

/// [`run_one_with`], run up to [`EvalConfig::timing_runs`] times where the planner is
/// deterministic (all but RRT and RRT*), each run from scratch, until the runs so far took
/// [`EvalConfig::timing_budget_s`]: the result is the fastest run's record and stats, with
/// the number of runs in [`RunStats::timing_runs`] (see [`fastest_run`]).
pub(crate) fn run_timed(
    kind: &PlannerKind,
    lineup: &Lineup,
    cfg: &EvalConfig,
    problem: &Problem,
    checker: &CollisionChecker,
    seed: u64,
    ready: Option<&Ready<'_>>,
) -> Result<(PlanResult, RunStats), EvalError> {
    let once = || run_one_with(kind, lineup, cfg, problem, checker, seed, ready);
    if matches!(kind, PlannerKind::Rrt | PlannerKind::RrtStar) {
        return once();
    }
    fastest_run(cfg.timing_runs, cfg.timing_budget_s, once)
}

/// Runs `run` up to `runs` times, no run started once `budget_s` seconds have passed since
/// the first began, and keeps the fastest run's record and stats (the earliest among equal
/// times), with the number of runs in `timing_runs`. Every run must plan the same path as
/// the first: the same outcome, failure kind, iterations, gear switches, expansions, and
/// length and waypoints bit for bit; another is an inconsistency, not noise, and an error.
/// A run that hit a wall-clock limit (`FailureKind::TimeLimit`, as Hybrid A*'s
/// `time_limit_s` can) ends the repeats instead: the fastest of the runs before it stands.
fn fastest_run(
    runs: usize,
    budget_s: f64,
    mut run: impl FnMut() -> Result<(PlanResult, RunStats), EvalError>,
) -> Result<(PlanResult, RunStats), EvalError> {
    let t0 = Instant::now();
    let (first, first_stats) = run()?;
    let timed_out = |r: &PlanResult| r.failure_kind == Some(FailureKind::TimeLimit);
    let runs = if timed_out(&first) { 1 } else { runs };
    let (mut best, mut best_stats) = (first.clone(), first_stats);
    let mut done = 1;
    while done < runs && t0.elapsed().as_secs_f64() < budget_s {
        let (again, again_stats) = run()?;
        done += 1;
        if timed_out(&again) {
            break;
        }
        if !same_plan(&first, &first_stats, &again, &again_stats) {
            return Err(EvalError::Inconsistent {
                what: format!(
                    "{} planned {} differently on timing run {done}: length {:?}, then {:?}",
                    first.planner, first.problem, first.length, again.length
                ),
            });
        }
        if again.planning_time_s < best.planning_time_s {
            (best, best_stats) = (again, again_stats);
        }
    }
    best_stats.timing_runs = Some(u32::try_from(done).unwrap_or(u32::MAX));
    Ok((best, best_stats))
}

/// Whether two runs planned the same path: everything but the times and the failure's
/// wording, floats compared bit for bit.
fn same_plan(a: &PlanResult, sa: &RunStats, b: &PlanResult, sb: &RunStats) -> bool {
    let bits = |w: &[f64; 3]| w.map(f64::to_bits);
    a.success == b.success
        && a.failure_kind == b.failure_kind
        && a.iterations == b.iterations
        && a.gear_switches == b.gear_switches
        && sa.expansions == sb.expansions
        && a.length.map(f64::to_bits) == b.length.map(f64::to_bits)
        && a.waypoints.len() == b.waypoints.len()
        && a.waypoints.iter().zip(&b.waypoints).all(|(x, y)| bits(x) == bits(y))
}

/// Runs the c2g planner with `config` over the cost `cost` (`model` is the network it
/// names, if any; `ready` its cost-to-go made ahead, if any), timing the per-workspace
/// setup (network generation, heuristic grid) apart from the planning.
#[allow(clippy::too_many_arguments)]
fn run_with_cost(
    cost: EntryCost,
    model: Option<&NamedModel>,
    ready: Option<&Ready<'_>>,
    cfg: &EvalConfig,
    problem: &Problem,
    label: &str,
    config: &PlannerConfig,
    checker: &CollisionChecker,
) -> Result<(PlanResult, RunStats), EvalError> {
    let rho = problem.rho;
    let heuristic = cfg.hybrid_astar.as_ref().map(|h| h.heuristic.clone()).unwrap_or_default();
    let t0 = Instant::now();
    let network = || -> Result<Box<dyn CostToGo + Send>, EvalError> {
        let m = model.ok_or_else(|| EvalError::Inconsistent {
            what: format!("planner {label} follows a network but the lineup has none"),
        })?;
        match ready {
            Some(r) => (r.make)(),
            None => m.model.instantiate(&problem.workspace, rho),
        }
    };
    // The batch's share counts only where this run took its network from it.
    let batch_s = match (cost, ready) {
        (EntryCost::Oracle | EntryCost::Classical, _) | (_, None) => 0.0,
        (_, Some(r)) => r.setup_s,
    };
    let classical = || {
        ClassicalHeuristic::new(&problem.workspace, rho, &heuristic)
            .map_err(|e| EvalError::upstream("planner", e))
    };
    let upstream = |e| EvalError::upstream("planner", e);
    match cost {
        EntryCost::Oracle => {
            let mut cost = RsCost::new(rho).map_err(upstream)?;
            Ok(c2g_record(problem, label, config, checker, &mut cost, 0.0))
        }
        EntryCost::Network(_) => {
            let mut cost = network()?;
            let setup_s = batch_s + t0.elapsed().as_secs_f64();
            Ok(c2g_record(problem, label, config, checker, &mut cost, setup_s))
        }
        EntryCost::Floored(_) => {
            let mut cost = Floored::new(network()?, rho).map_err(upstream)?;
            let setup_s = batch_s + t0.elapsed().as_secs_f64();
            Ok(c2g_record(problem, label, config, checker, &mut cost, setup_s))
        }
        EntryCost::Classical => {
            let mut cost = classical()?;
            let setup_s = t0.elapsed().as_secs_f64();
            let (record, mut run) = c2g_record(problem, label, config, checker, &mut cost, setup_s);
            run.precompute_s = Some(cost.precompute_s());
            Ok((record, run))
        }
        EntryCost::MaxClassical(_) => {
            let mut cost = MaxCost::new(network()?, classical()?).map_err(upstream)?;
            let setup_s = batch_s + t0.elapsed().as_secs_f64();
            let (record, mut run) = c2g_record(problem, label, config, checker, &mut cost, setup_s);
            run.precompute_s = Some(cost.parts().1.precompute_s());
            Ok((record, run))
        }
    }
}

/// Plans with the c2g planner over `cost` and times it; `setup_s` is the per-workspace
/// setup already spent on `cost`.
fn c2g_record<C: CostToGo + ?Sized>(
    problem: &Problem,
    label: &str,
    config: &PlannerConfig,
    checker: &CollisionChecker,
    cost: &mut C,
    setup_s: f64,
) -> (PlanResult, RunStats) {
    let t0 = Instant::now();
    let mut planner = match Planner::new(config.clone(), problem.rho) {
        Ok(p) => p,
        Err(e) => {
            let time_s = t0.elapsed().as_secs_f64();
            let record = failure(problem, label, time_s, e.failure_kind(), e.to_string());
            return (record, RunStats { setup_s, ..RunStats::default() });
        }
    };
    let outcome = planner.plan(checker, cost, &problem.start, &problem.goal);
    let time_s = t0.elapsed().as_secs_f64();
    let mut record = plan_result(problem, label, &outcome, time_s);
    record.planning_time_s = time_s;
    let expansions = match &outcome {
        Ok(t) if config.search_expansions > 0 => Some(t.search_expansions as u64),
        _ => None,
    };
    (record, RunStats { setup_s, expansions, precompute_s: None, timing_runs: None })
}

/// The record of an RRT or RRT* run.
fn tree_record(
    problem: &Problem,
    label: &str,
    outcome: Result<PlanOutcome, tree_sampler::TreeError>,
    time_s: f64,
    rho: f64,
) -> PlanResult {
    let out = match outcome {
        Ok(o) => o,
        Err(e) => return failure(problem, label, time_s, FailureKind::Other, e.to_string()),
    };
    let mut record = out.to_plan_result(&problem.name, label, WAYPOINT_STEP_RHO * rho);
    record.planning_time_s = time_s;
    record
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn search_variants_are_labelled_and_records_read_as_before() {
        let lineup =
            Lineup { models: Vec::new(), planner: PlannerConfig::default(), variants: Vec::new() };
        let oracle = PlannerKind::C2gOracle { search: true };
        assert_eq!(lineup.label(&oracle), "c2g-oracle+search");
        assert_eq!(lineup.label(&PlannerKind::C2gOracle { search: false }), "c2g-oracle");
        let kind = PlannerKind::C2g {
            model: 0,
            floored: false,
            no_expansion: false,
            search: true,
            coarse: false,
        };
        assert_eq!(lineup.label(&kind), "c2g-?+search");
        // Without a model only the oracle gets a search variant, after the plain oracle.
        let cfg = EvalConfig::default();
        let kinds = lineup.planners_for(SuiteKind::FiveObstacles, &cfg);
        assert_eq!(kinds[..2], [PlannerKind::C2gOracle { search: false }, oracle.clone()]);
        let off = EvalConfig { search_variant: false, ..EvalConfig::default() };
        assert!(!lineup.planners_for(SuiteKind::FiveObstacles, &off).contains(&oracle));
        // Records without the flag (written before it existed) parse; records without
        // search serialize exactly as before.
        let old: PlannerKind = serde_json::from_str(r#"{"kind":"c2g_oracle"}"#).unwrap();
        assert_eq!(old, PlannerKind::C2gOracle { search: false });
        let text = r#"{"kind":"c2g","model":1,"floored":true,"no_expansion":false}"#;
        let old: PlannerKind = serde_json::from_str(text).unwrap();
        assert_eq!(
            old,
            PlannerKind::C2g {
                model: 1,
                floored: true,
                no_expansion: false,
                search: false,
                coarse: false,
            }
        );
        assert_eq!(serde_json::to_string(&old).unwrap(), text);
        let new = serde_json::to_string(&kind).unwrap();
        assert_eq!(serde_json::from_str::<PlannerKind>(&new).unwrap(), kind);
        let coarse = PlannerKind::C2g {
            model: 0,
            floored: false,
            no_expansion: false,
            search: true,
            coarse: true,
        };
        assert_eq!(lineup.label(&coarse), "c2g-?+coarse");
        let text = serde_json::to_string(&coarse).unwrap();
        assert!(text.contains(r#""coarse":true"#), "{text}");
        assert_eq!(serde_json::from_str::<PlannerKind>(&text).unwrap(), coarse);
        // The budget is checked.
        let zero = EvalConfig { search_expansions: 0, ..EvalConfig::default() };
        assert!(zero.validate().unwrap_err().to_string().contains("search_expansions"));
        let huge = EvalConfig { search_expansions: 2_000_000, ..off.clone() };
        assert!(huge.validate().is_err());
        let coarse_on = EvalConfig { search_expansions: 0, ..off.clone() };
        assert!(coarse_on.validate().unwrap_err().to_string().contains("coarse_variant"));
        let none = EvalConfig { search_expansions: 0, coarse_variant: false, ..off };
        assert!(none.validate().is_ok());
        // An exhausted search counts as one failure kind, whatever its numbers.
        let greedy = planner::PlanError::Stalled {
            step: 120,
            pose: Pose::new(1.0, 2.0, 0.5),
            best_cost: 3.0,
            stall_steps: 100,
        };
        let e = planner::PlanError::SearchExhausted {
            expansions: 17,
            budget: 2000,
            greedy: Some(Box::new(greedy)),
        };
        assert_eq!(crate::runner::failure_kind(&e.to_string()), "search exhausted", "{e}");
    }

    #[test]
    fn a_profile_variant_is_a_named_row_with_its_own_planner() {
        let text = r#"(variants: [
            (label: "c2g-rs-wide", cost: Oracle, planner: (curvature_levels: 13),
             suites: [free_space]),
            (label: "c2g-adaptive+wide", cost: Network(adaptive)),
        ])"#;
        let cfg: EvalConfig = ron::from_str(text).unwrap();
        cfg.validate().unwrap();
        let lineup = Lineup {
            models: Vec::new(),
            planner: PlannerConfig::default(),
            variants: cfg.variants.clone(),
        };
        // The oracle variant runs where its suites say; the network one needs its model.
        let free = lineup.planners_for(SuiteKind::FreeSpace, &cfg);
        let entry = PlannerKind::Entry { index: 0 };
        assert!(free.contains(&entry));
        assert!(!free.contains(&PlannerKind::Entry { index: 1 }));
        assert!(!lineup.planners_for(SuiteKind::FiveObstacles, &cfg).contains(&entry));
        assert_eq!(lineup.label(&entry), "c2g-rs-wide");
        let problem = Problem::from_json_str(world::OPEN10_JSON).unwrap();
        let checker = CollisionChecker::new(&problem.workspace, problem.rho).unwrap();
        let (r, _) = run_one(&entry, &lineup, &cfg, &problem, &checker, 0).unwrap();
        assert!(r.success && r.planner == "c2g-rs-wide", "{r:?}");
        // Labels are unique and not built-in ones.
        let dup: EvalConfig = ron::from_str(
            r#"(variants: [(label: "x", cost: Oracle), (label: "x", cost: Oracle)])"#,
        )
        .unwrap();
        assert!(dup.validate().unwrap_err().to_string().contains("unique"));
        let builtin: EvalConfig =
            ron::from_str(r#"(variants: [(label: "RRT*", cost: Oracle)])"#).unwrap();
        assert!(builtin.validate().is_err());
    }

    #[test]
    fn search_weights_need_a_network_and_the_search_rows() {
        // Without a network there is nothing to set against the oracle: no rows are added
        // (the eval's integration test checks the rows with one).
        let cfg: EvalConfig = ron::from_str("(search_weights: [1.0, 2.5])").unwrap();
        cfg.validate().unwrap();
        let lineup = Lineup::new(Vec::new(), PlannerConfig::default(), &cfg);
        assert!(lineup.variants.is_empty(), "{:?}", lineup.variants);
        // Weights below 1, repeated, not finite or too many are refused, and so are weights
        // without the `+search` rows they are set beside, and a profile variant whose label
        // has the rows' mark.
        for bad in [
            "(search_weights: [0.5])",
            "(search_weights: [1.5, 1.5])",
            "(search_weights: [1.0, 1e999])",
            "(search_weights: [1, 2, 3, 4, 5, 6, 7, 8, 9])",
            "(search_weights: [2.0], search_variant: false)",
        ] {
            let cfg: EvalConfig = ron::from_str(bad).unwrap();
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains("search_weights"), "{bad}: {e}");
        }
        let marked: EvalConfig =
            ron::from_str(r#"(variants: [(label: "c2g-adaptive+search@2", cost: Oracle)])"#)
                .unwrap();
        assert!(marked.validate().unwrap_err().to_string().contains('@'));
    }

    #[test]
    fn deterministic_planners_are_timed_over_runs_that_plan_the_same_path() {
        let problem = Problem::from_json_str(world::OPEN10_JSON).unwrap();
        let checker = CollisionChecker::new(&problem.workspace, problem.rho).unwrap();
        let lineup =
            Lineup { models: Vec::new(), planner: PlannerConfig::default(), variants: Vec::new() };
        let cfg = EvalConfig { timing_runs: 5, timing_budget_s: 60.0, ..EvalConfig::default() };
        let oracle = PlannerKind::C2gOracle { search: true };
        let once = run_one(&oracle, &lineup, &cfg, &problem, &checker, 0).unwrap().0;
        let (timed, stats) =
            run_timed(&oracle, &lineup, &cfg, &problem, &checker, 0, None).unwrap();
        assert_eq!(stats.timing_runs, Some(5));
        assert_eq!(timed.length.map(f64::to_bits), once.length.map(f64::to_bits));
        assert_eq!(timed.waypoints, once.waypoints);
        // A spent budget starts no second run; RRT's runs would differ, so it runs once.
        let spent = EvalConfig { timing_budget_s: 0.0, ..cfg.clone() };
        let (_, stats) = run_timed(&oracle, &lineup, &spent, &problem, &checker, 0, None).unwrap();
        assert_eq!(stats.timing_runs, Some(1));
        let (_, stats) =
            run_timed(&PlannerKind::Rrt, &lineup, &cfg, &problem, &checker, 7, None).unwrap();
        assert_eq!(stats.timing_runs, None);
        // The settings are checked.
        for bad in [
            EvalConfig { timing_runs: 0, ..EvalConfig::default() },
            EvalConfig { timing_runs: 101, ..EvalConfig::default() },
            EvalConfig { timing_budget_s: f64::NAN, ..EvalConfig::default() },
            EvalConfig { timing_budget_s: -1.0, ..EvalConfig::default() },
        ] {
            assert!(bad.validate().unwrap_err().to_string().contains("timing_"), "{bad:?}");
        }
    }

    /// A scripted run: its time and length, and a failure kind.
    fn scripted(time_s: f64, length: f64, kind: Option<FailureKind>) -> (PlanResult, RunStats) {
        let record = PlanResult {
            problem: "p".into(),
            planner: "x".into(),
            success: kind.is_none(),
            length: kind.is_none().then_some(length),
            planning_time_s: time_s,
            iterations: 3,
            waypoints: vec![[0.0, 0.0, 0.0], [length, 0.0, 0.0]],
            failure: kind.map(|k| k.label()),
            failure_kind: kind,
            gear_switches: Some(0),
        };
        (record, RunStats { setup_s: time_s, ..RunStats::default() })
    }

    #[test]
    fn the_fastest_of_the_timing_runs_is_kept_and_a_different_plan_is_an_error() {
        let play = |script: Vec<(PlanResult, RunStats)>, runs: usize| {
            let mut script = script.into_iter();
            let mut calls = 0;
            let out = fastest_run(runs, 60.0, || {
                calls += 1;
                Ok(script.next().unwrap())
            });
            (out, calls)
        };
        // The fastest run's record and stats, with the count; ties keep the earlier.
        let (out, calls) = play(
            vec![scripted(3.0, 5.0, None), scripted(1.0, 5.0, None), scripted(1.0, 5.0, None)],
            3,
        );
        let (r, st) = out.unwrap();
        assert_eq!((calls, r.planning_time_s, st.setup_s, st.timing_runs), (3, 1.0, 1.0, Some(3)));
        // Another length, or other waypoints with the same length, fail the evaluation.
        let (out, _) = play(vec![scripted(1.0, 5.0, None), scripted(1.0, 5.000001, None)], 2);
        assert!(out.unwrap_err().to_string().contains("differently on timing run 2"));
        let mut moved = scripted(1.0, 5.0, None);
        moved.0.waypoints[0][1] = 1e-12;
        let (out, _) = play(vec![scripted(1.0, 5.0, None), moved], 2);
        assert!(out.is_err());
        // A run stopped by a wall-clock limit ends the repeats with the first run's record.
        let limit = Some(FailureKind::TimeLimit);
        let (out, calls) = play(vec![scripted(2.0, 5.0, None), scripted(1.0, 0.0, limit)], 5);
        let (r, st) = out.unwrap();
        assert_eq!((calls, r.success, r.planning_time_s, st.timing_runs), (2, true, 2.0, Some(2)));
        let (out, calls) = play(vec![scripted(2.0, 0.0, limit)], 5);
        assert_eq!((calls, out.unwrap().1.timing_runs), (1, Some(1)));
        // A spent budget starts no second run.
        let mut script = vec![scripted(1.0, 5.0, None)].into_iter();
        let (_, st) = fastest_run(5, 0.0, || Ok(script.next().unwrap())).unwrap();
        assert_eq!(st.timing_runs, Some(1));
    }
}
