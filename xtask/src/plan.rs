//! `cargo xtask plan`: solves one problem file with one planner and prints its result as one
//! JSON object (`world::PlanResult`), or, with `--seeds N`, the medians over N seeds.

use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use tree_sampler::{
    AnytimeSummary, Budget, PlanOutcome, Rrt, RrtConfig, RrtStar, RrtStarConfig, SeedFigures,
};
use world::{CollisionChecker, PlanResult, Problem};

/// Which planner `plan` runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum PlannerArg {
    /// RRT with Reeds-Shepp steering (tree-sampler), stopping at its first solution.
    Rrt,
    /// RRT* with Reeds-Shepp steering (tree-sampler), anytime until the budget.
    Rrtstar,
    /// The c2g planner (planner crate) following the `--cost` cost-to-go.
    C2g,
    /// Hybrid A* (planner crate) with the classical heuristic and its default settings;
    /// `--time-limit` and `--iterations` set its wall-clock limit and expansion budget.
    HybridAstar,
}

/// The c2g planner's cost-to-go.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum CostArg {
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

impl CostArg {
    fn needs_model(self) -> bool {
        matches!(self, CostArg::Network | CostArg::Floored | CostArg::Max)
    }

    fn as_str(self) -> &'static str {
        match self {
            CostArg::Network => "network",
            CostArg::Floored => "floored",
            CostArg::Rs => "rs",
            CostArg::Euclid => "euclid",
            CostArg::Classical => "classical",
            CostArg::Max => "max",
        }
    }
}

/// Arguments of `cargo xtask plan`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Problem file: JSON in the schema of `shared/reference/problems/README.md` (RON when
    /// the name ends in `.ron`). A folder solves each `.json`/`.ron` file in it, one after
    /// the other, prints one JSON line each and a summary on stderr (success, median and
    /// p90 planning time, median length).
    #[arg(long)]
    problem: PathBuf,
    /// Planner.
    #[arg(long, value_enum, default_value = "rrtstar")]
    planner: PlannerArg,
    /// Model folder of the c2g planner (`model.ron` + `model.safetensors`); not needed with
    /// `--cost rs` or `--cost euclid`.
    #[arg(long, value_name = "DIR")]
    model: Option<PathBuf>,
    /// Cost-to-go of the c2g planner.
    #[arg(long, value_enum, default_value = "network")]
    cost: CostArg,
    /// Wall-clock limit in seconds (default 1 s, or none when `--iterations` is given).
    #[arg(long)]
    time_limit: Option<f64>,
    /// Iteration limit; alone it makes a run reproducible bit for bit.
    #[arg(long)]
    iterations: Option<u64>,
    /// Random seed (the first seed with `--seeds`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Spacing of the printed waypoints, metres.
    #[arg(long, default_value_t = 0.05)]
    step: f64,
    /// Instead of one result, run seeds `seed..seed + N` and print the medians of
    /// iterations/s, first-solution time and length, and length at 1 s and at the limit.
    #[arg(long, value_name = "N")]
    seeds: Option<u64>,
    /// c2g planner: instead of the paper's greedy descent, a best-first search over the same
    /// controls with the cost-to-go as heuristic, popping at most N nodes (beyond the paper;
    /// 0, the default, is the greedy descent).
    #[arg(long, value_name = "N", default_value_t = 0)]
    search: usize,
    /// With `--search N`: run the search only where the greedy descent fails.
    #[arg(long, requires = "search")]
    search_fallback: bool,
    /// c2g planner with a network: threads that share each step's batch of candidates
    /// (same costs and path, sooner at W = 256). 1, the default, times a trajectory on one
    /// core, as eval does.
    #[arg(long, value_name = "N", default_value_t = 1)]
    threads: usize,
    /// c2g planner: its settings (`planner::PlannerConfig`) from a RON file, or JSON when the
    /// name ends in `.json`; fields left out keep their defaults. `--step`, and `--search`
    /// when given, override the file, in every configuration of its fallback chain.
    #[arg(long, value_name = "FILE", conflicts_with = "profile")]
    config: Option<PathBuf>,
    /// Take the c2g planner's settings from this profile's `planner` section, and Hybrid
    /// A*'s (and the classical heuristic's grid) from its `eval.hybrid_astar`, instead of
    /// the defaults: a name (`datasets/<name>.ron`) or a path.
    #[arg(long, value_name = "PROFILE")]
    profile: Option<String>,
}

/// Runs `cargo xtask plan`.
pub(crate) fn run(args: Args) -> Result<()> {
    if args.problem.is_dir() {
        return run_folder(&args);
    }
    let problem = Problem::load(&args.problem)
        .with_context(|| format!("reading problem {}", args.problem.display()))?;
    let model = load_model(&args)?;
    if let (Some(n), false) = (args.seeds, args.planner == PlannerArg::C2g) {
        return tree_seed_report(&args, &problem, n);
    }
    let settings = load_config(&args)?;
    println!("{}", solve(&args, &problem, model.as_ref(), &settings, None)?.to_json());
    Ok(())
}

/// The settings of the c2g planner and of Hybrid A*: `--config FILE`, `--profile`, or the
/// defaults.
fn load_config(args: &Args) -> Result<Settings> {
    if let Some(name) = &args.profile {
        let p = runs::Profile::load(name)?;
        let hybrid = p.eval.hybrid_astar.unwrap_or_default();
        return Ok(Settings { planner: p.planner, hybrid });
    }
    let hybrid = planner::HybridAStarConfig::default();
    let Some(path) = &args.config else {
        return Ok(Settings { planner: planner::PlannerConfig::default(), hybrid });
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading planner config {}", path.display()))?;
    let config: planner::PlannerConfig = if path.extension().is_some_and(|x| x == "json") {
        serde_json::from_str(&text).with_context(|| format!("planner config {}", path.display()))?
    } else {
        ron::from_str(&text).with_context(|| format!("planner config {}", path.display()))?
    };
    Ok(Settings { planner: config, hybrid })
}

/// The planner settings of one `plan` call.
struct Settings {
    planner: planner::PlannerConfig,
    hybrid: planner::HybridAStarConfig,
}

/// The network a c2g run with `--cost network|floored` needs, loaded once.
fn load_model(args: &Args) -> Result<Option<hof_net::Model>> {
    if args.planner != PlannerArg::C2g || !args.cost.needs_model() {
        return Ok(None);
    }
    let Some(dir) = &args.model else {
        bail!(
            "--cost {} needs --model DIR (or use --cost rs|euclid|classical)",
            args.cost.as_str()
        );
    };
    let model =
        hof_net::Model::load(dir).with_context(|| format!("loading model {}", dir.display()))?;
    Ok(Some(model))
}

/// One run of the chosen planner.
fn solve(
    args: &Args,
    problem: &Problem,
    model: Option<&hof_net::Model>,
    settings: &Settings,
    generated: Option<hof_net::C2gFunction>,
) -> Result<PlanResult> {
    match args.planner {
        PlannerArg::Rrt | PlannerArg::Rrtstar => tree_planner(args, problem),
        PlannerArg::C2g => c2g_planner(args, problem, model, settings, generated),
        PlannerArg::HybridAstar => hybrid_planner(args, problem, &settings.hybrid),
    }
}

/// Every problem file of a folder, one after the other (so each run has the machine to
/// itself): one JSON line each, then the summary on stderr.
fn run_folder(args: &Args) -> Result<()> {
    if args.seeds.is_some() {
        bail!("--seeds takes one problem file, not the folder {}", args.problem.display());
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(&args.problem)
        .with_context(|| format!("reading folder {}", args.problem.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json" || x == "ron"))
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("no .json or .ron problem files in {}", args.problem.display());
    }
    let model = load_model(args)?;
    let settings = load_config(args)?;
    let (mut times, mut lengths) = (Vec::new(), Vec::new());
    for chunk in files.chunks(FOLDER_BATCH) {
        let problems = chunk
            .iter()
            .map(|f| Problem::load(f).with_context(|| format!("reading problem {}", f.display())))
            .collect::<Result<Vec<_>>>()?;
        let mut generated = match (args.planner, model.as_ref()) {
            (PlannerArg::C2g, Some(m)) => generate_all(m, &problems),
            _ => Vec::new(),
        };
        generated.resize_with(problems.len(), || None);
        for (problem, function) in problems.iter().zip(generated) {
            let r = solve(args, problem, model.as_ref(), &settings, function)?;
            println!("{}", r.to_json());
            times.push(r.planning_time_s);
            if let (true, Some(l)) = (r.success, r.length) {
                lengths.push(l);
            }
        }
    }
    let length = if lengths.is_empty() {
        "no length (none solved)".to_string()
    } else {
        format!("length median {:.3} m (solved runs)", eval::quantile(&lengths, 0.5))
    };
    eprintln!(
        "{}: {}/{} solved; planning time median {:.3} ms, p90 {:.3} ms (all runs); {length}",
        args.problem.display(),
        lengths.len(),
        files.len(),
        1e3 * eval::quantile(&times, 0.5),
        1e3 * eval::quantile(&times, 0.9),
    );
    Ok(())
}

/// Problems of a folder read, and their networks generated, at a time: their workspaces'
/// functions come from one pass over the model's head, and at most this many are held.
const FOLDER_BATCH: usize = 32;

/// The generated functions of `problems`' workspaces, one per problem, from
/// `Model::functions` (one pass over the head for every distinct workspace of each turning
/// radius), the same bits as `Model::function` makes for each alone. Where a batch is
/// refused (another ρ or workspace size than the model's) its problems get `None`, so that
/// each goes the one-workspace way and reports its own error as a single problem would.
fn generate_all(model: &hof_net::Model, problems: &[Problem]) -> Vec<Option<hof_net::C2gFunction>> {
    let mut out: Vec<Option<hof_net::C2gFunction>> = vec![None; problems.len()];
    let mut rhos: Vec<f64> = Vec::new();
    for p in problems {
        if !rhos.iter().any(|r| r.to_bits() == p.rho.to_bits()) {
            rhos.push(p.rho);
        }
    }
    for rho in rhos {
        let mine: Vec<(usize, &Problem)> =
            problems.iter().enumerate().filter(|(_, p)| p.rho.to_bits() == rho.to_bits()).collect();
        // Distinct workspaces, and which of them each problem has.
        let mut spaces: Vec<&world::Workspace> = Vec::new();
        let mut which = Vec::with_capacity(mine.len());
        for (_, p) in &mine {
            let ws = &p.workspace;
            let k = spaces.iter().position(|s| *s == ws).unwrap_or_else(|| {
                spaces.push(ws);
                spaces.len() - 1
            });
            which.push(k);
        }
        let t = std::time::Instant::now();
        let Ok(functions) = model.functions(&spaces, rho) else {
            continue;
        };
        tracing::info!(
            workspaces = spaces.len(),
            problems = mine.len(),
            encoder_s = t.elapsed().as_secs_f64(),
            "generated the workspaces' c2g functions in one pass over the head"
        );
        for (&(i, _), &k) in mine.iter().zip(&which) {
            if let (Some(slot), Some(f)) = (out.get_mut(i), functions.get(k)) {
                *slot = Some(f.clone());
            }
        }
    }
    out
}

/// The budget of an RRT or RRT* run: `--time-limit`, else 1 s unless `--iterations` caps it.
fn tree_budget(args: &Args) -> Budget {
    Budget {
        time_limit_s: args.time_limit.or(if args.iterations.is_some() { None } else { Some(1.0) }),
        max_iterations: args.iterations,
    }
}

/// One RRT or RRT* run from tree-sampler.
fn tree_plan(
    args: &Args,
    problem: &Problem,
    checker: &CollisionChecker,
    seed: u64,
) -> Result<PlanOutcome> {
    let budget = tree_budget(args);
    let out = if args.planner == PlannerArg::Rrt {
        let cfg = RrtConfig { budget, ..RrtConfig::default() };
        Rrt::new(cfg, checker)?.plan(&problem.start, &problem.goal, seed)?
    } else {
        let cfg = RrtStarConfig { budget, ..RrtStarConfig::default() };
        RrtStar::new(cfg, checker)?.plan(&problem.start, &problem.goal, seed)?
    };
    Ok(out)
}

fn tree_name(args: &Args) -> &'static str {
    if args.planner == PlannerArg::Rrt { "rrt" } else { "rrt_star" }
}

/// `--seeds N` with RRT or RRT*: the medians over `n` seeds, printed as JSON.
fn tree_seed_report(args: &Args, problem: &Problem, n: u64) -> Result<()> {
    let name = tree_name(args);
    let budget = tree_budget(args);
    let checker = CollisionChecker::new(&problem.workspace, problem.rho)?;
    let plan = |seed: u64| tree_plan(args, problem, &checker, seed);
    let mut checkpoints = vec![1.0];
    if let Some(t) = budget.time_limit_s.filter(|&t| t != 1.0) {
        checkpoints.push(t);
    }
    let mut runs = Vec::new();
    for seed in args.seed..args.seed + n {
        let fig = SeedFigures::of(seed, &plan(seed)?, &checkpoints);
        tracing::info!(
            seed,
            iterations = fig.iterations,
            it_per_s = fig.iterations_per_s.round(),
            first_s = ?fig.first_solution_s,
            length_at = ?fig.length_at,
            "run"
        );
        runs.push(fig);
    }
    let summary = AnytimeSummary::new(name, &checkpoints, runs);
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

/// RRT or RRT* from tree-sampler: one result.
fn tree_planner(args: &Args, problem: &Problem) -> Result<PlanResult> {
    let name = tree_name(args);
    let checker = CollisionChecker::new(&problem.workspace, problem.rho)?;
    let out = tree_plan(args, problem, &checker, args.seed)?;
    if let Some(first) = out.first_solution() {
        tracing::info!(
            first_solution_time_s = first.time_s,
            first_length = first.cost,
            iterations_per_s = out.iterations_per_s().round(),
            vertices = out.vertices,
            "{name}"
        );
    }
    Ok(out.to_plan_result(&problem.name, name, args.step))
}

/// Hybrid A* (planner crate) with the classical heuristic: one result. The obstacle grid
/// and the per-goal Dijkstra count in its planning time.
fn hybrid_planner(
    args: &Args,
    problem: &Problem,
    config: &planner::HybridAStarConfig,
) -> Result<PlanResult> {
    let mut config =
        planner::HybridAStarConfig { sample_step_rho: args.step / problem.rho, ..config.clone() };
    if let Some(t) = args.time_limit {
        config.time_limit_s = t;
    }
    if let Some(n) = args.iterations {
        config.max_expansions = usize::try_from(n).unwrap_or(usize::MAX);
    }
    let mut planner = planner::HybridAStar::new(config, problem.rho)?;
    let t = std::time::Instant::now();
    let outcome = planner.plan_problem(problem);
    let elapsed_s = t.elapsed().as_secs_f64();
    let stats = planner.stats();
    tracing::info!(
        expansions = stats.expansions,
        nodes = stats.nodes,
        shots = stats.shots,
        precompute_s = stats.precompute_s,
        "hybrid-astar"
    );
    let mut result = planner::plan_result(problem, "hybrid_astar", &outcome, elapsed_s);
    result.iterations = stats.expansions as u64;
    Ok(result)
}

/// The c2g planner (planner crate) following the chosen cost-to-go (`model` for
/// `--cost network|floored|max`): one result. `generated` is the model's function for this
/// problem's workspace where it was made already (a folder's batch), else it is made here.
fn c2g_planner(
    args: &Args,
    problem: &Problem,
    model: Option<&hof_net::Model>,
    settings: &Settings,
    generated: Option<hof_net::C2gFunction>,
) -> Result<PlanResult> {
    use planner::{
        ClassicalHeuristic, CostToGo, EuclideanCost, Floored, MaxCost, NetworkCost, Planner, RsCost,
    };

    let rho = problem.rho;
    let checker = CollisionChecker::new(&problem.workspace, rho)?;
    let mut config = settings.planner.clone();
    let classical = || ClassicalHeuristic::new(&problem.workspace, rho, &settings.hybrid.heuristic);
    config.for_each_in_chain(|c| {
        c.sample_step_rho = args.step / rho;
        if args.search > 0 {
            c.search_expansions = args.search;
            c.search_first = !args.search_fallback;
        }
    });
    let (searches, chained) = (config.search_expansions > 0, config.fallback.is_some());
    let mut planner = Planner::new(config, rho)?;
    let mut cost: Box<dyn CostToGo> = match args.cost {
        CostArg::Rs => Box::new(RsCost::new(rho)?),
        CostArg::Euclid => Box::new(EuclideanCost::new()),
        CostArg::Classical => Box::new(classical()?),
        CostArg::Network | CostArg::Floored | CostArg::Max => {
            let Some(model) = model else {
                bail!(
                    "--cost {} needs --model DIR (or use --cost rs|euclid|classical)",
                    args.cost.as_str()
                );
            };
            let (t, batched) = (std::time::Instant::now(), generated.is_some());
            let mut net = match generated {
                Some(f) => NetworkCost::from_function(f, rho),
                None => NetworkCost::new(model, &problem.workspace, rho)?,
            };
            net.set_lanes(args.threads);
            tracing::info!(
                width = net.function().width(),
                generated_params = net.function().generated_params(),
                encoder_s = t.elapsed().as_secs_f64(),
                batched,
                "generated the workspace's c2g function"
            );
            match args.cost {
                CostArg::Floored => Box::new(Floored::new(net, rho)?),
                CostArg::Max => Box::new(MaxCost::new(net, classical()?)?),
                _ => Box::new(net),
            }
        }
    };
    let mut name = if args.cost == CostArg::Network {
        "c2g".to_string()
    } else {
        format!("c2g_{}", args.cost.as_str())
    };
    if searches {
        name.push_str("+search");
    }
    if chained {
        name.push_str("+fallback");
    }
    let t = std::time::Instant::now();
    let outcome = planner.plan(&checker, &mut cost, &problem.start, &problem.goal);
    let elapsed_s = t.elapsed().as_secs_f64();
    match &outcome {
        Ok(tr) => tracing::info!(
            steps = tr.steps,
            cost_evaluations = tr.cost_evaluations,
            finish = ?tr.finish,
            "{name}"
        ),
        Err(e) => tracing::info!(failure = e.kind(), "{name}: {e}"),
    }
    Ok(planner::plan_result(problem, &name, &outcome, elapsed_s))
}
