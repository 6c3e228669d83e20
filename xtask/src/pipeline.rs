//! `cargo xtask pipeline`: gen (adaptive and uniform) → train → eval → report for one
//! profile. Each stage leaves a stamp (`datasets/<profile>/.pipeline/<stage>.ron`) holding a
//! hash of the profile sections it depends on and of the stamps before it; a stage whose
//! stamp matches and whose outputs exist is skipped, so a rerun after a kill resumes at the
//! stage that was interrupted (and gen resumes within itself, shard by shard).

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

use ::eval::StageTiming;
use dataset_io::DatasetKind;
use hof_net::HeadKind;

use crate::evaluation;
use crate::generate;
use crate::profile::{Profile, ProfileSource};
use crate::report;
use crate::train;

/// Bumped when the evaluation's output changes, so that old evaluations are rerun.
const EVAL_VERSION: u32 = 2;

/// Bumped when the report's content changes, so that old reports are redrawn.
const REPORT_VERSION: u32 = 2;

/// Arguments of `cargo xtask pipeline`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    pub profile: String,
    /// Worker threads for every stage (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Rerun every stage even when its stamp says it is up to date.
    #[arg(long)]
    pub force: bool,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    pub root: Option<PathBuf>,
}

/// What a stage leaves behind when it completes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stamp {
    /// The stage's name.
    pub stage: String,
    /// Hash of everything the stage's output depends on.
    pub key: String,
    /// Wall-clock seconds the stage took.
    pub seconds: f64,
}

/// The stamp folder of a profile's output folder.
#[must_use]
pub fn stamp_dir(root: &Path) -> PathBuf {
    root.join(".pipeline")
}

fn stamp_path(root: &Path, stage: &str) -> PathBuf {
    stamp_dir(root).join(format!("{}.ron", stage.replace(' ', "_")))
}

fn read_stamp(root: &Path, stage: &str) -> Option<Stamp> {
    let text = std::fs::read_to_string(stamp_path(root, stage)).ok()?;
    ron::from_str(&text).ok()
}

fn write_stamp(root: &Path, stamp: &Stamp) -> Result<()> {
    let path = stamp_path(root, &stamp.stage);
    std::fs::create_dir_all(stamp_dir(root))?;
    let text = ron::ser::to_string_pretty(stamp, ron::ser::PrettyConfig::default())?;
    let tmp = path.with_extension("ron.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The timings recorded by the stamps of a profile's output folder, in pipeline order
/// (all marked as not skipped: they are the times of the runs that made the outputs).
#[must_use]
pub fn read_stage_timings(root: &Path) -> Vec<StageTiming> {
    let mut stamps: Vec<Stamp> = std::fs::read_dir(stamp_dir(root))
        .map(|it| {
            it.filter_map(|e| e.ok())
                .filter_map(|e| std::fs::read_to_string(e.path()).ok())
                .filter_map(|t| ron::from_str::<Stamp>(&t).ok())
                .collect()
        })
        .unwrap_or_default();
    let order = |s: &Stamp| match s.stage.split(' ').next() {
        Some("gen") => 0,
        Some("train") => 1,
        Some("eval") => 2,
        _ => 3,
    };
    stamps.sort_by(|a, b| order(a).cmp(&order(b)).then(a.stage.cmp(&b.stage)));
    stamps
        .into_iter()
        .map(|s| StageTiming { stage: s.stage, seconds: s.seconds, skipped: false })
        .collect()
}

/// A hex SHA-256 of the RON text of `value` and of the keys before it.
fn key_of(value: &impl Serialize, before: &[&str]) -> Result<String> {
    let mut text = ron::to_string(value)?;
    for b in before {
        text.push('|');
        text.push_str(b);
    }
    Ok(dataset_io::sha256_hex(text.as_bytes()))
}

/// The key of the datasets: every profile section gen reads.
fn gen_key(p: &Profile) -> Result<String> {
    key_of(&(&p.name, p.seed, p.rho, &p.workspaces, &p.dataset, &p.sampler), &[])
}

/// A fingerprint of the trained models under `root/models/`: each folder's name and the
/// hash of its sidecar (which holds the weights' checksum), so that new weights rerun eval.
fn models_key(root: &Path) -> Result<String> {
    let dir = root.join("models");
    let mut parts: Vec<(String, String)> = Vec::new();
    if dir.is_dir() {
        for e in std::fs::read_dir(&dir).with_context(|| format!("listing {}", dir.display()))? {
            let path = e?.path();
            let sidecar = path.join(hof_net::SIDECAR_FILE);
            if let Ok(bytes) = std::fs::read(&sidecar) {
                let name =
                    path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                parts.push((name, dataset_io::sha256_hex(&bytes)));
            }
        }
    }
    parts.sort();
    key_of(&parts, &[])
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
    root: &Path,
    mut stage: Stage<'_>,
    force: bool,
    quiet: bool,
    n: usize,
    of: usize,
) -> Result<StageTiming> {
    let stamp = read_stamp(root, &stage.name);
    let up_to_date =
        !force && stamp.as_ref().is_some_and(|s| s.key == stage.key) && (stage.outputs_exist)();
    if up_to_date {
        let seconds = stamp.map_or(0.0, |s| s.seconds);
        if !quiet {
            eprintln!("[{n}/{of}] {}: up to date, skipped", stage.name);
        }
        return Ok(StageTiming { stage: stage.name, seconds, skipped: true });
    }
    if !quiet {
        eprintln!("[{n}/{of}] {} ...", stage.name);
    }
    // A stale stamp goes first, so that a kill during the stage cannot leave it looking done.
    let _ = std::fs::remove_file(stamp_path(root, &stage.name));
    let t0 = Instant::now();
    (stage.run)().with_context(|| format!("pipeline stage `{}`", stage.name))?;
    let seconds = t0.elapsed().as_secs_f64();
    write_stamp(root, &Stamp { stage: stage.name.clone(), key: stage.key.clone(), seconds })?;
    if !quiet {
        eprintln!("[{n}/{of}] {}: done in {seconds:.1} s", stage.name);
    }
    Ok(StageTiming { stage: stage.name, seconds, skipped: false })
}

/// Runs `cargo xtask pipeline`.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.clone().unwrap_or_else(|| src.profile.output_dir());
    let (report, summary) = pipeline(&src, &root, args.threads, args.force, quiet)?;
    println!("{summary}");
    println!("report: {}", report.display());
    Ok(())
}

/// Runs every stage for `src` into `root` and returns the report's path and a one-screen
/// summary.
pub fn pipeline(
    src: &ProfileSource,
    root: &Path,
    threads: Option<usize>,
    force: bool,
    quiet: bool,
) -> Result<(PathBuf, String)> {
    let p = &src.profile;
    let t_all = Instant::now();
    let threads_n =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let gk = gen_key(p)?;
    let dataset_dirs = |root: &Path| -> Vec<PathBuf> {
        let mut v = vec![root.join("adaptive"), root.join("uniform")];
        if p.dataset.validation_workspaces > 0 {
            v.push(root.join("validation/adaptive"));
            v.push(root.join("validation/uniform"));
        }
        v
    };
    // The models: adaptive and uniform with the profile's head, and the lower-bound head on
    // the adaptive data when the eval section asks for it.
    let mut models: Vec<(DatasetKind, Option<HeadKind>)> =
        vec![(DatasetKind::Adaptive, None), (DatasetKind::Uniform, None)];
    if p.eval.lower_bound_variant && p.model.head != HeadKind::LowerBound {
        models.push((DatasetKind::Adaptive, Some(HeadKind::LowerBound)));
    }
    let of = 3 + models.len();
    let mut timings = Vec::new();

    timings.push(run_stage(
        root,
        Stage {
            name: "gen".into(),
            key: gk.clone(),
            outputs_exist: Box::new(|| {
                dataset_dirs(root).iter().all(|d| {
                    d.join("manifest.ron").is_file() && d.join("ratio_histogram.csv").is_file()
                })
            }),
            run: Box::new(|| {
                let opts = generate::Options {
                    slice: dataset_io::Slice::WHOLE,
                    threads: threads_n,
                    out: root.to_path_buf(),
                    quiet,
                };
                let summary = generate::generate(src, &opts)?;
                if !quiet {
                    eprint!("{summary}");
                }
                Ok(())
            }),
        },
        force,
        quiet,
        1,
        of,
    )?);

    for (i, (kind, head)) in models.iter().enumerate() {
        let opts = train::Options {
            root: root.to_path_buf(),
            dataset: *kind,
            head: *head,
            steps: None,
            resume: true,
            out: None,
            quiet,
        };
        let dir = train::model_dir(&opts);
        let name = format!(
            "train {}{}",
            kind.as_str(),
            if *head == Some(HeadKind::LowerBound) { "-lower-bound" } else { "" }
        );
        let key = key_of(&(&p.model, &p.train, kind.as_str(), format!("{head:?}")), &[&gk])?;
        let started = stamp_dir(root).join(format!("{}.started", name.replace(' ', "_")));
        let files = [dir.join(hof_net::SIDECAR_FILE), dir.join(hof_net::WEIGHTS_FILE)];
        timings.push(run_stage(
            root,
            Stage {
                name: name.clone(),
                key: key.clone(),
                outputs_exist: Box::new(|| files.iter().all(|f| f.is_file())),
                run: Box::new(|| {
                    // Resume a checkpoint only when it was started with these settings.
                    let same = std::fs::read_to_string(&started).is_ok_and(|k| k == key);
                    if !same && dir.exists() {
                        std::fs::remove_dir_all(&dir).with_context(|| {
                            format!("removing the stale model {}", dir.display())
                        })?;
                    }
                    std::fs::create_dir_all(stamp_dir(root))?;
                    std::fs::write(&started, &key)?;
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads_n).build()?;
                    let (_, summary) = pool.install(|| train::train_profile(src, &opts))?;
                    if !quiet {
                        eprint!("{summary}");
                    }
                    Ok(())
                }),
            },
            force,
            quiet,
            2 + i,
            of,
        )?);
    }

    // After training: the models' fingerprints are part of the evaluation's key.
    let mk = models_key(root)?;
    let ek = key_of(&(EVAL_VERSION, &p.eval, evaluation::planner_config(p)), &[&gk, &mk])?;
    let rk = key_of(&REPORT_VERSION, &[&ek])?;
    timings.push(run_stage(
        root,
        Stage {
            name: "eval".into(),
            key: ek.clone(),
            outputs_exist: Box::new(|| {
                evaluation::eval_dir(root).join(::eval::RESULTS_FILE).is_file()
            }),
            run: Box::new(|| {
                let opts = evaluation::Options {
                    root: root.to_path_buf(),
                    threads: Some(threads_n),
                    use_models: true,
                    quiet,
                };
                evaluation::evaluate_profile(src, &opts).map(|_| ())
            }),
        },
        force,
        quiet,
        of - 1,
        of,
    )?);

    // The report shows every stage's time, its own included from the previous run's stamp.
    let report_path = report::report_dir(root).join(::eval::REPORT_FILE);
    let so_far = timings.clone();
    timings.push(run_stage(
        root,
        Stage {
            name: "report".into(),
            key: rk,
            outputs_exist: Box::new(|| report_path.is_file()),
            run: Box::new(|| report::write(src, root, &so_far, quiet).map(|_| ())),
        },
        force,
        quiet,
        of,
        of,
    )?);

    let wall = t_all.elapsed().as_secs_f64();
    let out = ::eval::read_eval(&evaluation::eval_dir(root))?;
    let mut s = format!("pipeline {} finished in {wall:.1} s ({} threads)\n", p.name, threads_n);
    for t in &timings {
        s.push_str(&format!(
            "  {:<18} {:>8.1} s  {}\n",
            t.stage,
            t.seconds,
            if t.skipped { "(up to date, skipped)" } else { "" }
        ));
    }
    s.push_str("  headline numbers (ours | paper):\n");
    for h in ::eval::headlines(&out) {
        s.push_str(&format!(
            "    {:<58} {:>10} | {}\n",
            h.what,
            h.ours_text(),
            h.paper.map_or_else(String::new, |v| format!("{v}"))
        ));
    }
    Ok((report_path, s))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// The `tiny` profile with the settings this test pins: the phase-2 minimum within its
    /// phase-2 budget and, when the committed file has none, a small eval section with
    /// iteration budgets (so that the baselines are deterministic).
    fn tiny(dir: &Path) -> ProfileSource {
        let mut text =
            std::fs::read_to_string(crate::project_root().join("datasets/tiny.ron")).unwrap();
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
        let dir = std::env::temp_dir().join(format!("xtask-pipeline-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let src = tiny(&dir);
        let root = dir.join("out");
        let (report, summary) = pipeline(&src, &root, Some(2), false, true).unwrap();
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
        let (_, again) = pipeline(&src, &root, Some(2), false, true).unwrap();
        assert_eq!(again.matches("(up to date, skipped)").count(), 5, "{again}");
        // A changed eval section reruns eval and report, not gen.
        let mut edited = src.clone();
        edited.profile.eval.free_problems = 2;
        let (_, third) = pipeline(&edited, &root, Some(2), false, true).unwrap();
        assert_eq!(third.matches("(up to date, skipped)").count(), 3, "{third}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
