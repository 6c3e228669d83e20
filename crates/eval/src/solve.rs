//! One planner on one problem, outside any suite: RRT, RRT*, Hybrid A* or the c2g planner
//! over a chosen cost-to-go, with the budget, seed and waypoint spacing given; RRT / RRT*
//! medians over seeds; and the problem files of a folder with their summary. This is what
//! `cargo xtask plan` runs, and what a program that solves its own problem files calls.

use std::path::{Path, PathBuf};
use std::time::Instant;

use planner::{
    ClassicalHeuristic, CostToGo, EuclideanCost, Floored, HybridAStar, HybridAStarConfig,
    HybridStats, MaxCost, NetworkCost, PlanError, Planner, PlannerConfig, RsCost, Trajectory,
};
use tree_sampler::{
    AnytimeSummary, Budget, PlanOutcome, Rrt, RrtConfig, RrtStar, RrtStarConfig, SeedFigures,
};
use world::{CollisionChecker, PlanResult, Problem};

use crate::{EvalError, quantile};

/// Which planner [`solve`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// RRT with Reeds-Shepp steering (tree-sampler), stopping at its first solution;
    /// reported as `rrt`.
    Rrt,
    /// RRT* with Reeds-Shepp steering (tree-sampler), anytime until the budget; reported as
    /// `rrt_star`.
    RrtStar,
    /// Hybrid A* (planner crate) with the classical heuristic; reported as `hybrid_astar`,
    /// its `iterations` the expansions.
    HybridAStar,
    /// The c2g planner following a cost-to-go; reported as `c2g` (network) or
    /// `c2g_<cost>`, with `+search` when it searches and `+fallback` for a chain.
    C2g(C2gCost),
}

/// The cost-to-go the c2g planner follows in [`solve`]. With the `clap` feature it is a
/// `clap::ValueEnum` (`network`, `floored`, `rs`, `euclid`, `classical`, `max`; these
/// comments are the values' help).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum C2gCost {
    /// The trained network of `--model`.
    Network,
    /// max(network, RS distance).
    Floored,
    /// The exact Reeds-Shepp distance, the free-space oracle.
    Rs,
    /// The Euclidean distance, an ablation.
    Euclid,
    /// The classical Hybrid A* heuristic, max(RS, holonomic distance with obstacles), with no
    /// network.
    Classical,
    /// max(network, classical heuristic).
    Max,
}

impl C2gCost {
    /// Whether this cost needs a trained model.
    #[must_use]
    pub fn needs_model(self) -> bool {
        matches!(self, C2gCost::Network | C2gCost::Floored | C2gCost::Max)
    }

    /// Its name on the command line and in planner names: `network`, `floored`, `rs`,
    /// `euclid`, `classical`, `max`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            C2gCost::Network => "network",
            C2gCost::Floored => "floored",
            C2gCost::Rs => "rs",
            C2gCost::Euclid => "euclid",
            C2gCost::Classical => "classical",
            C2gCost::Max => "max",
        }
    }
}

/// How [`solve`] runs its planner.
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// The planner.
    pub solver: Solver,
    /// Wall-clock limit, s: RRT / RRT* default to 1 s unless `iterations` is given; for
    /// Hybrid A* it replaces `hybrid.time_limit_s`.
    pub time_limit_s: Option<f64>,
    /// Iteration limit (RRT / RRT*), or expansion budget (Hybrid A*); alone it makes an
    /// RRT / RRT* run reproducible bit for bit.
    pub iterations: Option<u64>,
    /// Seed of RRT and RRT*.
    pub seed: u64,
    /// Spacing of the result's waypoints, m.
    pub step: f64,
    /// c2g: a best-first search popping at most this many nodes instead of the greedy
    /// descent, in every configuration of the chain (0 keeps `planner`'s own setting).
    pub search: usize,
    /// c2g with `search > 0`: search only where the greedy descent fails.
    pub search_fallback: bool,
    /// c2g with a network: threads sharing each step's batch of candidates (1: one core).
    pub lanes: usize,
    /// c2g and Hybrid A*: plan the problem this many times with one planner and report
    /// the fastest run (the others are the same plan: both planners are deterministic), so
    /// that a time is the warm planner's, not its first allocations'. 1 to 1,000; RRT and
    /// RRT* take 1 only (their medians over seeds are `tree_seed_summary`'s).
    pub repeat: usize,
    /// Settings of the c2g planner.
    pub planner: PlannerConfig,
    /// Settings of Hybrid A*, whose `heuristic` is also the grid of the classical costs.
    pub hybrid: HybridAStarConfig,
}

impl SolveOptions {
    /// `solver` with the defaults of `cargo xtask plan`: RRT / RRT* for 1 s, seed 0,
    /// waypoints every 5 cm, one lane, default planner settings.
    #[must_use]
    pub fn new(solver: Solver) -> SolveOptions {
        SolveOptions {
            solver,
            time_limit_s: None,
            iterations: None,
            seed: 0,
            step: 0.05,
            search: 0,
            search_fallback: false,
            lanes: 1,
            repeat: 1,
            planner: PlannerConfig::default(),
            hybrid: HybridAStarConfig::default(),
        }
    }

    /// The budget of an RRT or RRT* run: `time_limit_s`, else 1 s unless `iterations` caps
    /// it.
    #[must_use]
    pub fn tree_budget(&self) -> Budget {
        let default = if self.iterations.is_some() { None } else { Some(1.0) };
        Budget { time_limit_s: self.time_limit_s.or(default), max_iterations: self.iterations }
    }
}

/// The network's generation for one workspace, as [`solve`] measured it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkInfo {
    /// Width of the generated MLP.
    pub width: usize,
    /// Parameters the head generated.
    pub generated_params: usize,
    /// Seconds of the generation (encoder and head), not part of the planning time.
    pub encoder_s: f64,
}

/// What a [`solve`] run did beside its record, per planner.
#[derive(Debug)]
#[non_exhaustive]
pub enum SolveDetail {
    /// RRT or RRT*: the whole outcome (tree size, history).
    Tree(PlanOutcome),
    /// Hybrid A*: its counters and outcome.
    HybridAStar {
        /// Expansions, nodes, shots, precompute.
        stats: HybridStats,
        /// The trajectory or why there is none.
        outcome: Result<Trajectory, PlanError>,
    },
    /// The c2g planner.
    C2g {
        /// The network's generation, for the costs that have one.
        network: Option<NetworkInfo>,
        /// The trajectory or why there is none.
        outcome: Result<Trajectory, PlanError>,
    },
}

/// One [`solve`] run: the result record and what else it measured.
#[derive(Debug)]
pub struct SolveRun {
    /// The record every planner prints.
    pub result: PlanResult,
    /// The planner's own figures.
    pub detail: SolveDetail,
}

/// Runs `options.solver` once on `problem` (on the calling thread) and returns its
/// [`PlanResult`] and details. `model` is the network of the costs that need one
/// ([`C2gCost::needs_model`]); it is ignored otherwise. The record's time is the planning
/// call's wall-clock time; for the c2g planner the network's generation is not part of it.
///
/// A planner that runs and finds no path gives a record with `success: false`. Errors are a
/// broken setup: an invalid ρ or configuration, a missing or mismatched model.
///
/// ```
/// use eval::{C2gCost, SolveOptions, Solver, solve};
/// let problem = world::Problem::from_json_str(world::BOXES5_JSON)?;
/// let run = solve(&problem, &SolveOptions::new(Solver::C2g(C2gCost::Rs)), None)?;
/// assert!(run.result.success && run.result.planner == "c2g_rs");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn solve(
    problem: &Problem,
    options: &SolveOptions,
    model: Option<&hof_net::Model>,
) -> Result<SolveRun, EvalError> {
    solve_generated(problem, options, model, None)
}

/// [`solve`] with the network's function for `problem`'s workspace already generated (for
/// example by [`batch_functions`]); with `None`, or for a cost without a network, it is
/// exactly [`solve`].
///
/// # Errors
/// As [`solve`].
pub fn solve_generated(
    problem: &Problem,
    options: &SolveOptions,
    model: Option<&hof_net::Model>,
    generated: Option<hof_net::C2gFunction>,
) -> Result<SolveRun, EvalError> {
    let tree = matches!(options.solver, Solver::Rrt | Solver::RrtStar);
    if !(1..=MAX_REPEAT).contains(&options.repeat) || (tree && options.repeat > 1) {
        return Err(EvalError::InvalidConfig {
            field: "repeat",
            value: options.repeat.to_string(),
            reason: if tree {
                "RRT and RRT* plan once a seed (medians over seeds: --seeds)"
            } else {
                "must be in 1..=1000"
            },
        });
    }
    match options.solver {
        Solver::Rrt | Solver::RrtStar => {
            let checker = checker(problem)?;
            let outcome = tree_plan(options, problem, &checker, options.seed)?;
            let result = outcome.to_plan_result(&problem.name, tree_name(options), options.step);
            Ok(SolveRun { result, detail: SolveDetail::Tree(outcome) })
        }
        Solver::HybridAStar => hybrid(options, problem),
        Solver::C2g(cost) => c2g(options, cost, problem, model, generated),
    }
}

/// The network functions of `problems`' workspaces, one per problem, made by
/// [`hof_net::Model::functions`]: one pass over the model's head for the distinct
/// workspaces of each turning radius, the same bits as [`hof_net::Model::function`] makes
/// for each alone. Where a batch is refused (a ρ or workspace the model does not take) its
/// problems get `None`, so that [`solve_generated`] makes each one alone and reports its
/// own error. The second value is what each pass did, for a log line.
#[must_use]
pub fn batch_functions(
    model: &hof_net::Model,
    problems: &[Problem],
) -> (Vec<Option<hof_net::C2gFunction>>, Vec<BatchPass>) {
    let mut out: Vec<Option<hof_net::C2gFunction>> = vec![None; problems.len()];
    let mut passes = Vec::new();
    let mut rhos: Vec<f64> = Vec::new();
    for p in problems {
        if !rhos.iter().any(|r| r.to_bits() == p.rho.to_bits()) {
            rhos.push(p.rho);
        }
    }
    for rho in rhos {
        let mine: Vec<usize> = (0..problems.len())
            .filter(|&i| problems.get(i).is_some_and(|p| p.rho.to_bits() == rho.to_bits()))
            .collect();
        // Distinct workspaces, and which of them each problem has.
        let mut spaces: Vec<&world::Workspace> = Vec::new();
        let mut which = Vec::with_capacity(mine.len());
        for p in mine.iter().filter_map(|&i| problems.get(i)) {
            let k = spaces.iter().position(|s| **s == p.workspace).unwrap_or(spaces.len());
            if k == spaces.len() {
                spaces.push(&p.workspace);
            }
            which.push(k);
        }
        let t = Instant::now();
        let Ok(functions) = model.functions(&spaces, rho) else { continue };
        passes.push(BatchPass {
            workspaces: spaces.len(),
            problems: mine.len(),
            seconds: t.elapsed().as_secs_f64(),
        });
        for (&i, &k) in mine.iter().zip(&which) {
            if let (Some(slot), Some(f)) = (out.get_mut(i), functions.get(k)) {
                *slot = Some(f.clone());
            }
        }
    }
    (out, passes)
}

/// One pass of [`batch_functions`] over the model's head.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchPass {
    /// Distinct workspaces generated.
    pub workspaces: usize,
    /// Problems they serve.
    pub problems: usize,
    /// Wall-clock seconds of the pass.
    pub seconds: f64,
}

/// RRT or RRT* over seeds `options.seed .. options.seed + seeds`: the medians of
/// iterations/s, first-solution time and length, and the length at 1 s and at the time
/// limit (when it is not 1 s). `on_seed` sees each seed's figures as they come.
pub fn tree_seed_summary(
    problem: &Problem,
    options: &SolveOptions,
    seeds: u64,
    mut on_seed: impl FnMut(&SeedFigures),
) -> Result<AnytimeSummary, EvalError> {
    if !matches!(options.solver, Solver::Rrt | Solver::RrtStar) {
        return Err(EvalError::InvalidConfig {
            field: "solver",
            value: format!("{:?}", options.solver),
            reason: "medians over seeds are for RRT and RRT*",
        });
    }
    let checker = checker(problem)?;
    let mut checkpoints = vec![1.0];
    if let Some(t) = options.tree_budget().time_limit_s.filter(|&t| t != 1.0) {
        checkpoints.push(t);
    }
    let mut runs = Vec::new();
    for seed in options.seed..options.seed.saturating_add(seeds) {
        let fig =
            SeedFigures::of(seed, &tree_plan(options, problem, &checker, seed)?, &checkpoints);
        on_seed(&fig);
        runs.push(fig);
    }
    Ok(AnytimeSummary::new(tree_name(options), &checkpoints, runs))
}

/// The problem files of a folder: its `.json` and `.ron` files, in name order (an error
/// when there are none).
pub fn problem_files(dir: &Path) -> Result<Vec<PathBuf>, EvalError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| EvalError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json" || x == "ron"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(EvalError::NoProblemFiles { dir: dir.to_path_buf() });
    }
    Ok(files)
}

/// The summary of many runs: solved runs (success with a length), and the planning-time
/// quantiles over all runs and the median length over the solved ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FolderSummary {
    /// Runs that succeeded with a length.
    pub solved: usize,
    /// All runs.
    pub total: usize,
    /// Median planning time over all runs, s.
    pub time_median_s: f64,
    /// 90th-percentile planning time over all runs, s.
    pub time_p90_s: f64,
    /// Median length of the solved runs, m; `None` when none was solved.
    pub length_median: Option<f64>,
}

impl FolderSummary {
    /// Summarises `results`.
    #[must_use]
    pub fn of(results: &[PlanResult]) -> FolderSummary {
        let times: Vec<f64> = results.iter().map(|r| r.planning_time_s).collect();
        let lengths: Vec<f64> =
            results.iter().filter(|r| r.success).filter_map(|r| r.length).collect();
        FolderSummary {
            solved: lengths.len(),
            total: results.len(),
            time_median_s: quantile(&times, 0.5),
            time_p90_s: quantile(&times, 0.9),
            length_median: (!lengths.is_empty()).then(|| quantile(&lengths, 0.5)),
        }
    }
}

fn checker(problem: &Problem) -> Result<CollisionChecker, EvalError> {
    CollisionChecker::new(&problem.workspace, problem.rho)
        .map_err(|e| EvalError::upstream("world", e))
}

fn tree_name(options: &SolveOptions) -> &'static str {
    if options.solver == Solver::Rrt { "rrt" } else { "rrt_star" }
}

/// One RRT or RRT* run from tree-sampler.
fn tree_plan(
    options: &SolveOptions,
    problem: &Problem,
    checker: &CollisionChecker,
    seed: u64,
) -> Result<PlanOutcome, EvalError> {
    let budget = options.tree_budget();
    let (start, goal) = (&problem.start, &problem.goal);
    let out = if options.solver == Solver::Rrt {
        let cfg = RrtConfig { budget, ..RrtConfig::default() };
        Rrt::new(cfg, checker).and_then(|p| p.plan(start, goal, seed))
    } else {
        let cfg = RrtStarConfig { budget, ..RrtStarConfig::default() };
        RrtStar::new(cfg, checker).and_then(|p| p.plan(start, goal, seed))
    };
    out.map_err(|e| EvalError::upstream("tree-sampler", e))
}

/// Most runs `SolveOptions::repeat` may ask for.
const MAX_REPEAT: usize = 1000;

/// Runs `plan` `repeat` times (at least once) and returns the last outcome with the fastest
/// run's seconds.
fn fastest<T>(mut repeat: usize, mut plan: impl FnMut() -> T) -> (T, f64) {
    let mut best = f64::INFINITY;
    loop {
        let t = Instant::now();
        let outcome = plan();
        best = best.min(t.elapsed().as_secs_f64());
        if repeat <= 1 {
            return (outcome, best);
        }
        repeat -= 1;
    }
}

/// Hybrid A* with the classical heuristic; the obstacle grid and the per-goal Dijkstra
/// count in its planning time.
fn hybrid(options: &SolveOptions, problem: &Problem) -> Result<SolveRun, EvalError> {
    let mut config =
        HybridAStarConfig { sample_step_rho: options.step / problem.rho, ..options.hybrid.clone() };
    if let Some(t) = options.time_limit_s {
        config.time_limit_s = t;
    }
    if let Some(n) = options.iterations {
        config.max_expansions = usize::try_from(n).unwrap_or(usize::MAX);
    }
    let mut planner =
        HybridAStar::new(config, problem.rho).map_err(|e| EvalError::upstream("planner", e))?;
    let (outcome, elapsed_s) = fastest(options.repeat, || planner.plan_problem(problem));
    let stats = planner.stats();
    let mut result = planner::plan_result(problem, "hybrid_astar", &outcome, elapsed_s);
    result.iterations = stats.expansions as u64;
    Ok(SolveRun { result, detail: SolveDetail::HybridAStar { stats, outcome } })
}

/// The c2g planner following `cost`.
fn c2g(
    options: &SolveOptions,
    cost_kind: C2gCost,
    problem: &Problem,
    model: Option<&hof_net::Model>,
    generated: Option<hof_net::C2gFunction>,
) -> Result<SolveRun, EvalError> {
    let rho = problem.rho;
    let upstream = |e| EvalError::upstream("planner", e);
    let checker = checker(problem)?;
    let mut config = options.planner.clone();
    let classical = || {
        ClassicalHeuristic::new(&problem.workspace, rho, &options.hybrid.heuristic)
            .map_err(upstream)
    };
    config.for_each_in_chain(|c| {
        c.sample_step_rho = options.step / rho;
        if options.search > 0 {
            c.search_expansions = options.search;
            c.search_first = !options.search_fallback;
        }
    });
    let (searches, chained) = (config.search_expansions > 0, config.fallback.is_some());
    let mut planner = Planner::new(config, rho).map_err(upstream)?;
    let mut network = None;
    let mut cost: Box<dyn CostToGo> = match cost_kind {
        C2gCost::Rs => Box::new(RsCost::new(rho).map_err(upstream)?),
        C2gCost::Euclid => Box::new(EuclideanCost::new()),
        C2gCost::Classical => Box::new(classical()?),
        C2gCost::Network | C2gCost::Floored | C2gCost::Max => {
            let model = model.ok_or_else(|| EvalError::InvalidConfig {
                field: "model",
                value: "none".into(),
                reason: "the network, floored and max costs need a trained model",
            })?;
            let t = Instant::now();
            let mut net = match generated {
                Some(f) => NetworkCost::from_function(f, rho),
                None => NetworkCost::new(model, &problem.workspace, rho).map_err(upstream)?,
            };
            net.set_lanes(options.lanes);
            network = Some(NetworkInfo {
                width: net.function().width(),
                generated_params: net.function().generated_params(),
                encoder_s: t.elapsed().as_secs_f64(),
            });
            match cost_kind {
                C2gCost::Floored => Box::new(Floored::new(net, rho).map_err(upstream)?),
                C2gCost::Max => Box::new(MaxCost::new(net, classical()?).map_err(upstream)?),
                _ => Box::new(net),
            }
        }
    };
    let mut name = if cost_kind == C2gCost::Network {
        "c2g".to_string()
    } else {
        format!("c2g_{}", cost_kind.name())
    };
    if searches {
        name.push_str("+search");
    }
    if chained {
        name.push_str("+fallback");
    }
    let (outcome, elapsed_s) = fastest(options.repeat, || {
        planner.plan(&checker, &mut cost, &problem.start, &problem.goal)
    });
    let result = planner::plan_result(problem, &name, &outcome, elapsed_s);
    Ok(SolveRun { result, detail: SolveDetail::C2g { network, outcome } })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn boxes5() -> Problem {
        Problem::from_json_str(world::BOXES5_JSON).unwrap()
    }

    #[test]
    fn every_model_free_solver_solves_boxes5_under_its_name() {
        let p = boxes5();
        let cases = [
            (Solver::Rrt, "rrt"),
            (Solver::RrtStar, "rrt_star"),
            (Solver::HybridAStar, "hybrid_astar"),
            (Solver::C2g(C2gCost::Rs), "c2g_rs"),
            (Solver::C2g(C2gCost::Classical), "c2g_classical"),
        ];
        for (solver, name) in cases {
            let options = SolveOptions { iterations: Some(3000), ..SolveOptions::new(solver) };
            let run = solve(&p, &options, None).unwrap();
            assert_eq!(run.result.planner, name);
            assert!(run.result.success, "{name}: {:?}", run.result.failure);
            let length = run.result.length.unwrap();
            assert!((11.47..30.0).contains(&length), "{name}: {length}");
        }
        // The same seed and iteration budget give the same RRT* path.
        let options = SolveOptions { iterations: Some(2000), ..SolveOptions::new(Solver::RrtStar) };
        let a = solve(&p, &options, None).unwrap().result;
        let b = solve(&p, &options, None).unwrap().result;
        assert_eq!((a.length, a.waypoints), (b.length, b.waypoints));
    }

    #[test]
    fn search_options_name_the_run_and_a_network_needs_its_model() {
        let p = boxes5();
        // As driven (no shortcut pass), the RS oracle's greedy descent detours far more
        // than the search over the same controls.
        let mut driven = SolveOptions::new(Solver::C2g(C2gCost::Rs));
        driven.planner.shortcut_checks = 0;
        let greedy = solve(&p, &driven, None).unwrap();
        let options = SolveOptions { search: 3000, ..driven };
        let search = solve(&p, &options, None).unwrap();
        assert_eq!(search.result.planner, "c2g_rs+search");
        assert!(search.result.length.unwrap() < 0.8 * greedy.result.length.unwrap());
        // The default shortcut pass takes most of that detour out of the greedy path.
        let shortened = solve(&p, &SolveOptions::new(Solver::C2g(C2gCost::Rs)), None).unwrap();
        assert!(shortened.result.length.unwrap() < 0.9 * greedy.result.length.unwrap());
        let SolveDetail::C2g { network, outcome } = &search.detail else { panic!() };
        assert!(network.is_none() && outcome.as_ref().unwrap().search_expansions > 0);
        let e = solve(&p, &SolveOptions::new(Solver::C2g(C2gCost::Floored)), None).unwrap_err();
        assert!(matches!(e, EvalError::InvalidConfig { field: "model", .. }), "{e}");
        // A planner setting out of range is the planner crate's error, kept as the source.
        let mut bad = SolveOptions::new(Solver::C2g(C2gCost::Rs));
        bad.planner.curvature_levels = 0;
        let e = solve(&p, &bad, None).unwrap_err();
        let EvalError::Upstream { source, .. } = e else { panic!("{e}") };
        assert!(source.downcast_ref::<PlanError>().is_some());
    }

    #[test]
    fn repeated_runs_plan_the_same_and_keep_the_fastest_time() {
        let p = boxes5();
        // `fastest` runs the plan as often as asked and keeps the least seconds.
        let mut runs = 0;
        let (last, _) = fastest(4, || {
            runs += 1;
            runs
        });
        assert_eq!((runs, last), (4, 4));
        for solver in [Solver::C2g(C2gCost::Rs), Solver::HybridAStar] {
            let once = SolveOptions { search: 3000, ..SolveOptions::new(solver) };
            let thrice = SolveOptions { repeat: 3, ..once.clone() };
            let (a, b) = (solve(&p, &once, None).unwrap(), solve(&p, &thrice, None).unwrap());
            assert!(a.result.success, "{solver:?}");
            assert_eq!(
                (&a.result.length, &a.result.waypoints),
                (&b.result.length, &b.result.waypoints)
            );
        }
        let refused = [
            SolveOptions { repeat: 0, ..SolveOptions::new(Solver::C2g(C2gCost::Rs)) },
            SolveOptions { repeat: 1001, ..SolveOptions::new(Solver::HybridAStar) },
            SolveOptions { repeat: 2, ..SolveOptions::new(Solver::RrtStar) },
        ];
        for options in refused {
            let e = solve(&p, &options, None).unwrap_err();
            assert!(matches!(e, EvalError::InvalidConfig { field: "repeat", .. }), "{e}");
        }
    }

    #[test]
    fn seed_medians_cover_every_seed_and_only_tree_planners() {
        let p = boxes5();
        let options =
            SolveOptions { seed: 3, iterations: Some(1500), ..SolveOptions::new(Solver::Rrt) };
        let mut seen = Vec::new();
        let summary = tree_seed_summary(&p, &options, 3, |f| seen.push(f.seed)).unwrap();
        assert_eq!(seen, [3, 4, 5]);
        let text = serde_json::to_string(&summary).unwrap();
        assert!(text.contains("\"rrt\""), "{text}");
        let hybrid = SolveOptions::new(Solver::HybridAStar);
        assert!(tree_seed_summary(&p, &hybrid, 2, |_| {}).is_err());
    }

    #[test]
    fn a_folder_lists_its_problems_in_order_and_is_summarised() {
        let dir = std::env::temp_dir().join(format!("eval-solve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(problem_files(&dir).is_err());
        for name in ["b.json", "a.ron", "notes.txt"] {
            std::fs::write(dir.join(name), "").unwrap();
        }
        let files = problem_files(&dir).unwrap();
        let names: Vec<_> = files.iter().map(|f| f.file_name().unwrap().to_owned()).collect();
        assert_eq!(names, ["a.ron", "b.json"]);
        std::fs::remove_dir_all(&dir).unwrap();

        let record = |success, length, t| PlanResult {
            problem: "p".into(),
            planner: "x".into(),
            success,
            length,
            planning_time_s: t,
            iterations: 0,
            waypoints: Vec::new(),
            failure: None,
            failure_kind: None,
            gear_switches: None,
        };
        let s = FolderSummary::of(&[
            record(true, Some(2.0), 0.1),
            record(false, None, 0.3),
            record(true, Some(4.0), 0.2),
        ]);
        assert_eq!((s.solved, s.total), (2, 3));
        assert_eq!(s.length_median, Some(quantile(&[2.0, 4.0], 0.5)));
        assert_eq!(s.time_median_s, 0.2);
        assert_eq!(FolderSummary::of(&[record(false, None, 1.0)]).length_median, None);
    }
}
