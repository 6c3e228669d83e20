//! `cargo xtask plan`: solves one problem file with one planner and prints its result as one
//! JSON object (`world::PlanResult`), or, with `--seeds N`, the medians over N seeds.

use anyhow::{Context, Result, bail};
use eval::{C2gCost, SolveDetail, SolveOptions, SolveRun, Solver};
use std::path::PathBuf;
use world::Problem;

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
    cost: C2gCost,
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
    /// c2g and Hybrid A*: plan each problem N times with one planner and report the fastest
    /// run (the plans are the same), so that times are the warm planner's; 1 to 1,000.
    /// RRT and RRT* take `--seeds` instead.
    #[arg(long, value_name = "N", default_value_t = 1)]
    repeat: usize,
    /// The planner's settings from a RON file, or JSON when the name ends in `.json`;
    /// fields left out keep their defaults. For the c2g planner a `planner::PlannerConfig`
    /// (`--step`, and `--search` when given, override the file, in every configuration of
    /// its fallback chain); for `hybrid-astar` a `planner::HybridAStarConfig`, its
    /// classical heuristic's settings included.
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
    let options = options(&args)?;
    if let (Some(n), Solver::Rrt | Solver::RrtStar) = (args.seeds, options.solver) {
        let summary = eval::tree_seed_summary(&problem, &options, n, |fig| {
            tracing::info!(
                seed = fig.seed,
                iterations = fig.iterations,
                it_per_s = fig.iterations_per_s.round(),
                first_s = ?fig.first_solution_s,
                length_at = ?fig.length_at,
                "run"
            );
        })?;
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    println!("{}", solve(&problem, &options, model.as_ref(), None)?.to_json());
    Ok(())
}

/// The library's options for these arguments, with the settings of the c2g planner and of
/// Hybrid A* from `--config FILE`, `--profile`, or the defaults.
fn options(args: &Args) -> Result<SolveOptions> {
    let solver = match args.planner {
        PlannerArg::Rrt => Solver::Rrt,
        PlannerArg::Rrtstar => Solver::RrtStar,
        PlannerArg::HybridAstar => Solver::HybridAStar,
        PlannerArg::C2g => Solver::C2g(args.cost),
    };
    let mut options = SolveOptions {
        time_limit_s: args.time_limit,
        iterations: args.iterations,
        seed: args.seed,
        step: args.step,
        search: args.search,
        search_fallback: args.search_fallback,
        lanes: args.threads,
        repeat: args.repeat,
        ..SolveOptions::new(solver)
    };
    if let Some(name) = &args.profile {
        let p = runs::Profile::load(name)?;
        options.hybrid = p.eval.hybrid_astar.unwrap_or_default();
        options.planner = p.planner;
    } else if let Some(path) = &args.config {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading planner config {}", path.display()))?;
        let what = || format!("planner config {}", path.display());
        let json = path.extension().is_some_and(|x| x == "json");
        if options.solver == Solver::HybridAStar {
            options.hybrid = parse(&text, json).with_context(what)?;
        } else {
            options.planner = parse(&text, json).with_context(what)?;
        }
    }
    Ok(options)
}

/// A settings file's text, as JSON or as RON.
fn parse<T: serde::de::DeserializeOwned>(text: &str, json: bool) -> Result<T> {
    Ok(if json { serde_json::from_str(text)? } else { ron::from_str(text)? })
}

/// The network a c2g run with `--cost network|floored|max` needs, loaded once.
fn load_model(args: &Args) -> Result<Option<hof_net::Model>> {
    if args.planner != PlannerArg::C2g || !args.cost.needs_model() {
        return Ok(None);
    }
    let Some(dir) = &args.model else {
        bail!("--cost {} needs --model DIR (or use --cost rs|euclid|classical)", args.cost.name());
    };
    let model =
        hof_net::Model::load(dir).with_context(|| format!("loading model {}", dir.display()))?;
    Ok(Some(model))
}

/// One run of the chosen planner (`eval::solve`), its figures logged.
fn solve(
    problem: &Problem,
    options: &SolveOptions,
    model: Option<&hof_net::Model>,
    generated: Option<hof_net::C2gFunction>,
) -> Result<world::PlanResult> {
    let batched = generated.is_some();
    let SolveRun { result, detail } = eval::solve_generated(problem, options, model, generated)?;
    let name = result.planner.as_str();
    match &detail {
        SolveDetail::Tree(out) => {
            if let Some(first) = out.first_solution() {
                tracing::info!(
                    first_solution_time_s = first.time_s,
                    first_length = first.cost,
                    iterations_per_s = out.iterations_per_s().round(),
                    vertices = out.vertices,
                    "{name}"
                );
            }
        }
        SolveDetail::HybridAStar { stats, .. } => tracing::info!(
            expansions = stats.expansions,
            nodes = stats.nodes,
            shots = stats.shots,
            precompute_s = stats.precompute_s,
            "hybrid-astar"
        ),
        SolveDetail::C2g { network, outcome } => {
            if let Some(n) = network {
                tracing::info!(
                    width = n.width,
                    generated_params = n.generated_params,
                    encoder_s = n.encoder_s,
                    batched,
                    "generated the workspace's c2g function"
                );
            }
            match outcome {
                Ok(tr) => tracing::info!(
                    steps = tr.steps,
                    cost_evaluations = tr.cost_evaluations,
                    finish = ?tr.finish,
                    "{name}"
                ),
                Err(e) => tracing::info!(failure = e.kind(), "{name}: {e}"),
            }
        }
        _ => {}
    }
    Ok(result)
}

/// Problems of a folder read, and their networks generated, at a time: their workspaces'
/// functions come from one pass over the model's head, and at most this many are held.
const FOLDER_BATCH: usize = 32;

/// Every problem file of a folder, one after the other (so each run has the machine to
/// itself): one JSON line each, then the summary on stderr.
fn run_folder(args: &Args) -> Result<()> {
    if args.seeds.is_some() {
        bail!("--seeds takes one problem file, not the folder {}", args.problem.display());
    }
    let files = eval::problem_files(&args.problem)?;
    let model = load_model(args)?;
    let options = options(args)?;
    let mut results = Vec::new();
    for chunk in files.chunks(FOLDER_BATCH) {
        let problems = chunk
            .iter()
            .map(|f| Problem::load(f).with_context(|| format!("reading problem {}", f.display())))
            .collect::<Result<Vec<_>>>()?;
        let mut generated = match (options.solver, model.as_ref()) {
            (eval::Solver::C2g(cost), Some(m)) if cost.needs_model() => {
                let (functions, passes) = eval::batch_functions(m, &problems);
                for p in passes {
                    tracing::info!(
                        workspaces = p.workspaces,
                        problems = p.problems,
                        encoder_s = p.seconds,
                        "generated the workspaces' c2g functions in one pass over the head"
                    );
                }
                functions
            }
            _ => Vec::new(),
        };
        generated.resize_with(problems.len(), || None);
        for (problem, function) in problems.iter().zip(generated) {
            let r = solve(problem, &options, model.as_ref(), function)?;
            println!("{}", r.to_json());
            results.push(r);
        }
    }
    let s = eval::FolderSummary::of(&results);
    let length = match s.length_median {
        None => "no length (none solved)".to_string(),
        Some(l) => format!("length median {l:.3} m (solved runs)"),
    };
    eprintln!(
        "{}: {}/{} solved; planning time median {:.3} ms, p90 {:.3} ms (all runs); {length}",
        args.problem.display(),
        s.solved,
        s.total,
        1e3 * s.time_median_s,
        1e3 * s.time_p90_s,
    );
    Ok(())
}
