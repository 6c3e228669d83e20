//! Runs every planner of the lineup on every problem of every suite, spread over cores with
//! rayon (each run on one thread, timed there), and reduces the records to summaries.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, PlanResult};

use crate::metrics::{Outcome, PlannerSummary, summarize};
use crate::planners::{Lineup, PlannerKind, Prepared, Ready, run_timed};
use crate::seeds::derive_seed;
use crate::suite::{Suite, SuiteKind};
use crate::{EvalConfig, EvalError};

/// One planner's run on one problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The suite.
    pub suite: SuiteKind,
    /// Index of the problem in its suite.
    pub problem: usize,
    /// The planner's label.
    pub planner: String,
    /// The planner.
    pub kind: PlannerKind,
    /// The seed the run got (used by RRT and RRT*).
    pub seed: u64,
    /// Seconds spent once per workspace before planning (generating the network's
    /// cost-to-go, building the classical heuristic's grid), not part of
    /// `result.planning_time_s`. A network's cost-to-go is made for all the workspaces of
    /// an evaluation in one batch (`CostModel::prepare`), and each counts the batch's
    /// seconds over its workspaces, plus its run's own copy.
    pub setup_s: f64,
    /// Node expansions of a search that found a path (Hybrid A*, c2g with a search);
    /// absent for the other planners and in records written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expansions: Option<u64>,
    /// Seconds of the per-goal precompute (the classical heuristic's `set_goal`), part of
    /// `result.planning_time_s`; absent where there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precompute_s: Option<f64>,
    /// How many runs timed it (`EvalConfig::timing_runs`), the record being the fastest's;
    /// absent for RRT and RRT* (timed once) and in records written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing_runs: Option<u32>,
    /// The result record, in the shared JSON schema.
    pub result: PlanResult,
}

impl RunRecord {
    /// The numbers the metrics need.
    #[must_use]
    pub fn outcome(&self) -> Outcome {
        Outcome {
            success: self.result.success,
            length: self.result.length.unwrap_or(f64::NAN),
            time_s: self.result.planning_time_s,
            gear_switches: self.result.gear_switches.unwrap_or(0),
            setup_s: self.setup_s,
            expansions: self.expansions,
            precompute_s: self.precompute_s,
        }
    }
}

/// The metrics of every planner on one suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuiteSummary {
    /// The suite.
    pub kind: SuiteKind,
    /// Its number of problems.
    pub problems: usize,
    /// What lengths are normalised by: `RS optimum` or `RRT*`.
    pub reference: String,
    /// Problems that no planner solved (in clutter some start/goal pairs may be
    /// disconnected).
    pub unsolved_by_all: usize,
    /// One summary per planner, in lineup order.
    pub planners: Vec<PlannerSummary>,
    /// Mean seconds to generate a network's cost-to-go for one workspace, per c2g planner
    /// label that uses a model.
    pub setup_mean_s: Vec<(String, f64)>,
    /// Failures per planner, grouped by the kind of failure (`FailureKind::label`, or the
    /// reason's leading words for records without a kind).
    #[serde(default)]
    pub failures: Vec<(String, Vec<(String, usize)>)>,
}

/// The kind of a failure: its reason up to the first detail (a step number, a pose, a colon).
#[must_use]
pub fn failure_kind(reason: &str) -> String {
    let cut = [" at step", " at ", ":", " (", "{", " Pose"]
        .iter()
        .filter_map(|p| reason.find(p))
        .min()
        .unwrap_or(reason.len());
    reason.get(..cut).unwrap_or(reason).trim().to_string()
}

/// Runs the lineup over the suites on `cfg.threads` threads (0: all cores). `progress` is
/// called with (runs done, runs in all) after each run. Records come back in a fixed order
/// (suite, problem, planner), whatever the thread count.
pub fn run_suites(
    suites: &[Suite],
    lineup: &Lineup,
    cfg: &EvalConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunRecord>, EvalError> {
    cfg.validate()?;
    // One collision checker per distinct workspace, shared read-only by the runs.
    let mut checkers: HashMap<String, Arc<CollisionChecker>> = HashMap::new();
    for s in suites {
        for p in &s.problems {
            let ws = &p.problem.workspace;
            if !checkers.contains_key(&ws.name) {
                let ck = CollisionChecker::new(ws, p.problem.rho)
                    .map_err(|e| EvalError::upstream("world", e))?;
                checkers.insert(ws.name.clone(), Arc::new(ck));
            }
        }
    }
    struct Job<'a> {
        order: (usize, usize, usize),
        suite: &'a Suite,
        problem: usize,
        kind: PlannerKind,
    }
    let mut jobs = Vec::new();
    for (si, s) in suites.iter().enumerate() {
        let kinds = lineup.planners_for(s.kind, cfg);
        for pi in 0..s.problems.len() {
            for (ki, kind) in kinds.iter().enumerate() {
                jobs.push(Job { order: (si, pi, ki), suite: s, problem: pi, kind: kind.clone() });
            }
        }
    }
    // Longest first, so that the two cores finish together.
    let weight = |k: &PlannerKind| match k {
        PlannerKind::RrtStar => 0,
        PlannerKind::Rrt => 1,
        _ => 2,
    };
    jobs.sort_by_key(|j| (weight(&j.kind), j.order));
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
        .map_err(|e| EvalError::upstream("rayon", e))?;
    // Each network's cost-to-go for every workspace its runs plan in, made before the runs
    // from one pass over its head per turning radius (`CostModel::prepare`).
    let mut wanted: Vec<(usize, u64, &world::Workspace)> = Vec::new();
    for job in &jobs {
        let (Some(m), Some(sp)) =
            (lineup.network_of(&job.kind), job.suite.problems.get(job.problem))
        else {
            continue;
        };
        let (rho, ws) = (sp.problem.rho.to_bits(), &sp.problem.workspace);
        if !wanted.iter().any(|(wm, wr, w)| *wm == m && *wr == rho && w.name == ws.name) {
            wanted.push((m, rho, ws));
        }
    }
    let ready = pool.install(|| prepare_networks(lineup, &wanted))?;
    let mut out: Vec<((usize, usize, usize), RunRecord)> = pool.install(|| {
        // One run per rayon task: runs differ in length by orders of magnitude, and rayon's
        // default splitting would leave a long run queued behind others on one thread.
        jobs.par_iter()
            .with_max_len(1)
            .map(|job| {
                let sp = job.suite.problems.get(job.problem).ok_or_else(|| {
                    EvalError::Inconsistent { what: format!("problem {} missing", job.problem) }
                })?;
                let label = lineup.label(&job.kind);
                let checker = checkers.get(&sp.problem.workspace.name).ok_or_else(|| {
                    EvalError::Inconsistent {
                        what: format!("no checker for workspace {}", sp.problem.workspace.name),
                    }
                })?;
                let tag = format!("run/{}/{}", job.suite.kind.as_str(), label);
                let seed = derive_seed(cfg.seed, &tag, job.problem as u64);
                let made = lineup.network_of(&job.kind).and_then(|m| {
                    let key = (m, sp.problem.rho.to_bits(), sp.problem.workspace.name.as_str());
                    ready.get(&key)
                });
                let made = made.map(|(make, setup_s)| Ready { make, setup_s: *setup_s });
                let (result, stats) =
                    run_timed(&job.kind, lineup, cfg, &sp.problem, checker, seed, made.as_ref())?;
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n, total);
                Ok((
                    job.order,
                    RunRecord {
                        suite: job.suite.kind,
                        problem: job.problem,
                        planner: label,
                        kind: job.kind.clone(),
                        seed,
                        setup_s: stats.setup_s,
                        expansions: stats.expansions,
                        precompute_s: stats.precompute_s,
                        timing_runs: stats.timing_runs,
                        result,
                    },
                ))
            })
            .collect::<Result<Vec<_>, EvalError>>()
    })?;
    out.sort_by_key(|(order, _)| *order);
    Ok(out.into_iter().map(|(_, r)| r).collect())
}

/// What [`prepare_networks`] made: for (model, ρ bits, workspace name), the cost-to-go's
/// maker and its workspace's share of the batch's seconds.
type ReadyMap<'a> = HashMap<(usize, u64, &'a str), (Prepared<'a>, f64)>;

/// Calls each model's [`crate::CostModel::prepare`] once per turning radius, on the
/// workspaces `wanted` names for it (model index, ρ bits, workspace), and times it.
fn prepare_networks<'a>(
    lineup: &'a Lineup,
    wanted: &[(usize, u64, &'a world::Workspace)],
) -> Result<ReadyMap<'a>, EvalError> {
    let mut groups: Vec<(usize, u64)> = Vec::new();
    for &(m, rho, _) in wanted {
        if !groups.contains(&(m, rho)) {
            groups.push((m, rho));
        }
    }
    let mut out = HashMap::new();
    for (m, rho) in groups {
        let named = lineup.models.get(m).ok_or_else(|| EvalError::Inconsistent {
            what: format!("a planner names model {m}, which the lineup has not"),
        })?;
        let spaces: Vec<&world::Workspace> =
            wanted.iter().filter(|w| (w.0, w.1) == (m, rho)).map(|w| w.2).collect();
        let t0 = std::time::Instant::now();
        let made = named.model.prepare(&spaces, f64::from_bits(rho))?;
        let share = t0.elapsed().as_secs_f64() / spaces.len().max(1) as f64;
        for (ws, make) in spaces.iter().zip(made) {
            out.insert((m, rho, ws.name.as_str()), (make, share));
        }
    }
    Ok(out)
}

/// The reference of a suite's length ratios: the optimal RS curve in obstacle-free suites,
/// the RS oracle's search on the heuristic line's sets (where RRT* does not run), RRT* in
/// clutter.
#[must_use]
pub fn reference_label(kind: SuiteKind) -> &'static str {
    if kind.obstacle_free() {
        "RS optimum"
    } else if kind.is_heuristic_set() {
        crate::ORACLE_SEARCH_LABEL
    } else {
        "RRT*"
    }
}

/// Reduces the records of each suite to per-planner summaries.
#[must_use]
pub fn summarize_suites(suites: &[Suite], records: &[RunRecord]) -> Vec<SuiteSummary> {
    suites
        .iter()
        .map(|s| {
            let n = s.problems.len();
            let lower: Vec<f64> = s.problems.iter().map(|p| p.rs_length).collect();
            let mut labels: Vec<String> = Vec::new();
            for r in records.iter().filter(|r| r.suite == s.kind) {
                if !labels.contains(&r.planner) {
                    labels.push(r.planner.clone());
                }
            }
            let outcomes_of = |label: &str| -> Vec<Outcome> {
                let mut v = vec![Outcome::MISSING; n];
                for r in records.iter().filter(|r| r.suite == s.kind && r.planner == label) {
                    if let Some(slot) = v.get_mut(r.problem) {
                        *slot = r.outcome();
                    }
                }
                v
            };
            let ref_label = reference_label(s.kind);
            let reference: Vec<Outcome> = if s.kind.obstacle_free() {
                lower.iter().map(|l| Outcome::solved(*l, 0.0)).collect()
            } else {
                outcomes_of(ref_label)
            };
            let has_ref = s.kind.obstacle_free() || labels.iter().any(|l| l == ref_label);
            let rrt = labels.iter().any(|l| l == "RRT").then(|| outcomes_of("RRT"));
            let planners: Vec<PlannerSummary> = labels
                .iter()
                .map(|l| {
                    let runs = outcomes_of(l);
                    let reference = has_ref.then_some((ref_label, reference.as_slice()));
                    let mut p = summarize(l, &runs, reference, &lower);
                    if let Some(rrt) = &rrt {
                        p.length_vs_rrt = summarize(l, &runs, Some(("RRT", rrt)), &[]).length_ratio;
                    }
                    p
                })
                .collect();
            let unsolved_by_all = (0..n)
                .filter(|i| {
                    !records
                        .iter()
                        .any(|r| r.suite == s.kind && r.problem == *i && r.result.success)
                })
                .count();
            let mut setup_mean_s = Vec::new();
            for l in &labels {
                let v: Vec<f64> = records
                    .iter()
                    .filter(|r| r.suite == s.kind && &r.planner == l && r.setup_s > 0.0)
                    .map(|r| r.setup_s)
                    .collect();
                if !v.is_empty() {
                    setup_mean_s.push((l.clone(), crate::metrics::mean(&v)));
                }
            }
            let mut failures = Vec::new();
            for l in &labels {
                let mut kinds: Vec<(String, usize)> = Vec::new();
                for r in records
                    .iter()
                    .filter(|r| r.suite == s.kind && &r.planner == l && !r.result.success)
                {
                    // The typed kind; records written before it existed fall back on the
                    // reason's leading words.
                    let k = match r.result.failure_kind {
                        Some(kind) => kind.label(),
                        None => failure_kind(r.result.failure.as_deref().unwrap_or("unknown")),
                    };
                    match kinds.iter_mut().find(|(name, _)| *name == k) {
                        Some((_, n)) => *n += 1,
                        None => kinds.push((k, 1)),
                    }
                }
                if !kinds.is_empty() {
                    failures.push((l.clone(), kinds));
                }
            }
            SuiteSummary {
                failures,
                kind: s.kind,
                problems: n,
                reference: ref_label.to_string(),
                unsolved_by_all,
                planners,
                setup_mean_s,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::{RunRecord, failure_kind};

    #[test]
    fn a_record_timed_once_reads_as_records_did_before_timing_runs() {
        let text = r#"{"suite":"cluttered","problem":3,"planner":"RRT*","kind":{"kind":"rrt_star"},
            "seed":7,"setup_s":0.0,"result":{"problem":"p","planner":"RRT*","success":false,
            "length":null,"planning_time_s":1.0,"iterations":10,"waypoints":[],
            "failure":"no solution","gear_switches":null}}"#;
        let mut r: RunRecord = serde_json::from_str(text).unwrap();
        assert_eq!(r.timing_runs, None);
        assert!(!serde_json::to_string(&r).unwrap().contains("timing_runs"));
        r.timing_runs = Some(4);
        let back: RunRecord = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn failure_kinds_drop_the_details() {
        for (reason, kind) in [
            ("stalled at step 217 at Pose { x: 4.2, y: 9.2, theta: -3.1 }: 100 steps", "stalled"),
            (
                "oscillation at step 12: pose Pose { x: 1.0 } visited 4 times (limit 3)",
                "oscillation",
            ),
            ("the optimal RS curve collides", "the optimal RS curve collides"),
            ("no feasible control at step 3 from Pose { x: 0.0 }", "no feasible control"),
            ("goal pose Pose { x: 1.0, y: 2.0, theta: 0.0 } is in collision", "goal pose"),
            ("", ""),
        ] {
            assert_eq!(failure_kind(reason), kind, "{reason}");
        }
    }
}
