//! c2g against Hybrid A*, the classical planner a car-like robot would use instead: per
//! suite, each c2g row's success, its length over Hybrid A*'s on the problems that both
//! solved, its time with and without the network's per-workspace generation, and its node
//! expansions next to Hybrid A*'s on the same problems.

use serde::{Deserialize, Serialize};

use crate::metrics::mean;
use crate::output::EvalOutput;
use crate::planners::{WEIGHT_SUITES, is_weight_row, weight_label};
use crate::runner::RunRecord;
use crate::scenes::main_c2g_label;
use crate::suite::SuiteKind;

/// The label of the Hybrid A* rows.
pub const HYBRID_LABEL: &str = "Hybrid A*";

/// The target of `c2g+coarse` against Hybrid A* (issue 15): at most this length ratio...
pub(crate) const COARSE_LENGTH_TARGET: f64 = 1.01;
/// ...and at least this speed-up, with the generation amortised over
/// [`AMORTISE_QUERIES`](crate::AMORTISE_QUERIES) queries per workspace.
pub(crate) const COARSE_SPEEDUP_TARGET: f64 = 2.0;

/// One c2g planner against Hybrid A* on one suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VersusRow {
    /// The suite.
    pub suite: SuiteKind,
    /// The c2g planner's label.
    pub planner: String,
    /// Problems in the suite.
    pub runs: usize,
    /// Problems the c2g planner solved.
    pub successes: usize,
    /// Problems Hybrid A* solved.
    pub hybrid_successes: usize,
    /// Problems both solved.
    pub both: usize,
    /// Mean length over the problems both solved, divided by Hybrid A*'s mean there.
    pub length_ratio: Option<f64>,
    /// The c2g planner's median planning time over all its runs, s (generation excluded).
    pub time_median_s: Option<f64>,
    /// Median per-workspace generation (setup) time, s.
    pub setup_median_s: Option<f64>,
    /// Median of generation + planning: the first query in a new workspace, s.
    pub first_query_median_s: Option<f64>,
    /// Median of planning + generation / [`AMORTISE_QUERIES`](crate::AMORTISE_QUERIES), s.
    pub amortised_median_s: Option<f64>,
    /// Hybrid A*'s median time over all its runs, per-goal precompute included, s.
    pub hybrid_time_median_s: Option<f64>,
    /// Hybrid A*'s median time over this planner's amortised median: above 1, c2g is faster.
    pub speedup_amortised: Option<f64>,
    /// Hybrid A*'s median over this planner's first-query median.
    pub speedup_first_query: Option<f64>,
    /// Mean expansions per problem both solved, this planner's (when it searches) and
    /// Hybrid A*'s on the same problems.
    pub expansions: Option<(f64, f64)>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => finite(a / b),
        _ => None,
    }
}

/// The c2g rows compared with Hybrid A*: the main adaptive network greedy, with its search
/// and with the coarse-to-fine search, the profile's own variants, and the RS oracle with
/// the search (the heuristic that knows no obstacles).
fn compared_labels(out: &EvalOutput, records: &[&RunRecord]) -> Vec<String> {
    let main = main_c2g_label(out);
    let mut labels = vec![main.clone(), format!("{main}+search"), format!("{main}+coarse")];
    for r in records {
        // The search_weights rows have a table of their own (`weight_sweep`).
        let entry =
            matches!(r.kind, crate::PlannerKind::Entry { .. }) && !is_weight_row(&r.planner);
        if entry && !labels.contains(&r.planner) {
            labels.push(r.planner.clone());
        }
    }
    labels.push(ORACLE_SEARCH_LABEL.into());
    labels.retain(|l| records.iter().any(|r| &r.planner == l));
    labels
}

/// Every c2g row against Hybrid A* on every suite where Hybrid A* ran, in suite order.
#[must_use]
pub fn versus_hybrid(out: &EvalOutput) -> Vec<VersusRow> {
    let mut rows = Vec::new();
    for s in &out.summaries {
        let records: Vec<&RunRecord> = out.records.iter().filter(|r| r.suite == s.kind).collect();
        let hybrid: Vec<Option<&RunRecord>> = (0..s.problems)
            .map(|i| records.iter().copied().find(|r| r.problem == i && r.planner == HYBRID_LABEL))
            .collect();
        // The medians and counts are the suite summary's, made from the same records; only
        // the pairing with Hybrid A* on each problem is computed here.
        let summary = |label: &str| s.planners.iter().find(|p| p.planner == label);
        let Some(h) = summary(HYBRID_LABEL) else { continue };
        let hybrid_time = h.time_median_s;
        for label in compared_labels(out, &records) {
            let Some(p) = summary(&label) else { continue };
            let (mut ours, mut theirs, mut ex_ours, mut ex_theirs) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for r in records.iter().filter(|r| r.planner == label && r.result.success) {
                let Some(Some(h)) = hybrid.get(r.problem) else { continue };
                if !h.result.success {
                    continue;
                }
                if let (Some(a), Some(b)) = (r.result.length, h.result.length) {
                    ours.push(a);
                    theirs.push(b);
                }
                if let (Some(a), Some(b)) = (r.expansions, h.expansions) {
                    ex_ours.push(a as f64);
                    ex_theirs.push(b as f64);
                }
            }
            rows.push(VersusRow {
                suite: s.kind,
                planner: label,
                runs: s.problems,
                successes: p.successes,
                hybrid_successes: h.successes,
                both: ours.len(),
                length_ratio: ratio(finite(mean(&ours)), finite(mean(&theirs))),
                time_median_s: p.time_median_s,
                setup_median_s: p.setup_median_s,
                first_query_median_s: p.first_query_median_s,
                amortised_median_s: p.amortised_median_s,
                hybrid_time_median_s: hybrid_time,
                speedup_amortised: ratio(hybrid_time, p.amortised_median_s),
                speedup_first_query: ratio(hybrid_time, p.first_query_median_s),
                expansions: (!ex_ours.is_empty()).then(|| (mean(&ex_ours), mean(&ex_theirs))),
            });
        }
    }
    rows
}

/// Whether a `+coarse` row meets the target against Hybrid A*: `None` for other rows or
/// without the figures.
#[must_use]
pub(crate) fn coarse_target_holds(row: &VersusRow) -> Option<bool> {
    if !row.planner.ends_with("+coarse") {
        return None;
    }
    let (l, s) = (row.length_ratio?, row.speedup_amortised?);
    Some(l <= COARSE_LENGTH_TARGET && s >= COARSE_SPEEDUP_TARGET)
}

/// The label of the search guided by the exact obstacle-free RS distance.
pub const ORACLE_SEARCH_LABEL: &str = "c2g-oracle+search";

/// A network-guided search against the same search guided by the RS distance, on one
/// suite, paired problem by problem: what a learned heuristic buys over one that knows
/// no obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeuristicRow {
    /// The suite.
    pub suite: SuiteKind,
    /// The network's `+search` label.
    pub planner: String,
    /// Problems both solved.
    pub both: usize,
    /// Total length over the problems both solved, over the oracle's total there.
    pub length_ratio: Option<f64>,
    /// A 95 % interval of `length_ratio` had other problems of the suite's kind been drawn:
    /// a paired percentile bootstrap over the problems both solved
    /// ([`crate::ratio_interval`], [`crate::BOOTSTRAP_RESAMPLES`] resamples,
    /// [`INTERVAL_SEED`]).
    /// Where it holds 1, the suite cannot tell which heuristic is the shorter. Absent in
    /// outputs written before it existed.
    #[serde(default)]
    pub length_interval: Option<[f64; 2]>,
    /// Problems both solved where the network's path is shorter than the oracle's by more
    /// than [`LENGTH_TIE_M`].
    #[serde(default)]
    pub shorter: usize,
    /// Problems both solved where it is longer by more than [`LENGTH_TIE_M`].
    #[serde(default)]
    pub longer: usize,
    /// The oracle's median time over the network's, all runs of each (the suite table's
    /// medians): above 1, the network is faster.
    pub speedup_median: Option<f64>,
    /// Problems where the straight RS curve (the `RS` row) is blocked, so that the planners
    /// search.
    pub searched: usize,
    /// The median over those problems of the oracle's time over the network's on the same
    /// problem: above 1, the network is faster where there is something to search. The
    /// suite median can instead sit between the problems the straight curve solves, where
    /// the two do the same work, and the rest.
    pub speedup_searched: Option<f64>,
}

/// Two paths whose lengths differ by at most this, metres, count as tied in
/// [`HeuristicRow::shorter`] and [`HeuristicRow::longer`].
pub const LENGTH_TIE_M: f64 = 1e-3;

/// Seed of the bootstrap behind [`HeuristicRow::length_interval`].
pub const INTERVAL_SEED: u64 = 0x000c_2960_0000_0095;

/// The main network's `+search` row against [`ORACLE_SEARCH_LABEL`] on every suite with
/// obstacles where both ran, in suite order.
#[must_use]
pub fn heuristic_versus_oracle(out: &EvalOutput) -> Vec<HeuristicRow> {
    let planner = format!("{}+search", main_c2g_label(out));
    let mut rows = Vec::new();
    if planner == ORACLE_SEARCH_LABEL {
        // No network: nothing to set against the oracle.
        return rows;
    }
    for s in out.summaries.iter().filter(|s| !s.kind.obstacle_free()) {
        let summary = |label: &str| s.planners.iter().find(|p| p.planner == label);
        let (Some(net), Some(oracle)) = (summary(&planner), summary(ORACLE_SEARCH_LABEL)) else {
            continue;
        };
        let records: Vec<&RunRecord> = out.records.iter().filter(|r| r.suite == s.kind).collect();
        let run = |label: &str, i: usize| {
            records.iter().copied().find(|r| r.problem == i && r.planner == label)
        };
        let (mut pairs, mut speedups) = (Vec::new(), Vec::new());
        let mut searched = 0;
        let blocked = rs_blocked(out, s.kind, s.problems);
        for (i, &blocked) in blocked.iter().enumerate() {
            let (Some(a), Some(b)) = (run(&planner, i), run(ORACLE_SEARCH_LABEL, i)) else {
                continue;
            };
            let (a, b) = (&a.result, &b.result);
            if let (true, true, Some(la), Some(lb)) = (a.success, b.success, a.length, b.length) {
                pairs.push((la, lb));
            }
            if blocked {
                searched += 1;
                if a.planning_time_s > 0.0 {
                    speedups.push(b.planning_time_s / a.planning_time_s);
                }
            }
        }
        let ours: f64 = pairs.iter().map(|p| p.0).sum();
        let theirs: f64 = pairs.iter().map(|p| p.1).sum();
        rows.push(HeuristicRow {
            suite: s.kind,
            planner: planner.clone(),
            both: pairs.len(),
            // No pair solved leaves both totals 0, and `ratio` then gives none.
            length_ratio: ratio(Some(ours), Some(theirs)),
            length_interval: crate::ratio_interval(
                &pairs,
                crate::BOOTSTRAP_RESAMPLES,
                0.95,
                INTERVAL_SEED,
            ),
            shorter: pairs.iter().filter(|(a, b)| a + LENGTH_TIE_M < *b).count(),
            longer: pairs.iter().filter(|(a, b)| *a > b + LENGTH_TIE_M).count(),
            speedup_median: ratio(oracle.time_median_s, net.time_median_s),
            searched,
            speedup_searched: finite(crate::quantile(&speedups, 0.5)),
        });
    }
    rows
}

/// Per problem of the `kind` suite's `problems`, whether the straight RS curve (the `RS`
/// row) ran and failed: the problems where there is something to search.
fn rs_blocked(out: &EvalOutput, kind: SuiteKind, problems: usize) -> Vec<bool> {
    let mut blocked = vec![false; problems];
    for r in out.records.iter().filter(|r| r.suite == kind && r.planner == "RS") {
        if let Some(b) = blocked.get_mut(r.problem) {
            *b = !r.result.success;
        }
    }
    blocked
}

/// One heuristic at one search weight on one suite (`EvalConfig::search_weights`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WeightRow {
    /// The suite.
    pub suite: SuiteKind,
    /// The row's label.
    pub planner: String,
    /// Whether the heuristic is the RS oracle (else the main network).
    pub oracle: bool,
    /// `PlannerConfig::search_weight`.
    pub weight: f64,
    /// Problems it solved, of `runs`.
    pub successes: usize,
    /// Problems in the suite.
    pub runs: usize,
    /// Problems every row of the suite's sweep solved; with none, no row has a length to
    /// compare and no oracle weight is beaten.
    pub common: usize,
    /// Total length over those, m.
    pub length: f64,
    /// That total over the oracle's at the profile's weight (the `c2g-oracle+search` row).
    pub length_ratio: Option<f64>,
    /// Median planning time over all its runs, s (the suite table's).
    pub time_median_s: Option<f64>,
    /// Median planning time over its runs on the problems where the straight RS curve (the
    /// `RS` row) is blocked, s: where there is something to search. In clutter half the
    /// problems or more are solved by that curve, which both heuristics try first, so the
    /// suite median ties the two by construction; this one does not. Absent where no
    /// problem is blocked, and in outputs written before it existed.
    #[serde(default)]
    pub time_median_searched_s: Option<f64>,
    /// For an oracle row, the network rows that solved at least as many problems, are at
    /// most as long on the common ones and faster at the median (empty: no network weight
    /// beats the oracle at this one); empty for network rows.
    pub dominated_by: Vec<String>,
}

/// The heuristic line across search weights: on the suites the weights ran on (five
/// obstacles and cluttered), the main
/// network's `+search` row and the oracle's at the profile's weight and at each of
/// `EvalConfig::search_weights`, with lengths over the problems all of them solved, and for
/// each oracle weight the network weights that beat it: at least as many solved, at most
/// as long and faster at the median. Empty without `search_weights` or without a network.
#[must_use]
pub fn weight_sweep(out: &EvalOutput) -> Vec<WeightRow> {
    let network = format!("{}+search", main_c2g_label(out));
    let mut rows = Vec::new();
    if out.config.search_weights.is_empty() || network == ORACLE_SEARCH_LABEL {
        return rows;
    }
    let mut lineup = vec![(network.clone(), false, out.planner.search_weight)];
    lineup.push((ORACLE_SEARCH_LABEL.to_string(), true, out.planner.search_weight));
    for &w in &out.config.search_weights {
        lineup.push((weight_label(&network, w), false, w));
        lineup.push((weight_label(ORACLE_SEARCH_LABEL, w), true, w));
    }
    lineup.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.1.cmp(&b.1)));
    for s in out.summaries.iter().filter(|s| WEIGHT_SUITES.contains(&s.kind)) {
        let present: Vec<_> = lineup
            .iter()
            .filter_map(|(l, o, w)| {
                s.planners.iter().find(|p| &p.planner == l).map(|p| (p, *o, *w))
            })
            .collect();
        // A suite the weights did not run on has only the profile's weight to show.
        if !present.iter().any(|(p, _, _)| is_weight_row(&p.planner)) {
            continue;
        }
        let blocked = rs_blocked(out, s.kind, s.problems);
        // Each row's length on each problem it solved, and its median time over the
        // problems the straight curve does not solve, read from the records once.
        let (lengths, searched_medians): (Vec<Vec<Option<f64>>>, Vec<Option<f64>>) = present
            .iter()
            .map(|(p, _, _)| {
                let mut solved = vec![None; s.problems];
                let mut searched_times = Vec::new();
                let runs =
                    out.records.iter().filter(|r| r.suite == s.kind && r.planner == p.planner);
                for r in runs {
                    if let Some(l) = solved.get_mut(r.problem) {
                        *l = r.result.success.then_some(r.result.length).flatten();
                    }
                    if blocked.get(r.problem).copied().unwrap_or(false) {
                        searched_times.push(r.result.planning_time_s);
                    }
                }
                (solved, finite(crate::quantile(&searched_times, 0.5)))
            })
            .unzip();
        let at = |l: &[Option<f64>], i: usize| l.get(i).copied().flatten();
        let common: Vec<usize> =
            (0..s.problems).filter(|&i| lengths.iter().all(|l| at(l, i).is_some())).collect();
        let totals: Vec<f64> =
            lengths.iter().map(|l| common.iter().filter_map(|&i| at(l, i)).sum()).collect();
        let base = present
            .iter()
            .zip(&totals)
            .find(|((p, _, _), _)| p.planner == ORACLE_SEARCH_LABEL)
            .map(|(_, &t)| t);
        let mut suite: Vec<WeightRow> = present
            .iter()
            .zip(&totals)
            .zip(searched_medians)
            .map(|(((p, oracle, weight), &length), time_median_searched_s)| WeightRow {
                suite: s.kind,
                planner: p.planner.clone(),
                oracle: *oracle,
                weight: *weight,
                successes: p.successes,
                runs: s.problems,
                common: common.len(),
                length,
                length_ratio: (!common.is_empty()).then(|| ratio(Some(length), base)).flatten(),
                time_median_s: p.time_median_s,
                time_median_searched_s,
                dominated_by: Vec::new(),
            })
            .collect();
        // With no problem that all rows solved there are no lengths to set side by side.
        let beaten: Vec<Vec<String>> = suite
            .iter()
            .map(|r| {
                if !r.oracle || common.is_empty() {
                    return Vec::new();
                }
                let beats = |n: &&WeightRow| {
                    !n.oracle
                        && n.successes >= r.successes
                        && n.length <= r.length
                        && faster(n.time_median_s, r.time_median_s)
                };
                suite.iter().filter(beats).map(|n| n.planner.clone()).collect()
            })
            .collect();
        for (r, b) in suite.iter_mut().zip(beaten) {
            r.dominated_by = b;
        }
        rows.extend(suite);
    }
    rows
}

/// Whether median `a` is below median `b` (both known).
fn faster(a: Option<f64>, b: Option<f64>) -> bool {
    matches!((a, b), (Some(a), Some(b)) if a < b)
}
