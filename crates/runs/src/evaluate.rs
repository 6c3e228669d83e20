//! The evaluation and report stages of a run: the suites of a profile, its trained models,
//! the eval crate's runs into `<root>/eval/`, and the report into `<root>/report/`.

use eval::{
    EvalOutput, FigureInputs, HofModel, Lineup, NamedModel, ReportContext, StageTiming,
    SuiteContext, TrainedOn,
};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Result, ResultExt, RunError};
use crate::layout::Layout;
use crate::profile::{Profile, ProfileSource, Stream};
use crate::rows::read_histogram;
use crate::train::training_row;

/// Attempts per workspace index whose generator seeds the eval suites avoid (gen redraws a
/// failed workspace with the next attempt's seed; it uses fewer than this).
const EXCLUDED_ATTEMPTS: u32 = 16;

/// How to run one evaluation.
#[derive(Debug, Clone)]
pub struct EvalRun {
    /// The profile's output folder: models are read from `models/`, results go to `eval/`.
    pub root: PathBuf,
    /// Worker threads, overriding the profile's `eval.threads` when set (at least 1).
    pub threads: Option<usize>,
    /// Whether to load the trained models.
    pub use_models: bool,
}

/// What the suites need from the profile: its workspace generator (or `eval.cluttered_from`)
/// and ρ, and every generator seed its training and validation workspaces may have used.
#[must_use]
pub fn suite_context(p: &Profile) -> SuiteContext {
    let n = p.dataset.num_workspaces + p.dataset.validation_workspaces;
    let excluded_seeds: BTreeSet<u64> = (0..n)
        .flat_map(|i| (0..EXCLUDED_ATTEMPTS).map(move |a| (i, a)))
        .map(|(i, a)| p.seed_for(Stream::Workspace, i, a))
        .collect();
    // `cluttered_from` differs from `workspaces` only in obstacle settings (the profile's
    // validation checks that), so the other suites see the same bounds and robot either way.
    let generator = match &p.eval.cluttered_from {
        Some(g) => world::GeneratorConfig { site: p.workspaces.site.clone(), ..g.clone() },
        None => p.workspaces.clone(),
    };
    SuiteContext { generator, rho: p.rho, excluded_seeds }
}

/// Loads every model folder under `models_dir` (one with a `model.ron`), adaptive ones
/// first, each with the loaded model itself (for its card). What it was trained on is the
/// card's `dataset_kind`; only a card written before that field existed falls back on the
/// folder's name (`uniform…` uniform, anything else adaptive). The lower-bound head is read
/// from the model itself.
///
/// # Errors
/// [`RunError::Io`] for a folder that cannot be listed, and a model that does not load.
pub fn load_models(models_dir: &Path) -> Result<Vec<(NamedModel, Arc<HofModel>)>> {
    let mut out = Vec::new();
    if !models_dir.is_dir() {
        return Ok(out);
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(models_dir)
        .map_err(|e| RunError::io(models_dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(hof_net::SIDECAR_FILE).is_file())
        .collect();
    dirs.sort();
    for dir in dirs {
        let label = dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let model =
            Arc::new(HofModel::load(&dir).ctx(|| format!("loading model {}", dir.display()))?);
        let trained_on = match model.card().dataset_kind {
            Some(dataset_io::DatasetKind::Adaptive) => TrainedOn::Adaptive,
            Some(dataset_io::DatasetKind::Uniform) => TrainedOn::Uniform,
            None if label.starts_with("uniform") => TrainedOn::Uniform,
            None => TrainedOn::Adaptive,
        };
        // The lower-bound *variant* is the extra model trained beside the profile's own
        // head (its folder ends in `lower-bound`); a profile whose own head is the
        // lower-bound one has no variant, and its models are the main ones.
        let named = NamedModel {
            lower_bound_head: model.lower_bound_head()
                && label.ends_with(crate::layout::LOWER_BOUND_SUFFIX),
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

/// Builds the suites, runs the lineup (`progress` sees (runs done, runs in all)), and writes
/// `eval/` under `run.root`.
///
/// # Errors
/// [`RunError::InvalidOption`] for zero threads; the suites', models' and eval's errors.
pub fn evaluate_profile(
    src: &ProfileSource,
    run: &EvalRun,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<EvalOutput> {
    let p = &src.profile;
    let layout = Layout::new(&run.root);
    let mut cfg = p.eval.clone();
    if let Some(t) = run.threads {
        if t == 0 {
            return Err(RunError::InvalidOption {
                option: "--threads",
                value: "0".into(),
                reason: "need at least one thread",
            });
        }
        cfg.threads = t;
    }
    let suites = eval::build_suites(&cfg, &suite_context(p)).ctx(|| "building the suites")?;
    let models: Vec<NamedModel> = if run.use_models {
        load_models(&layout.models())?.into_iter().map(|(m, _)| m).collect()
    } else {
        Vec::new()
    };
    if run.use_models && models.is_empty() {
        tracing::warn!(
            "no trained models under {}: evaluating the model-free planners only",
            layout.models().display()
        );
    }
    let lineup = Lineup::new(models, p.planner.clone(), &cfg);
    let (out, full) = eval::evaluate(&p.name, p.rho, suites, &lineup, &cfg, progress)?;
    let dir = layout.eval();
    eval::write_eval(&out, &full, &dir).ctx(|| format!("writing {}", dir.display()))?;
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
                eval::seconds(p.time_median_s),
            ));
        }
    }
    s
}

/// Draws the figures and writes `report.md` and `summary.json` under `<root>/report/`;
/// returns the report's path. `stages` are the timings the report shows.
///
/// # Errors
/// A missing evaluation (with the command that makes it); models, histograms, figures.
pub fn write_report(src: &ProfileSource, root: &Path, stages: &[StageTiming]) -> Result<PathBuf> {
    let layout = Layout::new(root);
    let out = eval::read_eval(&layout.eval()).ctx(|| {
        format!("reading the evaluation of {} (run `cargo xtask eval` first)", root.display())
    })?;
    let loaded = if out.models.is_empty() { Vec::new() } else { load_models(&layout.models())? };
    let models: Vec<NamedModel> = loaded.iter().map(|(m, _)| m.clone()).collect();
    let mut notes = Vec::new();
    let mut training = Vec::new();
    for (m, hof) in &loaded {
        training.extend(training_row(&m.label, hof.dir()));
        let card = hof.card();
        notes.push(format!(
            "Model `{}`: width {}, {:?} head, {} optimiser steps, validation loss {}, trained on {}.",
            m.label,
            card.architecture.width,
            card.architecture.head,
            card.trained_steps,
            card.validation_loss.map_or_else(|| "not measured".into(), |v| format!("{v:.4e}")),
            card.dataset.clone().unwrap_or_else(|| "an unnamed dataset".into())
        ));
    }
    let mut histograms = Vec::new();
    for kind in [dataset_io::DatasetKind::Uniform, dataset_io::DatasetKind::Adaptive] {
        let path = layout.histogram(kind);
        if path.is_file() {
            let (edges, counts) = read_histogram(&path)?;
            let total: f64 = counts.iter().sum();
            notes.push(format!(
                "Dataset `{}`: {total:.0} training pairs in the histogram's bins.",
                kind.as_str()
            ));
            histograms.push((kind.as_str().to_string(), edges, counts));
        }
    }
    let dir = layout.report();
    let figures = eval::draw_figures(
        &out,
        &FigureInputs { models: &models, histograms: &histograms },
        &eval::figures_dir(&dir),
    )?;
    let ctx = ReportContext {
        profile_text: src.text.clone(),
        profile_origin: src.origin.clone(),
        profile_seed: src.profile.seed,
        stages: stages.to_vec(),
        training,
        notes,
        figures,
    };
    let (report, _) = eval::write_report(&out, &ctx, &dir)?;
    Ok(report)
}
