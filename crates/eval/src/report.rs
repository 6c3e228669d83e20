//! The Markdown report: the paper's tables with its numbers alongside, the acceptance
//! checks, every figure, the profile, seeds, machine and timings; and `summary.json`, the
//! headline numbers in machine-readable form.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use planner::PlannerConfig;

use crate::metrics::AMORTISE_QUERIES;
use crate::metrics::PlannerSummary;
use crate::output::EvalOutput;
use crate::runner::SuiteSummary;
use crate::scenes::{FigureEntry, main_c2g_label, uniform_c2g_label};
use crate::suite::SuiteKind;
use crate::versus::{
    COARSE_LENGTH_TARGET, COARSE_SPEEDUP_TARGET, LENGTH_TIE_M, ORACLE_SEARCH_LABEL,
    coarse_target_holds, heuristic_versus_oracle, versus_hybrid, weight_sweep,
};
use crate::{EntryCost, EvalError};

/// The report's file name.
pub const REPORT_FILE: &str = "report.md";
/// The headline numbers' file name.
pub const SUMMARY_FILE: &str = "summary.json";

/// How long one pipeline stage took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTiming {
    /// The stage (`gen`, `train adaptive`, `eval`, ...).
    pub stage: String,
    /// Wall-clock seconds (of the run that produced the output, when skipped now).
    pub seconds: f64,
    /// Whether this pipeline run skipped it because its output was up to date.
    pub skipped: bool,
}

/// One trained model's training run, as the report shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingRow {
    /// The model's label (its folder name).
    pub model: String,
    /// Optimiser steps in total.
    pub steps: u64,
    /// Why training stopped (`Finished`, `EarlyStopped`, `TimeLimit`, ...).
    pub stop: String,
    /// Wall-clock seconds of the last training invocation.
    pub seconds: f64,
    /// Wall-clock seconds per step.
    pub seconds_per_step: f64,
    /// Validation loss (scaled MSE) at the first and at the best validation.
    pub val_loss: (Option<f64>, Option<f64>),
    /// Median relative error on held-out pairs: all, hard (cost/Euclid above 1.5), near (< 2ρ).
    pub median_rel: Option<(f64, f64, f64)>,
    /// 90th percentile of the relative error on all held-out pairs.
    pub p90_rel: Option<f64>,
    /// Detour capture on the held-out pairs (hof-net's `DetourCapture`), where measured.
    #[serde(default)]
    pub detour: Option<hof_net::DetourCapture>,
}

/// Everything the report shows besides the evaluation output.
#[derive(Debug, Clone, Default)]
pub struct ReportContext {
    /// The profile's RON text.
    pub profile_text: String,
    /// Where the profile came from.
    pub profile_origin: String,
    /// The profile's master seed.
    pub profile_seed: u64,
    /// Stage timings of the pipeline, in order.
    pub stages: Vec<StageTiming>,
    /// The models' training runs.
    pub training: Vec<TrainingRow>,
    /// Free-form lines (dataset sizes, model architectures, ...), each a Markdown bullet.
    pub notes: Vec<String>,
    /// The figures, in order, with paths relative to the report folder where possible.
    pub figures: Vec<FigureEntry>,
}

/// One number of the paper next to ours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Headline {
    /// What is compared.
    pub what: String,
    /// Our measured value (`None` when the run did not produce it).
    pub ours: Option<f64>,
    /// The paper's value.
    pub paper: Option<f64>,
    /// The acceptance bound, if there is one, in words.
    pub target: String,
    /// Whether the acceptance bound holds (`None` when it has none or no value).
    pub pass: Option<bool>,
}

impl Headline {
    /// `ours` as printed in the report and by the pipeline: at least 4 decimals, and at
    /// least 3 significant digits for small values (a median time of 0.000230 s stays
    /// readable); `–` when there is none.
    #[must_use]
    pub fn ours_text(&self) -> String {
        let Some(v) = self.ours else { return "–".into() };
        let decimals = if v.is_finite() && v != 0.0 {
            (2 - v.abs().log10().floor() as i32).clamp(4, 12) as usize
        } else {
            4
        };
        format!("{v:.decimals$}")
    }
}

/// The machine-readable summary written next to the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportSummary {
    /// The profile.
    pub profile: String,
    /// The headline comparisons.
    pub headlines: Vec<Headline>,
    /// Every suite's table.
    pub suites: Vec<SuiteSummary>,
}

/// The paper's numbers (§VI) for a suite and planner family: (success, length ratio, time s).
fn paper_numbers(kind: SuiteKind, planner: &str) -> (Option<f64>, Option<f64>, Option<f64>) {
    let c2g = planner.starts_with("c2g") && !planner.starts_with("c2g-oracle");
    match (kind, planner) {
        (SuiteKind::FreeSpace, _) if c2g => (Some(1.0), Some(1.001), None),
        // "50 % less than RRT": RRT ≈ 1.001 / 0.5.
        (SuiteKind::FreeSpace, "RRT") => (None, Some(2.002), None),
        (SuiteKind::FiveObstacles, _) if c2g => (Some(1.0), None, Some(0.029)),
        (SuiteKind::FiveObstacles, "RRT") => (None, None, Some(3.32)),
        (SuiteKind::FiveObstacles, "RRT*") => (None, Some(1.0), Some(11.4)),
        (SuiteKind::Cluttered, _) if c2g => (Some(0.985), Some(1.011), Some(0.045)),
        // "46 % shorter than RRT": RRT ≈ 1.011 / 0.54.
        (SuiteKind::Cluttered, "RRT") => (None, Some(1.011 / 0.54), None),
        (SuiteKind::Cluttered, "RRT*") => (None, Some(1.0), None),
        _ => (None, None, None),
    }
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// A percentage, or `–` for a value that is not finite (an empty class of pairs).
fn fpct(x: f64) -> String {
    if x.is_finite() { pct(x) } else { "–".into() }
}

fn ratio(x: Option<f64>) -> String {
    x.map_or_else(|| "–".into(), |v| format!("{v:.3}"))
}

/// A time in adaptive units: `12.3 ms`, `1.02 s`.
#[must_use]
pub fn seconds(x: Option<f64>) -> String {
    match x {
        None => "–".into(),
        Some(v) if v < 1e-3 => format!("{:.0} µs", v * 1e6),
        Some(v) if v < 1.0 => format!("{:.1} ms", v * 1e3),
        Some(v) => format!("{v:.2} s"),
    }
}

fn paper_cell(x: Option<f64>, f: fn(Option<f64>) -> String) -> String {
    x.map_or_else(String::new, |v| f(Some(v)))
}

/// The table of one suite, laid out like the paper's comparison: one row per planner.
fn suite_table(s: &SuiteSummary, md: &mut String) {
    let _ = writeln!(
        md,
        "| planner | success | paper | length / {r} | paper | median ratio | length / RRT | length / RS bound | time median | time p90 | paper time | gear switches | expansions / solved | per-goal precompute | per-workspace setup | first query |",
        r = s.reference
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for p in &s.planners {
        let (ps, pl, pt) = paper_numbers(s.kind, &p.planner);
        let _ = writeln!(
            md,
            "| {} | {} ({}/{}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.planner,
            pct(p.success_rate),
            p.successes,
            p.runs,
            ps.map_or_else(String::new, pct),
            ratio(p.length_ratio),
            paper_cell(pl, ratio),
            ratio(p.length_ratio_median),
            ratio(p.length_vs_rrt),
            ratio(p.lower_bound_ratio),
            seconds(p.time_median_s),
            seconds(p.time_p90_s),
            paper_cell(pt, seconds),
            p.gear_switches_mean.map_or_else(|| "–".into(), |g| format!("{g:.2}")),
            p.expansions_mean.map_or_else(|| "–".into(), |e| format!("{e:.0}")),
            seconds(p.precompute_median_s),
            seconds(p.setup_median_s),
            if p.setup_median_s.is_some() { seconds(p.first_query_median_s) } else { "–".into() },
        );
    }
    let _ = writeln!(
        md,
        "\n{} problems; {} solved by no planner. Length ratios are over the problems that both the \
         planner and the reference solved (mean length / mean reference length); times are over all runs. \
         Expansions are the search's popped nodes per solved problem; the per-goal precompute (the \
         classical heuristic's `set_goal`: with its Dijkstra deferred, the default, only the field's \
         reset, the Dijkstra running inside the search as far as it needs) is inside the time, the per-workspace setup (the network's \
         generation, the heuristic's grid) is not, and the first query adds the two (medians).",
        s.problems, s.unsolved_by_all
    );
    if !s.failures.is_empty() {
        let parts: Vec<String> = s
            .failures
            .iter()
            .map(|(l, kinds)| {
                let k: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} × {n}")).collect();
                format!("{l}: {}", k.join(", "))
            })
            .collect();
        let _ = writeln!(md, "Failures: {}.", parts.join("; "));
    }
}

fn find<'a>(out: &'a EvalOutput, kind: SuiteKind, planner: &str) -> Option<&'a PlannerSummary> {
    out.summaries.iter().find(|s| s.kind == kind)?.planners.iter().find(|p| p.planner == planner)
}

/// The headline comparisons of the issue's acceptance list.
#[must_use]
pub fn headlines(out: &EvalOutput) -> Vec<Headline> {
    let main = main_c2g_label(out);
    let mut h = Vec::new();
    let mut add =
        |what: String, ours: Option<f64>, paper: Option<f64>, target: &str, pass: Option<bool>| {
            h.push(Headline { what, ours, paper, target: target.to_string(), pass });
        };
    for label in [main.clone(), format!("{main}-noexp")] {
        if let Some(p) = find(out, SuiteKind::FreeSpace, &label) {
            add(
                format!("free space: {label} success rate"),
                Some(p.success_rate),
                Some(1.0),
                "= 100 %",
                Some(p.success_rate >= 1.0),
            );
            add(
                format!("free space: {label} length / optimal RS"),
                p.length_ratio,
                Some(1.001),
                "≤ 1.01",
                p.length_ratio.map(|r| r <= 1.01),
            );
        }
    }
    for (kind, paper_success, paper_time) in
        [(SuiteKind::FiveObstacles, 1.0, 0.029), (SuiteKind::Cluttered, 0.985, 0.045)]
    {
        let name = kind.as_str().replace('_', " ");
        if let Some(p) = find(out, kind, &main) {
            add(
                format!("{name}: {main} success rate"),
                Some(p.success_rate),
                Some(paper_success),
                "",
                None,
            );
            add(
                format!("{name}: {main} length / RRT*"),
                p.length_ratio,
                (kind == SuiteKind::Cluttered).then_some(1.011),
                "",
                None,
            );
            add(
                format!("{name}: {main} median time (s)"),
                p.time_median_s,
                Some(paper_time),
                "",
                None,
            );
            add(
                format!("{name}: {main} length / RRT − 1"),
                p.length_vs_rrt.map(|r| r - 1.0),
                (kind == SuiteKind::Cluttered).then_some(-0.46),
                "",
                None,
            );
        }
        // The searches beyond the paper: success, and the time that `+coarse` is for.
        for (variant, timed) in [("+search", false), ("+coarse", true)] {
            let label = format!("{main}{variant}");
            let Some(p) = find(out, kind, &label) else { continue };
            let rate = format!("{name}: {label} success rate (beyond the paper)");
            add(rate, Some(p.success_rate), None, "", None);
            if timed {
                add(format!("{name}: {label} median time (s)"), p.time_median_s, None, "", None);
            }
        }
        if let Some(p) = find(out, kind, "RRT") {
            add(
                format!("{name}: RRT median time (s)"),
                p.time_median_s,
                (kind == SuiteKind::FiveObstacles).then_some(3.32),
                "",
                None,
            );
        }
        if let Some(p) = find(out, kind, "RRT*") {
            add(
                format!("{name}: RRT* time budget (s)"),
                p.time_median_s,
                (kind == SuiteKind::FiveObstacles).then_some(11.4),
                "",
                None,
            );
        }
    }
    for r in versus_hybrid(out) {
        let obstacle =
            matches!(r.suite, SuiteKind::FiveObstacles | SuiteKind::Cluttered | SuiteKind::Parking);
        if !(obstacle && r.planner.ends_with("+coarse")) {
            continue;
        }
        let name = r.suite.as_str().replace('_', " ");
        add(
            format!("{name}: {} length / Hybrid A* (both solved)", r.planner),
            r.length_ratio,
            None,
            "≤ 1.01",
            r.length_ratio.map(|l| l <= COARSE_LENGTH_TARGET),
        );
        add(
            format!(
                "{name}: Hybrid A* median time / {} median time, generation amortised over {AMORTISE_QUERIES:.0} queries",
                r.planner
            ),
            r.speedup_amortised,
            None,
            "≥ 2",
            r.speedup_amortised.map(|s| s >= COARSE_SPEEDUP_TARGET),
        );
    }
    for r in heuristic_versus_oracle(out) {
        let name = r.suite.as_str().replace('_', " ");
        add(
            format!("{name}: {} length / {ORACLE_SEARCH_LABEL} length (both solved)", r.planner),
            r.length_ratio,
            None,
            "≤ 1",
            r.length_ratio.map(|l| l <= 1.0),
        );
        // How far that ratio could move over other problems of the kind: the suite is a
        // sample, and a total over a few problems can rest on one of them.
        let [lo, hi] = r.length_interval.map_or([None, None], |[lo, hi]| [Some(lo), Some(hi)]);
        add(
            format!(
                "{name}: {} length / {ORACLE_SEARCH_LABEL} length, 95 % bootstrap interval over the {} problems both solved: low end",
                r.planner, r.both
            ),
            lo,
            None,
            "",
            None,
        );
        add(format!("{name}: the same interval's high end"), hi, None, "", None);
        add(
            format!(
                "{name}: problems where {} is shorter than {ORACLE_SEARCH_LABEL} by over {:.0} mm",
                r.planner,
                LENGTH_TIE_M * 1e3
            ),
            Some(r.shorter as f64),
            None,
            "",
            None,
        );
        add(
            format!("{name}: problems where it is longer by over {:.0} mm", LENGTH_TIE_M * 1e3),
            Some(r.longer as f64),
            None,
            "",
            None,
        );
        add(
            format!("{name}: {ORACLE_SEARCH_LABEL} median time / {} median time", r.planner),
            r.speedup_median,
            None,
            "> 1",
            r.speedup_median.map(|s| s > 1.0),
        );
        add(
            format!(
                "{name}: {ORACLE_SEARCH_LABEL} time / {} time, median per problem over the {} problems where the straight RS curve is blocked",
                r.planner, r.searched
            ),
            r.speedup_searched,
            None,
            "",
            None,
        );
    }
    let sweep = weight_sweep(out);
    for kind in SuiteKind::ALL {
        // Weights with no problem that every row solved have nothing to compare.
        let oracles: Vec<_> =
            sweep.iter().filter(|r| r.suite == kind && r.oracle && r.common > 0).collect();
        if oracles.is_empty() {
            continue;
        }
        let beaten = oracles.iter().filter(|r| !r.dominated_by.is_empty()).count();
        add(
            format!(
                "{}: search weights at which some network weight solves as many problems as the RS oracle, at most as long and faster at the median, of {}",
                kind.as_str().replace('_', " "),
                oracles.len()
            ),
            Some(beaten as f64),
            None,
            "",
            None,
        );
    }
    if let Some(uni) = uniform_c2g_label(out) {
        for kind in [SuiteKind::HardReversed, SuiteKind::HardParallel] {
            let name = kind.as_str().replace('_', " ");
            // Without the RS expansion when that variant ran: with it, a collision-free RS
            // curve from the start ends every one of these obstacle-free problems at once.
            let noexp = find(out, kind, &format!("{main}-noexp")).is_some();
            let suffix = if noexp { "-noexp" } else { "" };
            let (am, um) = (format!("{main}{suffix}"), format!("{uni}{suffix}"));
            if let (Some(a), Some(u)) = (find(out, kind, &am), find(out, kind, &um)) {
                let n = a.runs;
                add(
                    format!("{name}: {am} successes of {n}"),
                    Some(a.successes as f64),
                    None,
                    "",
                    None,
                );
                add(
                    format!("{name}: {um} successes of {n}"),
                    Some(u.successes as f64),
                    None,
                    "",
                    None,
                );
                add(
                    format!("{name}: {am} successes minus {um} successes"),
                    Some((a.successes as f64) - (u.successes as f64)),
                    None,
                    "≥ 0",
                    Some(a.successes >= u.successes),
                );
                add(format!("{name}: {am} length / RS optimum"), a.length_ratio, None, "", None);
                add(format!("{name}: {um} length / RS optimum"), u.length_ratio, None, "", None);
                add(format!("{name}: {am} gear switches"), a.gear_switches_mean, None, "", None);
                add(format!("{name}: {um} gear switches"), u.gear_switches_mean, None, "", None);
            }
        }
    }
    h
}

fn rel(path: &Path, base: &Path) -> String {
    path.strip_prefix(base).unwrap_or(path).display().to_string()
}

/// The detour-capture table: for every model, per bin of cost / RS(s, t), the median
/// relative error of the obstacle-free RS distance and of the model, and the share of pairs
/// where the model is closer; then each model's error ratio on the detour pairs.
fn detour_section(md: &mut String, training: &[TrainingRow]) {
    let rows: Vec<(&str, &hof_net::DetourCapture)> =
        training.iter().filter_map(|t| t.detour.as_ref().map(|d| (t.model.as_str(), d))).collect();
    let Some((_, first)) = rows.first() else { return };
    let _ = writeln!(md, "### Detour capture\n");
    let label = |b: &hof_net::DetourBin| match (b.lo.is_finite(), b.hi.is_finite()) {
        (false, _) => format!("< {}", b.hi),
        (_, false) => format!("≥ {}", b.lo),
        _ => format!("{}–{}", b.lo, b.hi),
    };
    let mut head = String::from("| cost / RS | pairs | RS error |");
    let mut rule = String::from("|---|---|---|");
    for (m, _) in &rows {
        head.push_str(&format!(" {m} error | {m} closer |"));
        rule.push_str("---|---|");
    }
    let _ = writeln!(md, "{head}\n{rule}");
    let nbins = first.bins.len();
    for i in 0..=nbins {
        let pick = |d: &'_ hof_net::DetourCapture| -> Option<hof_net::DetourBin> {
            if i < nbins { d.bins.get(i).copied() } else { Some(d.detour) }
        };
        let Some(b0) = pick(first) else { continue };
        let name = if i < nbins { label(&b0) } else { format!("≥ {}, together", b0.lo) };
        let mut line = format!("| {name} | {} | {} |", b0.pairs, fpct(b0.rs_median_rel));
        for (_, d) in &rows {
            match pick(d) {
                Some(b) => line.push_str(&format!(
                    " {} | {} |",
                    fpct(b.model_median_rel),
                    fpct(b.model_closer)
                )),
                None => line.push_str(" – | – |"),
            }
        }
        let _ = writeln!(md, "{line}");
    }
    let ratios: Vec<String> = rows.iter().map(|(m, d)| format!("`{m}` {:.3}", d.ratio)).collect();
    let _ = writeln!(
        md,
        "\nModel-to-RS error ratio on the pairs with cost / RS ≥ {} (median relative error of \
         the model over that of RS; 1 means the model knows no more about the obstacles than \
         the obstacle-free RS distance, 0 that it knows the detours exactly): {}. Pairs are the \
         held-out tree pairs of each model's own dataset, against their dataset costs.\n",
        hof_net::DETOUR_RATIO,
        ratios.join(", ")
    );
}

/// How much a search with `config` refines its first solution (`search_refine`,
/// `search_refine_trust`), for the report's legend: `by N more pops[, trust T]`, or `None`
/// where it does not refine.
fn refining(config: &PlannerConfig) -> Option<String> {
    let (n, trust) = (config.search_refine, config.search_refine_trust);
    let trusted = if trust > 0.0 { format!(", trust {trust}") } else { String::new() };
    (n > 0).then(|| format!("by {n} more pops{trusted}"))
}

/// The table of c2g against Hybrid A*: success, length over Hybrid A*'s where both solved,
/// times with and without the network's generation, expansions on the same problems.
fn versus_section(out: &EvalOutput, md: &mut String) {
    let rows = versus_hybrid(out);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "## c2g against Hybrid A*\n");
    let _ = writeln!(
        md,
        "The classical planner for a car-like robot, measured in the same run. Lengths are over \
         the problems that both solved (mean / Hybrid A*'s mean). Hybrid A*'s time includes its \
         per-workspace grid and per-goal Dijkstra; for c2g, *first query* adds the network's \
         generation for the workspace to the planning time, and *amortised* adds a {n:.0}th of \
         it (one workspace, {n:.0} queries). Speed-up is Hybrid A*'s median time over c2g's \
         median; expansions are per problem both solved (c2g's with a search, and Hybrid A*'s on \
         the same problems): c2g's count the nodes its search popped (with a network, the \
         search's deferred nodes too, costed when first popped and expanded only if popped \
         again); Hybrid A*'s the nodes it closed. Target for `+coarse`: length ≤ \
         {COARSE_LENGTH_TARGET} × Hybrid A*'s and at least {COARSE_SPEEDUP_TARGET}× faster \
         amortised.\n",
        n = AMORTISE_QUERIES
    );
    let _ = writeln!(
        md,
        "| suite | planner | success | Hybrid A* success | length / Hybrid A* | time median | generation | first query | amortised | Hybrid A* time | speed-up amortised | speed-up first query | expansions (c2g / Hybrid A*) | target |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let x = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.2}×"));
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {}/{} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.suite.as_str(),
            r.planner,
            r.successes,
            r.runs,
            r.hybrid_successes,
            r.runs,
            ratio(r.length_ratio),
            seconds(r.time_median_s),
            seconds(r.setup_median_s),
            seconds(r.first_query_median_s),
            seconds(r.amortised_median_s),
            seconds(r.hybrid_time_median_s),
            x(r.speedup_amortised),
            x(r.speedup_first_query),
            r.expansions.map_or_else(|| "–".into(), |(a, b)| format!("{a:.0} / {b:.0}")),
            match coarse_target_holds(r) {
                Some(true) => "holds",
                Some(false) => "**missed**",
                None => "",
            },
        );
    }
    let _ = writeln!(md);
}

/// The heuristic line across search weights (`EvalConfig::search_weights`): each weight's
/// length over the problems every weight solved and median time, for the network and the
/// RS oracle, and which network weights beat each oracle weight on both.
fn weight_section(out: &EvalOutput, md: &mut String) {
    let rows = weight_sweep(out);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "## The heuristic across search weights\n");
    let _ = writeln!(
        md,
        "The best-first search with the network and with the RS oracle as its heuristic, at \
         the profile's weight ({}) and at each of `eval.search_weights`: a higher weight \
         trusts the heuristic more and pops fewer nodes. Lengths are totals over the problems \
         every row of the suite solved, over the oracle's at the profile's weight. An oracle \
         weight is *beaten* where some network weight solved as many problems, is at most as \
         long and is faster at the median; where none is, the oracle reaches a length or a \
         time at that weight that no network weight matches. The medians are the suite \
         tables': where half a suite's problems are solved by the straight RS curve, which \
         both planners try first, the median can fall between those and the rest and tie \
         the two. The second time column is the median over the problems where that curve is \
         blocked alone, where there is something to search (the front figure's).\n",
        out.planner.search_weight
    );
    let _ = writeln!(
        md,
        "| suite | heuristic | weight | success | problems in the total | total length | / oracle at {} | time median | time median, RS curve blocked | beaten by |",
        out.planner.search_weight
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let beaten = if !r.oracle {
            String::new()
        } else if r.common == 0 {
            "–".into()
        } else if r.dominated_by.is_empty() {
            "**none**".into()
        } else {
            r.dominated_by.join(", ")
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {} |",
            r.suite.as_str(),
            if r.oracle { "RS oracle" } else { "network" },
            r.weight,
            r.successes,
            r.runs,
            r.common,
            if r.common > 0 { format!("{:.3} m", r.length) } else { "–".into() },
            r.length_ratio.map_or_else(|| "–".into(), |v| format!("{v:.4}")),
            seconds(r.time_median_s),
            seconds(r.time_median_searched_s),
            beaten,
        );
    }
    let _ = writeln!(md);
}

/// Writes `report.md` and `summary.json` into `dir` and returns their paths.
pub fn write_report(
    out: &EvalOutput,
    ctx: &ReportContext,
    dir: &Path,
) -> Result<(PathBuf, PathBuf), EvalError> {
    std::fs::create_dir_all(dir).map_err(|e| EvalError::io(dir, e))?;
    let heads = headlines(out);
    let mut md = String::new();
    let _ = writeln!(md, "# c2g evaluation report — profile `{}`\n", out.profile);
    let _ = writeln!(
        md,
        "Reproduces §VI of Huh, Lee and Isler, *Learning Continuous Cost-to-Go Functions for \
         Non-holonomic Systems* (IROS 2021): the c2g planner against the optimal Reeds-Shepp (RS) curve, \
         RRT and RRT*, on start/goal pairs and workspaces never seen in training. The paper's numbers \
         are shown next to ours; the paper timed its planner on a GPU and its baselines through OMPL's \
         Python bindings, we time everything on the CPU below.\n"
    );
    let _ = writeln!(md, "## Headline numbers\n");
    let _ = writeln!(md, "| what | ours | paper | target | holds |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for h in &heads {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            h.what,
            h.ours_text(),
            h.paper.map_or_else(String::new, |v| format!("{v}")),
            h.target,
            match h.pass {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "",
            }
        );
    }
    let _ = writeln!(md);

    let numbered = [
        (SuiteKind::FreeSpace, "Table I", "the paper's Figs. 8 and 11a"),
        (SuiteKind::FiveObstacles, "Table II", "Figs. 9 and 12a"),
        (SuiteKind::Cluttered, "Table III", "Figs. 10, 11b and 12b"),
        (SuiteKind::HardReversed, "Table IV a", "Fig. 13, bottom left"),
        (SuiteKind::HardParallel, "Table IV b", "Fig. 13, bottom right"),
        (SuiteKind::Parking, "Parking", "beyond the paper"),
        (SuiteKind::HeuristicFive, "Heuristic set a", "beyond the paper"),
        (SuiteKind::HeuristicCluttered, "Heuristic set b", "beyond the paper"),
    ];
    for (kind, table, paper) in numbered {
        let Some(s) = out.summaries.iter().find(|s| s.kind == kind) else { continue };
        let _ = writeln!(md, "## {table} — {} ({paper})\n", kind.title());
        suite_table(s, &mut md);
        let _ = writeln!(md);
    }

    versus_section(out, &mut md);
    weight_section(out, &mut md);

    let _ = writeln!(md, "## Planner variants across suites\n");
    // The heuristic line's sets run two searches only; their table is above.
    let summaries: Vec<_> = out.summaries.iter().filter(|s| !s.kind.is_heuristic_set()).collect();
    let mut labels: Vec<&str> = Vec::new();
    for s in &summaries {
        for p in &s.planners {
            if p.planner.starts_with("c2g") && !labels.contains(&p.planner.as_str()) {
                labels.push(&p.planner);
            }
        }
    }
    let _ = write!(md, "| variant |");
    for s in &summaries {
        let _ = write!(md, " {} success | length / ref |", s.kind.as_str());
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "|---|{}", "---|---|".repeat(summaries.len()));
    for l in labels {
        let _ = write!(md, "| {l} |");
        for s in &summaries {
            match s.planners.iter().find(|p| p.planner == l) {
                Some(p) => {
                    let _ = write!(md, " {} | {} |", pct(p.success_rate), ratio(p.length_ratio));
                }
                None => {
                    let _ = write!(md, " – | – |");
                }
            }
        }
        let _ = writeln!(md);
    }
    // What refining the `+search` and `+coarse` rows do, from the settings they ran with.
    let refine = refining(&out.planner)
        .map_or_else(String::new, |r| format!(", refining its first solution {r}"));
    let coarse = refining(&out.planner.clone().refined_coarse_first(1))
        .map_or_else(String::new, |r| format!("; both searches refine their first solution {r}"));
    // The shortcut pass's defaults, as the legend states them.
    let defaults = PlannerConfig::default();
    let (spacing, checks) = (defaults.shortcut_spacing_rho, defaults.shortcut_checks);
    let _ = writeln!(
        md,
        "\n`c2g-oracle` follows the exact obstacle-free RS distance (a check of the planner, not a \
         learned model); `-noexp` switches off the planner's analytic RS expansion every few \
         steps, so that the RS curve only finishes the path near the goal, as in the paper (without \
         it, a collision-free RS curve from the start ends the search at once, whatever the network \
         says); `+floor` raises the network's prediction to at least the RS distance; `-lb` \
         models have the lower-bound head, RS × (1 + softplus). `+search` (beyond the paper) \
         runs a weighted A* over the same controls from the start, the cost-to-go as its \
         heuristic (priority driven length + `search_weight` × c2g, 1.5 by default; exact RS \
         finish tried at every node; at most `eval.search_expansions` nodes{refine}), instead \
         of the greedy descent (with `eval.search_first = false` only where the descent stalls, \
         oscillates, hits the step cap or runs out of controls). `+coarse` (beyond the paper) \
         runs that search on a coarse lattice first (1ρ steps at 5 curvatures, K = 10) and the \
         fine-lattice `+search` only where it fails{coarse}. `Hybrid A*` is the planner crate's \
         classical Hybrid A* (`eval.hybrid_astar`, its defaults: 5 curvatures × 2 gears of \
         0.5ρ, closed cells of 0.25ρ × 5°, heuristic max(RS, holonomic distance on a 0.1ρ \
         grid)); its times include the per-workspace grid and the per-goal Dijkstra, which \
         the c2g rows' times do not include for the network (see the generation times under \
         each table). Every c2g and Hybrid A* trajectory then goes through the planners' \
         shortcut pass (beyond the paper): the shortest chain of its own arcs and \
         collision-free RS curves between waypoints along it, the poses where arcs meet and \
         the joints of equal parts no longer than `shortcut_spacing_rho` ({spacing}ρ by \
         default) that longer arcs are cut into (`shortcut_checks` candidate curves a \
         waypoint, {checks} by default; a variant with `shortcut_checks: 0` \
         keeps the trajectory as driven, as the paper's planner does).\n"
    );
    for v in &out.config.variants {
        let cost = match v.cost {
            EntryCost::Oracle => "the exact RS distance".to_string(),
            EntryCost::Network(on) => format!("the {} network", on.as_str()),
            EntryCost::Floored(on) => format!("the {} network floored by RS", on.as_str()),
            EntryCost::Classical => {
                "the classical Hybrid A* heuristic max(RS, holonomic distance), no network".into()
            }
            EntryCost::MaxClassical(on) => {
                format!("max(the {} network, the classical heuristic)", on.as_str())
            }
        };
        let search = if v.planner.search_expansions > 0 {
            format!(
                ", search {} at most {} expansions",
                if v.planner.search_first { "first," } else { "as fallback," },
                v.planner.search_expansions
            )
        } else {
            String::new()
        };
        let refine = refining(&v.planner)
            .filter(|_| v.planner.search_expansions > 0)
            .map_or_else(String::new, |r| format!(", refining its first solution {r}"));
        let own = v.planner.shortcut_spacing_rho;
        let driven = if v.planner.shortcut_checks == 0 {
            ", as driven (no shortcuts)".to_string()
        } else if own != spacing {
            format!(", its shortcuts with `shortcut_spacing_rho: {own}`")
        } else {
            String::new()
        };
        let _ = writeln!(
            md,
            "- `{}` (the profile's `eval.variants`): follows {cost}{search}{refine}{driven}.",
            v.label
        );
    }
    if !out.config.variants.is_empty() {
        let _ = writeln!(md);
    }

    if !ctx.training.is_empty() {
        let _ = writeln!(md, "## Training\n");
        let _ = writeln!(
            md,
            "| model | steps | stopped | seconds | s/step | val loss first → best | median rel. error (all / hard / near) | p90 rel. error |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
        let e = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.3e}"));
        for t in &ctx.training {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.1} | {:.3} | {} → {} | {} | {} |",
                t.model,
                t.steps,
                t.stop,
                t.seconds,
                t.seconds_per_step,
                e(t.val_loss.0),
                e(t.val_loss.1),
                t.median_rel.map_or_else(
                    || "–".into(),
                    |(a, h, n)| format!("{} / {} / {}", fpct(a), fpct(h), fpct(n))
                ),
                t.p90_rel.map_or_else(|| "–".into(), fpct),
            );
        }
        let _ = writeln!(
            md,
            "\nErrors are the network's predictions against the dataset's costs on the held-out \
             workspaces of its own dataset (hard: cost above 1.5 × the Euclidean distance; near: \
             closer than 2 ρ).\n"
        );
        detour_section(&mut md, &ctx.training);
    }

    let _ = writeln!(md, "## Figures\n");
    for f in &ctx.figures {
        let png = rel(&f.files.png, dir);
        let svg = rel(&f.files.svg, dir);
        let _ =
            writeln!(md, "### {}\n\n![{}]({png})\n\n{} ([SVG]({svg}))\n", f.id, f.id, f.caption);
    }

    let _ = writeln!(md, "## Setup\n");
    let c = &out.config;
    let _ = writeln!(
        md,
        "- Suites: {} free-space problems, {} on boxes5, {} cluttered workspaces × {} problems, {} of each hard kind; start/goal at least {} ρ apart.",
        c.free_problems,
        c.five_obstacle_problems,
        c.cluttered_workspaces,
        c.problems_per_workspace,
        c.hard_problems,
        c.min_separation_rho
    );
    let _ = writeln!(
        md,
        "- RRT: goal bias {}, max extension {} m, budget {:?}; RRT*: goal bias {}, budget {:?}.",
        c.rrt.goal_bias, c.rrt.max_extension, c.rrt.budget, c.rrt_star.goal_bias, c.rrt_star.budget
    );
    let _ = writeln!(md, "- ρ = {} m; models: {}.", out.rho, {
        let v: Vec<String> = out
            .models
            .iter()
            .map(|m| {
                format!(
                    "`{}` ({:?}{})",
                    m.label,
                    m.trained_on,
                    if m.lower_bound_head { ", lower-bound head" } else { "" }
                )
            })
            .collect();
        if v.is_empty() { "none (only model-free planners ran)".to_string() } else { v.join(", ") }
    });
    let _ = writeln!(
        md,
        "- Seeds: profile seed {}, eval seed {}; each problem's seed is SplitMix64(eval seed, suite, index), each run's seed SplitMix64(eval seed, `run/<suite>/<planner>`, problem index); cluttered workspaces skip every generator seed the training and validation sets used.",
        ctx.profile_seed, c.seed
    );
    let _ = writeln!(
        md,
        "- Machine: {} ({} logical cores, {}); {} worker threads, each run timed on its own thread; the runs took {:.1} s of wall time.",
        out.machine.cpu, out.machine.cores, out.machine.os, out.threads, out.wall_s
    );
    let most = out.records.iter().filter_map(|r| r.timing_runs).max();
    let _ = writeln!(md, "- {}", timing_note(most, c.timing_budget_s));
    for n in &ctx.notes {
        let _ = writeln!(md, "- {n}");
    }
    if !ctx.stages.is_empty() {
        let _ =
            writeln!(md, "\n### Pipeline timings\n\n| stage | seconds | this run |\n|---|---|---|");
        let mut total = 0.0;
        for s in &ctx.stages {
            total += s.seconds;
            let _ = writeln!(
                md,
                "| {} | {:.1} | {} |",
                s.stage,
                s.seconds,
                if s.skipped { "up to date, skipped" } else { "ran" }
            );
        }
        let _ = writeln!(md, "| total | {total:.1} | |");
    }
    let _ = writeln!(
        md,
        "\n### Profile (`{}`)\n\n```ron\n{}\n```",
        ctx.profile_origin,
        ctx.profile_text.trim_end()
    );
    let _ = writeln!(
        md,
        "\n### c2g planner settings\n\n```ron\n{}\n```",
        ron::ser::to_string_pretty(&out.planner, ron::ser::PrettyConfig::default())
            .unwrap_or_default()
    );
    let _ = writeln!(
        md,
        "\nEvery problem is in `eval/problems/<suite>/` and every run's result in `eval/results/<suite>/` \
         (JSON, the schema of `shared/reference/problems/README.md`), so an external planner can be run on the same problems."
    );

    let report = dir.join(REPORT_FILE);
    std::fs::write(&report, md).map_err(|e| EvalError::io(&report, e))?;
    let summary = ReportSummary {
        profile: out.profile.clone(),
        headlines: heads,
        suites: out.summaries.clone(),
    };
    let sp = dir.join(SUMMARY_FILE);
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| EvalError::Json { path: sp.clone(), source: e })?;
    std::fs::write(&sp, text).map_err(|e| EvalError::io(&sp, e))?;
    Ok((report, sp))
}

/// How the report's times were taken: `most` is the largest number of timing runs any
/// record was timed over (`None`: records written before timing runs existed).
fn timing_note(most: Option<u32>, budget_s: f64) -> String {
    match most {
        None | Some(0 | 1) => "Times: each run timed once.".to_string(),
        Some(runs) => format!(
            "Times: RRT and RRT* timed once (they plan against a wall-clock budget); every \
             other planner run up to {runs} times from scratch, no run started after {}, \
             each planning the same path, and its fastest run's time kept.",
            seconds(Some(budget_s))
        ),
    }
}

#[cfg(test)]
mod tests {
    use planner::PlannerConfig;

    use super::{Headline, refining, timing_note};

    #[test]
    fn the_legend_says_how_times_were_taken_from_the_records() {
        // Records from before timing runs, or all timed once, say so; otherwise the most.
        assert_eq!(timing_note(None, 0.05), "Times: each run timed once.");
        assert_eq!(timing_note(Some(1), 0.05), "Times: each run timed once.");
        let five = timing_note(Some(5), 0.05);
        assert!(five.contains("up to 5 times") && five.contains("after 50.0 ms"), "{five}");
        assert!(timing_note(Some(3), 0.0002).contains("after 200 µs"));
    }

    #[test]
    fn the_legend_says_how_a_search_refines() {
        // Unrefined by default; the coarse-to-fine preset refines; a trust is named.
        assert_eq!(refining(&PlannerConfig::default()), None);
        let coarse = PlannerConfig::default().refined_coarse_first(1);
        assert_eq!(refining(&coarse).as_deref(), Some("by 32 more pops"));
        let trusted =
            PlannerConfig { search_refine: 8, search_refine_trust: 0.25, ..Default::default() };
        assert_eq!(refining(&trusted).as_deref(), Some("by 8 more pops, trust 0.25"));
    }

    #[test]
    fn headline_values_keep_three_significant_digits() {
        let h = |ours| Headline {
            what: String::new(),
            ours,
            paper: None,
            target: String::new(),
            pass: None,
        };
        let cases = [
            (Some(1.002_3), "1.0023"),
            (Some(3.364_51), "3.3645"),
            (Some(0.000_230_4), "0.000230"),
            (Some(0.002_04), "0.00204"),
            (Some(-0.130_5), "-0.1305"),
            (Some(0.0), "0.0000"),
            (Some(1e-30), "0.000000000000"),
            (Some(f64::NAN), "NaN"),
            (None, "–"),
        ];
        for (v, text) in cases {
            assert_eq!(h(v).ours_text(), text, "{v:?}");
        }
    }
}
