//! `cargo xtask train`: trains a profile's hof-net model on its adaptive or uniform
//! dataset, shows loss and throughput, and prints the validation errors of the saved model
//! on the held-out workspaces of both datasets.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use dataset_io::{Dataset, DatasetKind};
use hof_net::{
    EvalReport, HeadKind, Loss, Model, Progress, Provenance, SampleSource, TrainOptions,
    TrainReport, Truth,
};
use indicatif::{ProgressBar, ProgressStyle};

use crate::profile::{Profile, ProfileSource, derive_seed};

/// The random stream of training (initialisation, batches, validation subsets), derived
/// from the profile's master seed.
const TRAIN_STREAM: u64 = 0x0074_7261_696e;

/// Which dataset to train on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DatasetArg {
    /// The adaptive-sampling dataset (the paper's).
    Adaptive,
    /// The uniform-sampling baseline.
    Uniform,
}

impl DatasetArg {
    fn kind(self) -> DatasetKind {
        match self {
            DatasetArg::Adaptive => DatasetKind::Adaptive,
            DatasetArg::Uniform => DatasetKind::Uniform,
        }
    }
}

/// Which output head, overriding the profile's `model.head`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeadArg {
    /// The paper's: the output is the cost.
    Plain,
    /// `cost = RS · (1 + softplus(output))`.
    LowerBound,
}

/// Arguments of `cargo xtask train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    pub profile: String,
    /// The dataset to train on.
    #[arg(long, value_enum, default_value = "adaptive")]
    pub dataset: DatasetArg,
    /// Continue from the model folder's checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// Override the profile's head; a lower-bound model goes to `models/<dataset>-lower-bound/`.
    #[arg(long, value_enum)]
    pub head: Option<HeadArg>,
    /// Override `train.steps`.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    pub root: Option<PathBuf>,
    /// The model folder (default `<root>/models/<dataset>[-lower-bound]/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip training: only evaluate the model folder on the held-out workspaces.
    #[arg(long)]
    pub eval_only: bool,
}

/// Runs `cargo xtask train`.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.clone().unwrap_or_else(|| src.profile.output_dir());
    let head = args.head.map(|h| match h {
        HeadArg::Plain => HeadKind::Plain,
        HeadArg::LowerBound => HeadKind::LowerBound,
    });
    let opts = Options {
        root,
        dataset: args.dataset.kind(),
        head,
        steps: args.steps,
        resume: args.resume,
        out: args.out.clone(),
        quiet,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads.unwrap_or(0)).build()?;
    let summary = pool.install(|| -> Result<String> {
        if args.eval_only {
            let dir = model_dir(&opts);
            let model = Model::load(&dir)?;
            Ok(evaluation_table(&src.profile, &opts.root, &model, &dir)?)
        } else {
            Ok(train_profile(&src, &opts)?.1)
        }
    })?;
    println!("{summary}");
    Ok(())
}

/// One training run of a profile.
#[derive(Clone, Debug)]
pub struct Options {
    /// The profile's output folder (`datasets/<name>/`).
    pub root: PathBuf,
    /// The dataset to train on.
    pub dataset: DatasetKind,
    /// Overrides the profile's head.
    pub head: Option<HeadKind>,
    /// Overrides `train.steps`.
    pub steps: Option<u64>,
    /// Continue from the checkpoint.
    pub resume: bool,
    /// The model folder (default `<root>/models/<dataset>[-lower-bound]/`).
    pub out: Option<PathBuf>,
    /// No progress bar or tables on stderr.
    pub quiet: bool,
}

/// The model folder of a run: `<root>/models/<dataset>/`, with `-lower-bound` appended for
/// that head.
#[must_use]
pub fn model_dir(opts: &Options) -> PathBuf {
    if let Some(out) = &opts.out {
        return out.clone();
    }
    let suffix = if opts.head == Some(HeadKind::LowerBound) { "-lower-bound" } else { "" };
    opts.root.join("models").join(format!("{}{suffix}", opts.dataset.as_str()))
}

fn open_dataset(dir: &Path, profile: &str) -> Result<Dataset> {
    Dataset::open(dir).with_context(|| {
        format!("opening {}: generate it with `cargo xtask gen --profile {profile}`", dir.display())
    })
}

/// The held-out split of a dataset kind, if it was generated.
fn validation(root: &Path, kind: DatasetKind) -> Option<PathBuf> {
    let d = root.join("validation").join(kind.as_str());
    d.join(dataset_io::MANIFEST_FILE).is_file().then_some(d)
}

/// Trains the profile's model on one dataset and returns the report and a printable
/// summary (training figures plus the validation table of both datasets).
pub fn train_profile(src: &ProfileSource, opts: &Options) -> Result<(TrainReport, String)> {
    let p = &src.profile;
    let mut model_cfg = p.model.clone();
    if let Some(h) = opts.head {
        model_cfg.head = h;
    }
    let mut tc = p.train.clone();
    if let Some(s) = opts.steps {
        if s == 0 {
            bail!("--steps 0: train at least one step");
        }
        tc.steps = s;
    }
    let data_dir = opts.root.join(opts.dataset.as_str());
    let train_ds = open_dataset(&data_dir, &p.name)?;
    let val_dir = validation(&opts.root, opts.dataset);
    let val_ds = val_dir.as_deref().map(|d| open_dataset(d, &p.name)).transpose()?;
    let dir = model_dir(opts);
    let prov = Provenance {
        bounds: Some(p.workspaces.bounds),
        rho: Some(p.rho),
        dataset: Some(format!(
            "{} (profile {}, sha256 {})",
            data_dir.display(),
            p.name,
            train_ds.manifest().header.profile_sha256
        )),
    };
    let seed = derive_seed(p.seed, TRAIN_STREAM, 0);
    let topts = TrainOptions { seed, resume: opts.resume, provenance: prov, stop_after: None };
    if !opts.quiet {
        eprintln!(
            "train: profile {} ({}), {} dataset {} → {}; W = {}, latent {}, {} generated \
             weights, head {:.1} M; {} steps of {} × {} pairs on {} threads, {:?} loss, \
             peak lr {:e}",
            p.name,
            src.origin,
            opts.dataset.as_str(),
            data_dir.display(),
            dir.display(),
            model_cfg.width,
            model_cfg.latent(),
            model_cfg.generated_params(),
            (model_cfg.latent() * model_cfg.generated_params()) as f64 / 1e6,
            tc.steps,
            tc.workspaces_per_step,
            tc.pairs_per_workspace,
            rayon::current_num_threads(),
            tc.loss,
            tc.peak_lr(model_cfg.head),
        );
    }
    let bar = if opts.quiet { ProgressBar::hidden() } else { ProgressBar::new(tc.steps) };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .map_err(|e| anyhow::anyhow!("progress template: {e}"))?
            .progress_chars("=> "),
    );
    let mut on_step = |pr: &Progress| {
        bar.set_position(pr.step);
        let val = pr.val.map_or(String::from("-"), |v| format!("{v:.3e}"));
        bar.set_message(format!(
            "loss {:.3e} val {val} lr {:.1e} | {:.0} pairs/s {:.3} s/step",
            pr.loss, pr.lr, pr.pairs_per_second, pr.seconds_per_step
        ));
    };
    let val_src: Option<&dyn SampleSource> = val_ds.as_ref().map(|d| d as &dyn SampleSource);
    let report = hof_net::train(&model_cfg, &tc, &train_ds, val_src, &dir, &topts, &mut on_step)
        .with_context(|| format!("training into {}", dir.display()))?;
    bar.finish_and_clear();
    let model = Model::load(&dir)?;
    let mut text = training_summary(&report, &model_cfg.head, tc.loss);
    text.push_str(&evaluation_table(p, &opts.root, &model, &dir)?);
    Ok((report, text))
}

fn training_summary(r: &TrainReport, head: &HeadKind, loss: Loss) -> String {
    let factor = match (r.first_val, r.best_val) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.1}×", a / b),
        _ => "-".into(),
    };
    format!(
        "trained {:?} head: steps {}..{} ({:?}), {:.1} s; {:.4} s/step wall, {:.4} CPU-s/step, \
         {:.0} pairs/s on {} threads\nvalidation loss ({loss:?}) {:.4e} → {:.4e} (best at \
         step {}, {factor} lower); {} training and {} validation workspaces\n",
        head,
        r.start_step,
        r.steps,
        r.stop,
        r.seconds,
        r.seconds_per_step,
        r.cpu_seconds_per_step,
        r.pairs_per_second,
        r.threads,
        r.first_val.unwrap_or(f64::NAN),
        r.best_val.unwrap_or(f64::NAN),
        r.best_step,
        r.train_workspaces,
        r.val_workspaces,
    )
}

fn row(name: &str, r: &EvalReport) -> String {
    let s = |e: &hof_net::ErrorStats| {
        format!(
            "{:>7} {:>9.4} {:>7.2}% {:>7.2}%",
            e.pairs,
            e.mse,
            100.0 * e.median_rel,
            100.0 * e.p90_rel
        )
    };
    format!("{name:<34} | {} | {} | {}\n", s(&r.all), s(&r.hard), s(&r.near))
}

/// The detour-capture table of one evaluation: per cost/RS bin, the median relative error
/// of RS and of the model, and the share of pairs where the model is closer.
fn detour_table(name: &str, d: &hof_net::DetourCapture) -> String {
    let mut t = format!(
        "detour capture, {name}: model/RS error ratio on cost/RS ≥ {} pairs = {:.3}\n\
         {:<12} | {:>7} | {:>9} | {:>9} | {:>13}\n",
        hof_net::DETOUR_RATIO,
        d.ratio,
        "cost / RS",
        "pairs",
        "RS error",
        "model",
        "model closer"
    );
    let label = |b: &hof_net::DetourBin| match (b.lo.is_finite(), b.hi.is_finite()) {
        (false, _) => format!("< {}", b.hi),
        (_, false) => format!("≥ {}", b.lo),
        _ => format!("{}–{}", b.lo, b.hi),
    };
    for b in d.bins.iter().chain(std::iter::once(&d.detour)) {
        let name = if std::ptr::eq(b, &d.detour) { format!("≥ {} all", b.lo) } else { label(b) };
        t.push_str(&format!(
            "{name:<12} | {:>7} | {:>8.2}% | {:>8.2}% | {:>12.1}%\n",
            b.pairs,
            100.0 * b.rs_median_rel,
            100.0 * b.model_median_rel,
            100.0 * b.model_closer
        ));
    }
    t
}

/// Evaluates `model` on the held-out workspaces of both datasets (and, when they are
/// obstacle-free, against the exact Reeds-Shepp length), writes `evaluation.ron` next to
/// the model and returns the table.
pub fn evaluation_table(p: &Profile, root: &Path, model: &Model, dir: &Path) -> Result<String> {
    let pairs = p.train.val_pairs_per_workspace;
    let seed = derive_seed(p.seed, TRAIN_STREAM, 1);
    let mut text = format!(
        "errors of {} on held-out workspaces (m², relative):\n{:<34} | {:^34} | {:^34} | {:^34}\n",
        dir.display(),
        "validation pairs of",
        "all: pairs mse median p90",
        format!("cost/euclid > {}", hof_net::HARD_RATIO),
        format!("closer than {}ρ", hof_net::NEAR_RHO),
    );
    let mut saved: Vec<(String, EvalReport)> = Vec::new();
    let mut detour_tables = String::new();
    let free = p.workspaces.count == [0, 0];
    for kind in [DatasetKind::Adaptive, DatasetKind::Uniform] {
        let Some(vd) = validation(root, kind) else { continue };
        let ds = open_dataset(&vd, &p.name)?;
        let r = hof_net::evaluate(model, &ds, pairs, seed, Truth::Dataset)?;
        text.push_str(&row(&format!("{} (dataset costs)", kind.as_str()), &r));
        let detour = r.detour.as_ref().map(|d| detour_table(kind.as_str(), d));
        saved.push((format!("{}/dataset", kind.as_str()), r));
        if free {
            let r = hof_net::evaluate(model, &ds, pairs, seed, Truth::ReedsShepp)?;
            text.push_str(&row(&format!("{} (exact RS)", kind.as_str()), &r));
            saved.push((format!("{}/exact-rs", kind.as_str()), r));
        }
        if !free && let Some(d) = detour {
            detour_tables.push_str(&d);
        }
    }
    text.push_str(&detour_tables);
    if saved.is_empty() {
        text.push_str(
            "(no validation split generated: see report.ron for the held-out fraction)\n",
        );
    }
    if free {
        let ws = world::Workspace::open("free-space", p.workspaces.bounds);
        let f = hof_net::evaluate_free_space(model, &ws, p.rho, 4000, seed)?;
        text.push_str(&format!(
            "free space, random pairs vs exact RS: median {:.2}%, p90 {:.2}% ({} pairs); closer than \
             {}ρ: median {:.2}%, p90 {:.2}% ({} pairs)\n",
            100.0 * f.all.median_rel,
            100.0 * f.all.p90_rel,
            f.all.pairs,
            hof_net::NEAR_RHO,
            100.0 * f.near.median_rel,
            100.0 * f.near.p90_rel,
            f.near.pairs,
        ));
        let as_eval = |e| EvalReport { all: e, ..EvalReport::default() };
        saved.push(("free-space/random".into(), as_eval(f.all)));
        saved.push(("free-space/near".into(), as_eval(f.near)));
    }
    let out = dir.join("evaluation.ron");
    let ron_text = ron::ser::to_string_pretty(&saved, ron::ser::PrettyConfig::default())?;
    std::fs::write(&out, ron_text).with_context(|| format!("writing {}", out.display()))?;
    Ok(text)
}
