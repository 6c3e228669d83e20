//! `cargo xtask eval`: runs the paper's experiments (the eval crate) with a profile's trained
//! models and writes every problem, result and summary to `datasets/<profile>/eval/`.

use ::eval::{EvalOutput, HofModel, Lineup, NamedModel, SuiteContext, TrainedOn};
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::profile::{Profile, ProfileSource, Stream};

/// Attempts per workspace index whose generator seeds the eval suites avoid (gen redraws a
/// failed workspace with the next attempt's seed; it uses fewer than this).
const EXCLUDED_ATTEMPTS: u32 = 16;

/// Arguments of `cargo xtask eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    pub profile: String,
    /// Worker threads (default: the profile's `eval.threads`, 0 meaning every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Evaluate without the trained networks (RS, RRT, RRT* and the RS-oracle c2g planner).
    #[arg(long)]
    pub no_models: bool,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    pub root: Option<PathBuf>,
}

/// How to run one evaluation.
#[derive(Debug, Clone)]
pub struct Options {
    /// The profile's output folder: models are read from `models/`, results go to `eval/`.
    pub root: PathBuf,
    /// Worker threads, overriding the profile's when set.
    pub threads: Option<usize>,
    /// Whether to load the trained models.
    pub use_models: bool,
    /// No progress bar.
    pub quiet: bool,
}

/// Runs `cargo xtask eval`.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.unwrap_or_else(|| src.profile.output_dir());
    let opts = Options { root, threads: args.threads, use_models: !args.no_models, quiet };
    let out = evaluate_profile(&src, &opts)?;
    println!("{}", one_screen(&out, &opts.root.join("eval")));
    Ok(())
}

/// The eval folder of a profile's output folder.
#[must_use]
pub fn eval_dir(root: &Path) -> PathBuf {
    root.join("eval")
}

/// What the suites need from the profile: its workspace generator and ρ, and every
/// generator seed its training and validation workspaces may have used.
#[must_use]
pub fn suite_context(p: &Profile) -> SuiteContext {
    let n = p.dataset.num_workspaces + p.dataset.validation_workspaces;
    let excluded_seeds: BTreeSet<u64> = (0..n)
        .flat_map(|i| (0..EXCLUDED_ATTEMPTS).map(move |a| (i, a)))
        .map(|(i, a)| p.seed_for(Stream::Workspace, i, a))
        .collect();
    SuiteContext { generator: p.workspaces.clone(), rho: p.rho, excluded_seeds }
}

/// Loads every model folder under `models_dir` (one with a `model.ron`), adaptive ones
/// first, each with the loaded model itself (for its card). A folder's name says what it
/// was trained on: `uniform…` is the uniform dataset, anything else the adaptive one; the
/// lower-bound head is read from the model itself.
pub fn load_models(models_dir: &Path) -> Result<Vec<(NamedModel, Arc<HofModel>)>> {
    let mut out = Vec::new();
    if !models_dir.is_dir() {
        return Ok(out);
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(models_dir)
        .with_context(|| format!("listing {}", models_dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(hof_net::SIDECAR_FILE).is_file())
        .collect();
    dirs.sort();
    for dir in dirs {
        let label = dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let model = Arc::new(
            HofModel::load(&dir).with_context(|| format!("loading model {}", dir.display()))?,
        );
        let trained_on =
            if label.starts_with("uniform") { TrainedOn::Uniform } else { TrainedOn::Adaptive };
        // The lower-bound *variant* is the extra model trained beside the profile's own
        // head; a profile whose own head is the lower-bound one has none.
        let named = NamedModel {
            lower_bound_head: model.lower_bound_head() && label.ends_with("lower-bound"),
            label,
            trained_on,
            model: model.clone(),
        };
        out.push((named, model));
    }
    out.sort_by_key(|(m, _)| {
        (m.trained_on != TrainedOn::Adaptive, m.lower_bound_head, m.label.clone())
    });
    Ok(out)
}

/// The c2g planner settings of a profile.
#[must_use]
pub fn planner_config(_p: &Profile) -> planner::PlannerConfig {
    planner::PlannerConfig::default()
}

/// Builds the suites, runs the lineup with a progress bar, and writes `eval/` under
/// `opts.root`.
pub fn evaluate_profile(src: &ProfileSource, opts: &Options) -> Result<EvalOutput> {
    let p = &src.profile;
    let mut cfg = p.eval.clone();
    if let Some(t) = opts.threads {
        if t == 0 {
            bail!("--threads 0: need at least one thread");
        }
        cfg.threads = t;
    }
    let suites = ::eval::build_suites(&cfg, &suite_context(p)).context("building the suites")?;
    let models: Vec<NamedModel> = if opts.use_models {
        load_models(&opts.root.join("models"))?.into_iter().map(|(m, _)| m).collect()
    } else {
        Vec::new()
    };
    if opts.use_models && models.is_empty() {
        tracing::warn!(
            "no trained models under {}: evaluating the model-free planners only",
            opts.root.join("models").display()
        );
    }
    let lineup = Lineup { models, planner: planner_config(p) };
    let bar = if opts.quiet { ProgressBar::hidden() } else { ProgressBar::new(0) };
    bar.set_style(
        ProgressStyle::with_template(
            "eval {elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let (out, full) = ::eval::evaluate(&p.name, p.rho, suites, &lineup, &cfg, &progress)?;
    bar.finish_and_clear();
    let dir = eval_dir(&opts.root);
    ::eval::write_eval(&out, &full, &dir).with_context(|| format!("writing {}", dir.display()))?;
    Ok(out)
}

/// A short table of the main c2g planner and the baselines per suite.
#[must_use]
pub fn one_screen(out: &EvalOutput, dir: &Path) -> String {
    let mut s = format!(
        "eval {}: {} runs in {:.1} s on {} threads -> {}\n",
        out.profile,
        out.records.len(),
        out.wall_s,
        out.threads,
        dir.display()
    );
    s.push_str(&format!(
        "  {:<16} {:<24} {:>8} {:>10} {:>11}\n",
        "suite", "planner", "success", "length/ref", "time median"
    ));
    for sm in &out.summaries {
        for p in &sm.planners {
            s.push_str(&format!(
                "  {:<16} {:<24} {:>7.1}% {:>10} {:>11}\n",
                sm.kind.as_str(),
                p.planner,
                100.0 * p.success_rate,
                p.length_ratio.map_or_else(|| "-".into(), |r| format!("{r:.3}")),
                ::eval::seconds(p.time_median_s),
            ));
        }
    }
    s
}
