//! `cargo xtask report`: draws every figure and writes the Markdown report of a profile's
//! evaluation to `datasets/<profile>/report/` (the eval crate does the drawing and writing).

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

use ::eval::{FigureInputs, ReportContext, StageTiming};

use crate::evaluation;
use crate::pipeline;
use crate::profile::{Profile, ProfileSource};

/// Arguments of `cargo xtask report`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    pub profile: String,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    pub root: Option<PathBuf>,
}

/// Runs `cargo xtask report`.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.unwrap_or_else(|| src.profile.output_dir());
    let stages = pipeline::read_stage_timings(&root);
    let path = write(&src, &root, &stages, quiet)?;
    println!("report: {}", path.display());
    Ok(())
}

/// The report folder of a profile's output folder.
#[must_use]
pub fn report_dir(root: &Path) -> PathBuf {
    root.join("report")
}

/// Reads a `ratio_histogram.csv` (`lo,hi,count`, the first and last rows open-ended) into bin
/// edges and counts of its finite bins.
pub fn read_histogram(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut edges = Vec::new();
    let mut counts = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let [lo, hi, c] = f.as_slice() else {
            anyhow::bail!("{}:{}: expected lo,hi,count, found {line:?}", path.display(), i + 1);
        };
        let parse = |s: &str| -> Result<f64> {
            s.trim()
                .parse::<f64>()
                .with_context(|| format!("{}:{}: bad number {s:?}", path.display(), i + 1))
        };
        let (lo, hi, c) = (parse(lo)?, parse(hi)?, parse(c)?);
        if lo.is_finite() && hi.is_finite() {
            if edges.is_empty() {
                edges.push(lo);
            }
            edges.push(hi);
            counts.push(c);
        }
    }
    Ok((edges, counts))
}

/// Draws the figures and writes `report.md` and `summary.json` under `root/report/`;
/// returns the report's path.
pub fn write(
    src: &ProfileSource,
    root: &Path,
    stages: &[StageTiming],
    quiet: bool,
) -> Result<PathBuf> {
    let out = ::eval::read_eval(&evaluation::eval_dir(root)).with_context(|| {
        format!("reading the evaluation of {} (run `cargo xtask eval` first)", root.display())
    })?;
    let loaded = if out.models.is_empty() {
        Vec::new()
    } else {
        evaluation::load_models(&root.join("models"))?
    };
    let models: Vec<::eval::NamedModel> = loaded.iter().map(|(m, _)| m.clone()).collect();
    let mut notes = Vec::new();
    let mut training = Vec::new();
    for (m, hof) in &loaded {
        let path = hof.dir().join(hof_net::REPORT_FILE);
        if let Some(r) = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| ron::from_str::<hof_net::TrainReport>(&t).ok())
        {
            training.push(::eval::TrainingRow {
                model: m.label.clone(),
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
            });
        }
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
    for kind in ["uniform", "adaptive"] {
        let path = root.join(kind).join("ratio_histogram.csv");
        if path.is_file() {
            let (edges, counts) = read_histogram(&path)?;
            let total: f64 = counts.iter().sum();
            notes.push(format!(
                "Dataset `{kind}`: {total:.0} training pairs in the histogram's bins."
            ));
            histograms.push((kind.to_string(), edges, counts));
        }
    }
    let dir = report_dir(root);
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new_spinner()
    };
    bar.set_message("report: drawing figures");
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let figures = ::eval::draw_figures(
        &out,
        &FigureInputs { models: &models, histograms: &histograms },
        &::eval::figures_dir(&dir),
    )?;
    bar.finish_and_clear();
    let ctx = ReportContext {
        profile_text: src.text.clone(),
        profile_origin: src.origin.clone(),
        profile_seed: src.profile.seed,
        stages: stages.to_vec(),
        training,
        notes,
        figures,
    };
    let (report, _) = ::eval::write_report(&out, &ctx, &dir)?;
    Ok(report)
}
