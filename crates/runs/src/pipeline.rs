//! The whole run: gen → train (adaptive, uniform, and the lower-bound head when
//! `eval.lower_bound_variant`) → eval → report, each stage skipped when its stamp matches
//! and its outputs exist, so a rerun after a kill resumes at the interrupted stage (and gen
//! resumes within itself, shard by shard).

use dataset_io::DatasetKind;
use eval::StageTiming;
use hof_net::HeadKind;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Result, ResultExt};
use crate::evaluate::{EvalRun, evaluate_profile, write_report};
use crate::generate::{GenOptions, generate};
use crate::layout::{HISTOGRAM_FILE, Layout};
use crate::profile::ProfileSource;
use crate::stamps::{Stamp, Stamps, eval_key, gen_key, models_key, report_key, train_key};
use crate::train::{TrainRun, train_plan, train_profile};

/// What a pipeline tells its caller as it goes; every method has a no-op default. Called
/// from worker threads, hence `Sync`.
pub trait Observer: Sync {
    /// Stage `n` of `of` starts.
    fn stage_started(&self, _n: usize, _of: usize, _stage: &str) {}
    /// Stage `n` of `of` is up to date and skipped.
    fn stage_skipped(&self, _n: usize, _of: usize, _stage: &str) {}
    /// Stage `n` of `of` finished in `seconds`.
    fn stage_done(&self, _n: usize, _of: usize, _stage: &str, _seconds: f64) {}
    /// A stage's own summary (the generation figures, the training table).
    fn summary(&self, _text: &str) {}
    /// A training stage's settings, before it starts.
    fn training(&self, _plan: &crate::TrainPlan) {}
    /// gen: (workspaces done, to do).
    fn gen_progress(&self, _done: usize, _total: usize) {}
    /// train: one logged step.
    fn train_progress(&self, _p: &hof_net::Progress) {}
    /// eval: (runs done, in all).
    fn eval_progress(&self, _done: usize, _total: usize) {}
    /// The report is being drawn.
    fn drawing(&self) {}
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {}

/// How to run a pipeline.
#[derive(Debug, Clone)]
pub struct PipelineOptions {
    /// The profile's output folder.
    pub root: PathBuf,
    /// Worker threads of every stage (default every core).
    pub threads: Option<usize>,
    /// Rerun every stage even when its stamp says it is up to date.
    pub force: bool,
}

/// What a pipeline did.
#[derive(Debug, Clone)]
pub struct PipelineSummary {
    /// The report's path.
    pub report: PathBuf,
    /// Every stage's timing, in order.
    pub timings: Vec<StageTiming>,
    /// A one-screen account: stage times and the headline numbers against the paper's.
    pub text: String,
}

/// The models a profile trains: adaptive and uniform with its head, and the lower-bound
/// head on the adaptive data when the eval section asks for it.
#[must_use]
pub fn models_of(p: &crate::Profile) -> Vec<(DatasetKind, Option<HeadKind>)> {
    let mut models = vec![(DatasetKind::Adaptive, None), (DatasetKind::Uniform, None)];
    if p.eval.lower_bound_variant && p.model.head != HeadKind::LowerBound {
        models.push((DatasetKind::Adaptive, Some(HeadKind::LowerBound)));
    }
    models
}

/// One stage to run or skip.
struct Stage<'a> {
    name: String,
    key: String,
    outputs_exist: Box<dyn Fn() -> bool + 'a>,
    run: Box<dyn FnMut() -> Result<()> + 'a>,
}

/// Runs `stage` unless its stamp matches and its outputs exist; returns its timing.
fn run_stage(
    stamps: &Stamps,
    mut stage: Stage<'_>,
    force: bool,
    obs: &dyn Observer,
    (n, of): (usize, usize),
) -> Result<StageTiming> {
    if !force
        && let Some(seconds) = stamps.up_to_date(&stage.name, &stage.key)
        && (stage.outputs_exist)()
    {
        obs.stage_skipped(n, of, &stage.name);
        return Ok(StageTiming { stage: stage.name, seconds, skipped: true });
    }
    obs.stage_started(n, of, &stage.name);
    stamps.clear(&stage.name);
    let t0 = Instant::now();
    (stage.run)().ctx(|| format!("pipeline stage `{}`", stage.name))?;
    let seconds = t0.elapsed().as_secs_f64();
    stamps.write(&Stamp { stage: stage.name.clone(), key: stage.key.clone(), seconds })?;
    obs.stage_done(n, of, &stage.name, seconds);
    Ok(StageTiming { stage: stage.name, seconds, skipped: false })
}

/// Runs every stage for `src` into `opts.root`.
///
/// # Errors
/// The first failing stage's error, wrapped in a context naming the stage.
pub fn pipeline(
    src: &ProfileSource,
    opts: &PipelineOptions,
    obs: &dyn Observer,
) -> Result<PipelineSummary> {
    let p = &src.profile;
    let root = opts.root.as_path();
    let layout = Layout::new(root);
    let stamps = Stamps::new(&layout);
    let t_all = Instant::now();
    let threads =
        opts.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let gk = gen_key(p)?;
    let models = models_of(p);
    let of = 3 + models.len();
    let mut timings = Vec::new();

    let datasets = layout.datasets(p.dataset.validation_workspaces > 0);
    timings.push(run_stage(
        &stamps,
        Stage {
            name: "gen".into(),
            key: gk.clone(),
            outputs_exist: Box::new(|| {
                datasets.iter().all(|d| {
                    d.join(dataset_io::MANIFEST_FILE).is_file() && d.join(HISTOGRAM_FILE).is_file()
                })
            }),
            run: Box::new(|| {
                let gopts = GenOptions {
                    slice: dataset_io::Slice::WHOLE,
                    threads,
                    out: root.to_path_buf(),
                };
                let summary = generate(src, &gopts, &|d, t| obs.gen_progress(d, t))?;
                obs.summary(&summary.to_string());
                Ok(())
            }),
        },
        opts.force,
        obs,
        (1, of),
    )?);

    for (i, &(kind, head)) in models.iter().enumerate() {
        let run = TrainRun {
            root: root.to_path_buf(),
            dataset: kind,
            head,
            steps: None,
            resume: true,
            out: None,
            workspaces: None,
        };
        let dir = run.model_dir();
        let name = format!(
            "train {}{}",
            kind.as_str(),
            if head == Some(HeadKind::LowerBound) { "-lower-bound" } else { "" }
        );
        let key = train_key(p, kind, head, &gk)?;
        let started = stamps.started_path(&name);
        let files = [dir.join(hof_net::SIDECAR_FILE), dir.join(hof_net::WEIGHTS_FILE)];
        timings.push(run_stage(
            &stamps,
            Stage {
                name: name.clone(),
                key: key.clone(),
                outputs_exist: Box::new(|| files.iter().all(|f| f.is_file())),
                run: Box::new(|| {
                    // Resume a checkpoint only when it was started with these settings.
                    let same = std::fs::read_to_string(&started).is_ok_and(|k| k == key);
                    if !same && dir.exists() {
                        std::fs::remove_dir_all(&dir)
                            .map_err(|e| crate::RunError::io(&dir, e))
                            .ctx(|| format!("removing the stale model {}", dir.display()))?;
                    }
                    let sd = layout.stamps();
                    std::fs::create_dir_all(&sd).map_err(|e| crate::RunError::io(&sd, e))?;
                    std::fs::write(&started, &key).map_err(|e| crate::RunError::io(&started, e))?;
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
                    let (_, summary) = pool.install(|| {
                        obs.training(&train_plan(p, &run)?);
                        train_profile(src, &run, &mut |pr| obs.train_progress(pr))
                    })?;
                    obs.summary(&summary);
                    Ok(())
                }),
            },
            opts.force,
            obs,
            (2 + i, of),
        )?);
    }

    // After training: the models' fingerprints are part of the evaluation's key.
    let mk = models_key(&layout.models())?;
    let ek = eval_key(p, &gk, &mk)?;
    let results = layout.eval().join(eval::RESULTS_FILE);
    timings.push(run_stage(
        &stamps,
        Stage {
            name: "eval".into(),
            key: ek.clone(),
            outputs_exist: Box::new(|| results.is_file()),
            run: Box::new(|| {
                let run =
                    EvalRun { root: root.to_path_buf(), threads: Some(threads), use_models: true };
                evaluate_profile(src, &run, &|d, t| obs.eval_progress(d, t)).map(|_| ())
            }),
        },
        opts.force,
        obs,
        (of - 1, of),
    )?);

    // The report shows every stage's time, its own included from the previous run's stamp.
    let report_path = layout.report().join(eval::REPORT_FILE);
    let so_far = timings.clone();
    timings.push(run_stage(
        &stamps,
        Stage {
            name: "report".into(),
            key: report_key(&ek)?,
            outputs_exist: Box::new(|| report_path.is_file()),
            run: Box::new(|| {
                obs.drawing();
                write_report(src, root, &so_far).map(|_| ())
            }),
        },
        opts.force,
        obs,
        (of, of),
    )?);

    let wall = t_all.elapsed().as_secs_f64();
    let out = eval::read_eval(&layout.eval())?;
    let text = summary_text(&p.name, wall, threads, &timings, &out);
    Ok(PipelineSummary { report: report_path, timings, text })
}

fn summary_text(
    name: &str,
    wall: f64,
    threads: usize,
    timings: &[StageTiming],
    out: &eval::EvalOutput,
) -> String {
    let mut s = format!("pipeline {name} finished in {wall:.1} s ({threads} threads)\n");
    for t in timings {
        s.push_str(&format!(
            "  {:<18} {:>8.1} s  {}\n",
            t.stage,
            t.seconds,
            if t.skipped { "(up to date, skipped)" } else { "" }
        ));
    }
    s.push_str("  headline numbers (ours | paper):\n");
    for h in eval::headlines(out) {
        s.push_str(&format!(
            "    {:<58} {:>10} | {}\n",
            h.what,
            h.ours_text(),
            h.paper.map_or_else(String::new, |v| format!("{v}"))
        ));
    }
    s
}

/// The stamp timings of an output folder (for a report drawn outside the pipeline).
#[must_use]
pub fn stage_timings(root: &Path) -> Vec<StageTiming> {
    Stamps::new(&Layout::new(root)).timings()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::profile::{Profile, project_root};

    /// The `tiny` profile with the settings this test pins: the phase-2 minimum within its
    /// phase-2 budget and, when the committed file has none, a small eval section with
    /// iteration budgets (so that the baselines are deterministic).
    fn tiny(dir: &Path) -> ProfileSource {
        let mut text = std::fs::read_to_string(project_root().join("datasets/tiny.ron")).unwrap();
        if !text.contains("phase2_min_iterations") {
            text = text.replacen(
                "phase2_iterations: 400,",
                "phase2_iterations: 400,\n        phase2_min_iterations: 100,",
                1,
            );
        }
        if !text.contains("eval:") {
            let eval = "    eval: (\n        free_problems: 3,\n        five_obstacle_problems: 2,\n        \
                        cluttered_workspaces: 2,\n        problems_per_workspace: 1,\n        hard_problems: 2,\n        \
                        rrt: (budget: (time_limit_s: None, max_iterations: Some(20000))),\n        \
                        rrt_star: (budget: (time_limit_s: None, max_iterations: Some(300))),\n        \
                        figure_grid: 16,\n        figure_trajectories: 2,\n    ),\n)";
            let end = text.rfind(')').unwrap();
            text.replace_range(end.., eval);
        }
        let mut sections = String::new();
        if !text.contains("model:") {
            sections.push_str(
                "    model: (width: 16, point_layers: [16, 16], global_layers: [], points_per_cloud: 64),\n",
            );
        }
        if !text.contains("train:") {
            sections.push_str(
                "    train: (steps: 12, workspaces_per_step: 2, pairs_per_workspace: 64, schedule: Constant, \
                 val_every: 6, val_pairs_per_workspace: 64, checkpoint_every: 6, log_every: 6),\n",
            );
        }
        if !sections.is_empty() {
            let end = text.rfind(')').unwrap();
            text.insert_str(end, &sections);
        }
        let path = dir.join("tiny.ron");
        std::fs::write(&path, &text).unwrap();
        Profile::load_source(path.to_str().unwrap()).unwrap()
    }

    #[test]
    fn tiny_runs_every_stage_reports_finite_numbers_and_skips_when_up_to_date() {
        let dir = std::env::temp_dir().join(format!("runs-pipeline-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let src = tiny(&dir);
        let root = dir.join("out");
        let opts = PipelineOptions { root: root.clone(), threads: Some(2), force: false };
        let run = |src: &ProfileSource| {
            let s = pipeline(src, &opts, &Silent).unwrap();
            (s.report, s.text)
        };
        let (report, summary) = run(&src);
        assert!(summary.contains("headline numbers"), "{summary}");

        let md = std::fs::read_to_string(&report).unwrap();
        for needle in [
            "Table I",
            "Table II",
            "Table III",
            "Table IV a",
            "Table IV b",
            "fig5_ratio_histograms",
            "fig12_time",
        ] {
            assert!(md.contains(needle), "the report lacks {needle}");
        }
        assert!(!md.contains("NaN") && !md.contains(" inf"), "a non-finite number in the report");
        let s: ::eval::ReportSummary = serde_json::from_str(
            &std::fs::read_to_string(report.with_file_name(::eval::SUMMARY_FILE)).unwrap(),
        )
        .unwrap();
        assert!(!s.headlines.is_empty());
        for h in &s.headlines {
            assert!(h.ours.is_none_or(f64::is_finite), "{h:?}");
            if h.what.contains("success") {
                assert!(h.ours.is_some(), "{h:?}");
            }
        }
        // Both networks were trained and evaluated.
        assert!(
            md.contains("c2g-adaptive") && md.contains("c2g-uniform"),
            "models missing from the report"
        );
        for suite in &s.suites {
            assert!(suite.problems > 0);
            for p in &suite.planners {
                assert!(
                    p.success_rate.is_finite() && p.time_median_s.is_some_and(f64::is_finite),
                    "{p:?}"
                );
            }
        }
        for f in ["fig5_ratio_histograms.png", "fig8_traj_free.svg", "fig11_length.png"] {
            assert!(report.with_file_name("figures").join(f).is_file(), "{f}");
        }

        // Everything is up to date now: a second run skips every stage.
        let (_, again) = run(&src);
        assert_eq!(again.matches("(up to date, skipped)").count(), 5, "{again}");
        // A changed eval section reruns eval and report, not gen.
        let mut edited = src.clone();
        edited.profile.eval.free_problems = 2;
        let (_, third) = run(&edited);
        assert_eq!(third.matches("(up to date, skipped)").count(), 3, "{third}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
