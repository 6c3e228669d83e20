//! The training stage of a run: trains a profile's model on one of its datasets, writes
//! the held-out errors next to it (`evaluation.ron`), and reads training reports back for
//! the run's report.

use dataset_io::{Dataset, DatasetKind};
use hof_net::{
    EvalReport, FirstWorkspaces, HeadKind, Loss, Model, Progress, Provenance, SampleSource,
    TrainOptions, TrainReport, Truth,
};
use std::path::{Path, PathBuf};

use crate::error::{Result, ResultExt, RunError};
use crate::layout::{EVALUATION_FILE, Layout};
use crate::profile::{Profile, ProfileSource, derive_seed};

/// The random stream of training (initialisation, batches, validation subsets), derived
/// from the profile's master seed.
const TRAIN_STREAM: u64 = 0x0074_7261_696e;

/// The held-out errors of one model, as `evaluation.ron` stores them: one entry per
/// (dataset or free space, truth), labelled `adaptive/dataset`, `uniform/exact-rs`,
/// `free-space/random`, `free-space/near`.
pub type HeldOutErrors = Vec<(String, EvalReport)>;

/// One training run of a profile.
#[derive(Clone, Debug)]
pub struct TrainRun {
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
    /// The model folder (default [`Layout::model`]).
    pub out: Option<PathBuf>,
    /// Train on the first this many training workspaces only (a learning curve over the
    /// data); `None` trains on all of them.
    pub workspaces: Option<usize>,
}

impl TrainRun {
    /// The model folder of this run.
    #[must_use]
    pub fn model_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| Layout::new(&self.root).model(self.dataset, self.head))
    }
}

/// What the stage reports before it starts, for a progress line.
#[derive(Clone, Debug)]
pub struct TrainPlan {
    /// The dataset trained on.
    pub dataset: DatasetKind,
    /// The architecture after the head override.
    pub model: hof_net::ModelConfig,
    /// The training settings after the steps override.
    pub train: hof_net::TrainConfig,
    /// The training dataset's folder.
    pub data_dir: PathBuf,
    /// The model folder.
    pub model_dir: PathBuf,
}

impl std::fmt::Display for TrainPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (m, t) = (&self.model, &self.train);
        write!(
            f,
            "{} dataset {} → {}; W = {}, latent {}, {} generated weights, head {:.1} M; {} steps of {} × {} \
             pairs on {} threads, {:?} loss, peak lr {:e}",
            self.dataset.as_str(),
            self.data_dir.display(),
            self.model_dir.display(),
            m.width,
            m.latent(),
            m.generated_params(),
            (m.latent() * m.generated_params()) as f64 / 1e6,
            t.steps,
            t.workspaces_per_step,
            t.pairs_per_workspace,
            rayon::current_num_threads(),
            t.loss,
            t.peak_lr(m.head),
        )
    }
}

fn open_dataset(dir: &Path, profile: &str) -> Result<Dataset> {
    Dataset::open(dir).ctx(|| {
        format!("opening {}: generate it with `cargo xtask gen --profile {profile}`", dir.display())
    })
}

/// The settings a run will train with (the profile's, with the run's overrides).
///
/// # Errors
/// [`RunError::InvalidOption`] for zero steps or zero workspaces.
pub fn train_plan(p: &Profile, run: &TrainRun) -> Result<TrainPlan> {
    let mut model = p.model.clone();
    if let Some(h) = run.head {
        model.head = h;
    }
    let mut train = p.train.clone();
    if let Some(s) = run.steps {
        if s == 0 {
            return Err(RunError::InvalidOption {
                option: "--steps",
                value: "0".into(),
                reason: "train at least one step",
            });
        }
        train.steps = s;
    }
    if run.workspaces == Some(0) {
        return Err(RunError::InvalidOption {
            option: "--workspaces",
            value: "0".into(),
            reason: "train on at least one workspace",
        });
    }
    let data_dir = Layout::new(&run.root).dataset(dataset_io::Split::Train, run.dataset);
    Ok(TrainPlan { dataset: run.dataset, model, train, data_dir, model_dir: run.model_dir() })
}

/// Trains the profile's model on one dataset and returns the report and a printable
/// summary (training figures plus the held-out table of both datasets); `on_step` sees every
/// logged step. Runs on the current rayon pool.
///
/// # Errors
/// A missing dataset (with the command that makes it), and hof-net's errors.
pub fn train_profile(
    src: &ProfileSource,
    run: &TrainRun,
    on_step: &mut dyn FnMut(&Progress),
) -> Result<(TrainReport, String)> {
    let p = &src.profile;
    let plan = train_plan(p, run)?;
    let layout = Layout::new(&run.root);
    let train_ds = open_dataset(&plan.data_dir, &p.name)?;
    let val_ds =
        layout.validation(run.dataset).as_deref().map(|d| open_dataset(d, &p.name)).transpose()?;
    let dir = &plan.model_dir;
    // The dataset is named relative to the project root where it lies inside it, so that
    // a model card does not carry the absolute path of one clone.
    let root = crate::profile::project_root();
    let named = plan.data_dir.strip_prefix(&root).unwrap_or(&plan.data_dir);
    let prov = Provenance {
        bounds: Some(p.workspaces.bounds),
        rho: Some(p.rho),
        dataset: Some(
            format!(
                "{} (profile {}, sha256 {})",
                named.display(),
                p.name,
                train_ds.manifest().header.profile_sha256
            ) + &run.workspaces.map(|n| format!(", first {n} workspaces")).unwrap_or_default(),
        ),
        dataset_kind: Some(run.dataset),
    };
    let seed = derive_seed(p.seed, TRAIN_STREAM, 0);
    let topts = TrainOptions { seed, resume: run.resume, provenance: prov, stop_after: None };
    let val_src: Option<&dyn SampleSource> = val_ds.as_ref().map(|d| d as &dyn SampleSource);
    let first = run.workspaces.map(|count| FirstWorkspaces::new(&train_ds, count));
    let train_src: &dyn SampleSource = match &first {
        Some(f) => f,
        None => &train_ds,
    };
    let report = hof_net::train(&plan.model, &plan.train, train_src, val_src, dir, &topts, on_step)
        .ctx(|| format!("training into {}", dir.display()))?;
    let model = Model::load(dir)?;
    let mut text = training_summary(&report, &plan.model.head, plan.train.loss);
    text.push_str(&evaluation_table(p, &run.root, &model, dir)?);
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
///
/// # Errors
/// The datasets' and hof-net's errors; the write's.
pub fn evaluation_table(p: &Profile, root: &Path, model: &Model, dir: &Path) -> Result<String> {
    let layout = Layout::new(root);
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
    let mut saved: HeldOutErrors = Vec::new();
    let mut detour_tables = String::new();
    let free = p.workspaces.is_obstacle_free();
    for kind in [DatasetKind::Adaptive, DatasetKind::Uniform] {
        let Some(vd) = layout.validation(kind) else { continue };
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
    write_held_out(dir, &saved)?;
    Ok(text)
}

/// Writes `evaluation.ron` into a model folder.
///
/// # Errors
/// [`RunError::Serialise`] or [`RunError::Io`].
pub fn write_held_out(model_dir: &Path, errors: &HeldOutErrors) -> Result<()> {
    let out = model_dir.join(EVALUATION_FILE);
    let text = ron::ser::to_string_pretty(errors, ron::ser::PrettyConfig::default()).map_err(
        |source| RunError::Serialise { what: out.display().to_string(), source: Box::new(source) },
    )?;
    std::fs::write(&out, text).map_err(|e| RunError::io(&out, e))
}

/// Reads a model folder's `evaluation.ron`, if it exists and parses.
#[must_use]
pub fn read_held_out(model_dir: &Path) -> Option<HeldOutErrors> {
    let text = std::fs::read_to_string(model_dir.join(EVALUATION_FILE)).ok()?;
    ron::from_str(&text).ok()
}

/// A model folder's training report (`report.ron`) as the run report's table row, if it
/// exists and parses.
#[must_use]
pub fn training_row(label: &str, model_dir: &Path) -> Option<eval::TrainingRow> {
    let text = std::fs::read_to_string(model_dir.join(hof_net::REPORT_FILE)).ok()?;
    let r: TrainReport = ron::from_str(&text).ok()?;
    Some(eval::TrainingRow {
        model: label.to_owned(),
        steps: r.steps,
        stop: format!("{:?}", r.stop),
        seconds: r.seconds,
        seconds_per_step: r.seconds_per_step,
        val_loss: (r.first_val, r.best_val),
        median_rel: r
            .validation
            .as_ref()
            .map(|v| (v.all.median_rel, v.hard.median_rel, v.near.median_rel)),
        p90_rel: r.validation.as_ref().map(|v| v.all.p90_rel),
        detour: r.validation.as_ref().and_then(|v| v.detour.clone()),
    })
}
