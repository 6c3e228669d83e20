//! The whole evaluation as one serialisable record, the machine it ran on, and the JSON
//! export of every problem and result in the shared schema
//! (`shared/reference/problems/README.md`), so an external planner can run the same problems.

use std::path::{Path, PathBuf};
use std::time::Instant;

use planner::PlannerConfig;
use serde::{Deserialize, Serialize};

use crate::planners::{Lineup, TrainedOn};
use crate::runner::{RunRecord, SuiteSummary, run_suites, summarize_suites};
use crate::suite::Suite;
use crate::{EvalConfig, EvalError};

/// Waypoints kept per path in `results.json` (the per-run export files keep all of them).
const KEPT_WAYPOINTS: usize = 400;

/// Where and how the evaluation ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MachineInfo {
    /// The CPU's model name (from `/proc/cpuinfo` where there is one).
    pub cpu: String,
    /// Logical cores the process may use.
    pub cores: usize,
    /// Operating system and architecture, e.g. `linux x86_64`.
    pub os: String,
}

impl MachineInfo {
    /// Describes the machine this process runs on.
    #[must_use]
    pub fn detect() -> MachineInfo {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|s| s.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        MachineInfo {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, usize::from),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        }
    }
}

/// A model of the lineup as recorded in the output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// Its label (`adaptive`, `uniform`, ...).
    pub label: String,
    /// The dataset it was trained on.
    pub trained_on: TrainedOn,
    /// Whether it has the lower-bound head.
    pub lower_bound_head: bool,
}

/// Everything one evaluation produced: inputs, every run, and the summaries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalOutput {
    /// The profile's name.
    pub profile: String,
    /// The eval section it ran with.
    pub config: EvalConfig,
    /// The c2g planner's settings.
    pub planner: PlannerConfig,
    /// Minimum turning radius, metres.
    pub rho: f64,
    /// The models compared.
    pub models: Vec<ModelInfo>,
    /// The suites with every problem.
    pub suites: Vec<Suite>,
    /// Every run (waypoints thinned to at most 400 per path).
    pub records: Vec<RunRecord>,
    /// Per-suite, per-planner metrics.
    pub summaries: Vec<SuiteSummary>,
    /// The machine.
    pub machine: MachineInfo,
    /// Worker threads used.
    pub threads: usize,
    /// Wall-clock seconds of all runs together.
    pub wall_s: f64,
}

/// Runs the lineup over the suites and gathers the output; `progress` as in
/// [`run_suites`]. Returns the output and the full records (with every waypoint).
pub fn evaluate(
    profile: &str,
    rho: f64,
    suites: Vec<Suite>,
    lineup: &Lineup,
    cfg: &EvalConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(EvalOutput, Vec<RunRecord>), EvalError> {
    let t0 = Instant::now();
    let records = run_suites(&suites, lineup, cfg, progress)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let summaries = summarize_suites(&suites, &records);
    let machine = MachineInfo::detect();
    let threads = if cfg.threads == 0 { machine.cores } else { cfg.threads };
    let thin: Vec<RunRecord> = records
        .iter()
        .map(|r| {
            let mut r = r.clone();
            let n = r.result.waypoints.len();
            if n > KEPT_WAYPOINTS {
                let stride = n.div_ceil(KEPT_WAYPOINTS);
                let last = r.result.waypoints.last().copied();
                r.result.waypoints = r.result.waypoints.iter().step_by(stride).copied().collect();
                if let Some(l) = last
                    && r.result.waypoints.last() != Some(&l)
                {
                    r.result.waypoints.push(l);
                }
            }
            r
        })
        .collect();
    let models = lineup
        .models
        .iter()
        .map(|m| ModelInfo {
            label: m.label.clone(),
            trained_on: m.trained_on,
            lower_bound_head: m.lower_bound_head,
        })
        .collect();
    let output = EvalOutput {
        profile: profile.to_string(),
        config: cfg.clone(),
        planner: lineup.planner.clone(),
        rho,
        models,
        suites,
        records: thin,
        summaries,
        machine,
        threads,
        wall_s,
    };
    Ok((output, records))
}

/// The file name of `results.json` in an eval folder.
pub const RESULTS_FILE: &str = "results.json";

fn write(path: &Path, text: &str) -> Result<(), EvalError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| EvalError::io(dir, e))?;
    }
    // Written to a temporary name and renamed, so a killed run leaves no half file.
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).map_err(|e| EvalError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| EvalError::io(path, e))
}

/// A planner label as a file-name fragment: `RRT*` → `rrt_star`, `c2g-adaptive+floor` →
/// `c2g-adaptive_floor`.
#[must_use]
pub fn slug(label: &str) -> String {
    label
        .replace('*', "_star")
        .replace('+', "_")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes the evaluation into `dir`: `results.json` (the [`EvalOutput`]),
/// `problems/<suite>/<problem>.json` (one problem each, in the shared schema) and
/// `results/<suite>/<problem>.<planner>.json` (one [`world::PlanResult`] each, every
/// waypoint). `results.json` goes last, so its presence marks a complete export.
pub fn write_eval(
    output: &EvalOutput,
    full_records: &[RunRecord],
    dir: &Path,
) -> Result<Vec<PathBuf>, EvalError> {
    let mut files = Vec::new();
    for s in &output.suites {
        for p in &s.problems {
            let path =
                dir.join("problems").join(s.kind.as_str()).join(format!("{}.json", p.problem.name));
            write(&path, &p.problem.to_json_pretty())?;
            files.push(path);
        }
    }
    for r in full_records {
        let name = output
            .suites
            .iter()
            .find(|s| s.kind == r.suite)
            .and_then(|s| s.problems.get(r.problem))
            .map_or_else(|| format!("problem-{}", r.problem), |p| p.problem.name.clone());
        let path = dir
            .join("results")
            .join(r.suite.as_str())
            .join(format!("{name}.{}.json", slug(&r.planner)));
        write(&path, &r.result.to_json_pretty())?;
        files.push(path);
    }
    let path = dir.join(RESULTS_FILE);
    let text = serde_json::to_string(output)
        .map_err(|e| EvalError::Json { path: path.clone(), source: e })?;
    write(&path, &text)?;
    files.push(path);
    Ok(files)
}

/// Reads `results.json` from an eval folder.
pub fn read_eval(dir: &Path) -> Result<EvalOutput, EvalError> {
    let path = dir.join(RESULTS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| EvalError::io(&path, e))?;
    serde_json::from_str(&text).map_err(|e| EvalError::Json { path, source: e })
}
