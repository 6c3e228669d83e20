//! Metrics of one planner over one suite: success rate, normalised length, time quantiles,
//! gear switches.

use serde::{Deserialize, Serialize};

/// What one planner run produced, reduced to the numbers the metrics need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Whether the planner reached the goal with a collision-free path.
    pub success: bool,
    /// Path length in metres (meaningful only on success).
    pub length: f64,
    /// Wall-clock planning time in seconds, measured on the run's own thread.
    pub time_s: f64,
    /// Number of gear switches along the path (meaningful only on success).
    pub gear_switches: u32,
    /// Seconds of per-workspace setup before planning, not in `time_s` (0 when none).
    pub setup_s: f64,
    /// Node expansions of a search that found the path, for the planners that search.
    pub expansions: Option<u64>,
    /// Seconds of the per-goal precompute inside `time_s`, for the planners that have one.
    pub precompute_s: Option<f64>,
}

/// Queries per workspace over which a per-workspace setup (the network's generation) is
/// amortised in [`PlannerSummary::amortised_median_s`].
pub const AMORTISE_QUERIES: f64 = 10.0;

impl Outcome {
    /// A run that did not happen or failed at once (length and time NaN).
    pub const MISSING: Outcome = Outcome {
        success: false,
        length: f64::NAN,
        time_s: f64::NAN,
        gear_switches: 0,
        setup_s: 0.0,
        expansions: None,
        precompute_s: None,
    };

    /// A solved run of `length` metres in `time_s` seconds and nothing else measured.
    #[must_use]
    pub fn solved(length: f64, time_s: f64) -> Outcome {
        Outcome { success: true, length, time_s, ..Outcome::MISSING }
    }
}

/// The metrics of one planner over one suite.
///
/// Lengths are normalised as the paper does: the mean length of this planner divided by the
/// mean length of the reference planner (optimal Reeds-Shepp in free space, RRT* in
/// clutter), both over the problems that the two solved. The per-problem median ratio is kept
/// as well, since a mean of lengths weighs long problems more.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerSummary {
    /// The planner's label.
    pub planner: String,
    /// Problems attempted.
    pub runs: usize,
    /// Problems solved.
    pub successes: usize,
    /// `successes / runs` (0 when there were no runs).
    pub success_rate: f64,
    /// Mean length over the solved problems (`None` when none).
    pub mean_length: Option<f64>,
    /// The label of the reference planner, if any.
    pub reference: Option<String>,
    /// Problems solved by both this planner and the reference.
    pub compared: usize,
    /// Mean length over the compared problems divided by the reference's mean over them.
    pub length_ratio: Option<f64>,
    /// Median over the compared problems of length / reference length.
    pub length_ratio_median: Option<f64>,
    /// Mean length over the problems this planner and RRT both solved divided by RRT's mean
    /// there (the paper's "46 % shorter than RRT" is 0.54); filled in by the suite summary.
    pub length_vs_rrt: Option<f64>,
    /// Mean over the solved problems of length / free-space RS distance (≥ 1 for a valid path).
    pub lower_bound_ratio: Option<f64>,
    /// Median planning time over all runs, seconds (`None` without runs).
    pub time_median_s: Option<f64>,
    /// 90th percentile of the planning time over all runs, seconds.
    pub time_p90_s: Option<f64>,
    /// Mean planning time over all runs, seconds.
    pub time_mean_s: Option<f64>,
    /// Mean number of gear switches over the solved problems (`None` when none).
    pub gear_switches_mean: Option<f64>,
    /// Mean node expansions per solved problem, for the planners that search.
    #[serde(default)]
    pub expansions_mean: Option<f64>,
    /// Median per-goal precompute time, seconds (inside the planning time), where there is
    /// one.
    #[serde(default)]
    pub precompute_median_s: Option<f64>,
    /// Median per-workspace setup time (the network's generation, the heuristic's grid),
    /// seconds, outside the planning time; `None` for planners without one.
    #[serde(default)]
    pub setup_median_s: Option<f64>,
    /// Median over all runs of setup + planning time: the first query in a new workspace.
    #[serde(default)]
    pub first_query_median_s: Option<f64>,
    /// Median over all runs of planning time + setup / [`AMORTISE_QUERIES`]: a query when
    /// the workspace's setup is shared by that many.
    #[serde(default)]
    pub amortised_median_s: Option<f64>,
}

/// The `q`-quantile (0 ≤ q ≤ 1) of `values` with linear interpolation between order
/// statistics; `NaN` for an empty slice. NaN values are ignored.
#[must_use]
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let q = q.clamp(0.0, 1.0);
    let pos = q * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    let frac = pos - lo as f64;
    match (v.get(lo), v.get(hi)) {
        (Some(a), Some(b)) => a + (b - a) * frac,
        _ => f64::NAN,
    }
}

/// Resamples of [`ratio_interval`].
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// A percentile-bootstrap interval of `Σ a / Σ b` over paired values `(a, b)` (one pair a
/// problem): the pairs are drawn with replacement `resamples` times, from a ChaCha stream
/// seeded with `seed`, and the interval is the `(1 − level) / 2` and `(1 + level) / 2`
/// quantiles of the resampled ratios. It says how far the ratio could move had other
/// problems of the same kind been drawn; a ratio of totals over a few problems can rest on
/// one of them. The same pairs and seed give the same bits.
///
/// Pairs with a side that is not finite and positive (a problem whose start is its goal)
/// are left out. `None` without pairs left, without resamples, or for a level outside
/// `(0, 1)`.
#[must_use]
pub fn ratio_interval(
    pairs: &[(f64, f64)],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Option<[f64; 2]> {
    use rand::{Rng, SeedableRng};
    let positive = |x: f64| x.is_finite() && x > 0.0;
    let pairs: Vec<(f64, f64)> =
        pairs.iter().copied().filter(|&(a, b)| positive(a) && positive(b)).collect();
    if pairs.is_empty() || resamples == 0 || !(level > 0.0 && level < 1.0) {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let ratios: Vec<f64> = (0..resamples)
        .map(|_| {
            let (mut a, mut b) = (0.0, 0.0);
            for _ in 0..pairs.len() {
                let (x, y) =
                    pairs.get(rng.random_range(0..pairs.len())).copied().unwrap_or((0.0, 1.0));
                a += x;
                b += y;
            }
            a / b
        })
        .collect();
    Some([quantile(&ratios, (1.0 - level) / 2.0), quantile(&ratios, (1.0 + level) / 2.0)])
}

/// The arithmetic mean; `NaN` for an empty slice.
#[must_use]
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() { f64::NAN } else { values.iter().sum::<f64>() / values.len() as f64 }
}

/// `Some(x)` for a finite `x`, else `None` (JSON has no NaN).
#[must_use]
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Summarises one planner's outcomes over a suite.
///
/// `runs[i]` is the outcome on problem `i`; `reference`, when given, is `(label, outcomes)`
/// of the reference planner on the same problems (same indices); `lower_bounds[i]`, when not
/// empty, is the free-space RS distance of problem `i`.
#[must_use]
pub fn summarize(
    planner: &str,
    runs: &[Outcome],
    reference: Option<(&str, &[Outcome])>,
    lower_bounds: &[f64],
) -> PlannerSummary {
    let solved: Vec<&Outcome> = runs.iter().filter(|o| o.success).collect();
    let lengths: Vec<f64> = solved.iter().map(|o| o.length).collect();
    let times: Vec<f64> = runs.iter().map(|o| o.time_s).filter(|t| t.is_finite()).collect();
    let gears: Vec<f64> = solved.iter().map(|o| f64::from(o.gear_switches)).collect();
    let expansions: Vec<f64> =
        solved.iter().filter_map(|o| o.expansions).map(|e| e as f64).collect();
    let precompute: Vec<f64> = runs.iter().filter_map(|o| o.precompute_s).collect();
    let setups: Vec<f64> = runs.iter().map(|o| o.setup_s).filter(|t| *t > 0.0).collect();
    let timed = runs.iter().filter(|o| o.time_s.is_finite());
    let first: Vec<f64> = timed.clone().map(|o| o.time_s + o.setup_s).collect();
    let amortised: Vec<f64> = timed.map(|o| o.time_s + o.setup_s / AMORTISE_QUERIES).collect();

    let (mut ours, mut theirs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    if let Some((_, refs)) = reference {
        for (a, b) in runs.iter().zip(refs) {
            if a.success && b.success && b.length > 0.0 {
                ours.push(a.length);
                theirs.push(b.length);
                ratios.push(a.length / b.length);
            }
        }
    }
    let length_ratio = (!ours.is_empty()).then(|| mean(&ours) / mean(&theirs));
    let length_ratio_median = (!ratios.is_empty()).then(|| quantile(&ratios, 0.5));

    let lb: Vec<f64> = runs
        .iter()
        .zip(lower_bounds)
        .filter(|(o, lb)| o.success && **lb > 0.0)
        .map(|(o, lb)| o.length / lb)
        .collect();

    PlannerSummary {
        planner: planner.to_string(),
        runs: runs.len(),
        successes: solved.len(),
        success_rate: if runs.is_empty() { 0.0 } else { solved.len() as f64 / runs.len() as f64 },
        mean_length: finite(mean(&lengths)),
        reference: reference.map(|(label, _)| label.to_string()),
        compared: ours.len(),
        length_ratio,
        length_ratio_median,
        length_vs_rrt: None,
        lower_bound_ratio: (!lb.is_empty()).then(|| mean(&lb)),
        time_median_s: finite(quantile(&times, 0.5)),
        time_p90_s: finite(quantile(&times, 0.9)),
        time_mean_s: finite(mean(&times)),
        gear_switches_mean: finite(mean(&gears)),
        expansions_mean: finite(mean(&expansions)),
        precompute_median_s: finite(quantile(&precompute, 0.5)),
        setup_median_s: finite(quantile(&setups, 0.5)),
        first_query_median_s: finite(quantile(&first, 0.5)),
        amortised_median_s: finite(quantile(&amortised, 0.5)),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn ok(length: f64, time_s: f64) -> Outcome {
        Outcome { gear_switches: 1, ..Outcome::solved(length, time_s) }
    }

    fn fail(time_s: f64) -> Outcome {
        Outcome { time_s, ..Outcome::MISSING }
    }

    #[test]
    fn ratio_intervals_hold_the_ratio_and_narrow_with_more_pairs() {
        // Pairs whose ratios scatter around 1.01.
        let pairs: Vec<(f64, f64)> =
            (0..64).map(|i| (5.0 * (1.01 + 0.02 * ((i % 7) as f64 - 3.0) / 3.0), 5.0)).collect();
        let total = pairs.iter().map(|p| p.0).sum::<f64>() / pairs.iter().map(|p| p.1).sum::<f64>();
        let [lo, hi] = ratio_interval(&pairs, BOOTSTRAP_RESAMPLES, 0.95, 7).unwrap();
        assert!(lo < total && total < hi, "{lo} {total} {hi}");
        assert!(lo > 1.0, "64 pairs all near 1.01 are longer for sure: {lo}");
        let [lo4, hi4] = ratio_interval(&pairs[..4], BOOTSTRAP_RESAMPLES, 0.95, 7).unwrap();
        assert!(hi4 - lo4 > hi - lo, "4 pairs give a wider interval than 64");
        // Deterministic, and a one-pair ratio has no spread.
        assert_eq!(ratio_interval(&pairs, 500, 0.9, 3), ratio_interval(&pairs, 500, 0.9, 3));
        assert_eq!(ratio_interval(&[(2.0, 4.0)], 100, 0.95, 1), Some([0.5, 0.5]));
        // One problem far longer than the rest: the interval reaches far above the others.
        let mut skewed = vec![(5.0, 5.0); 15];
        skewed.push((6.0, 5.0));
        let [lo, hi] = ratio_interval(&skewed, BOOTSTRAP_RESAMPLES, 0.95, 7).unwrap();
        assert!((lo - 1.0).abs() < 1e-12 && hi > 1.02, "{lo} {hi}");
        // Refusals.
        assert_eq!(ratio_interval(&[], 100, 0.95, 1), None);
        assert_eq!(ratio_interval(&pairs, 0, 0.95, 1), None);
        assert_eq!(ratio_interval(&pairs, 100, 1.0, 1), None);
        assert_eq!(ratio_interval(&[(1.0, 0.0)], 100, 0.95, 1), None);
        assert_eq!(ratio_interval(&[(f64::NAN, 1.0)], 100, 0.95, 1), None);
        // A pair with nothing to compare is left out, not the whole interval.
        assert_eq!(ratio_interval(&[(2.0, 4.0), (0.0, 0.0)], 100, 0.95, 1), Some([0.5, 0.5]));
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [4.0, 1.0, 3.0, 2.0, 5.0];
        for (q, want) in [(0.0, 1.0), (0.5, 3.0), (0.9, 4.6), (1.0, 5.0), (0.25, 2.0)] {
            assert!((quantile(&v, q) - want).abs() < 1e-12, "q = {q}");
        }
        assert!(quantile(&[], 0.5).is_nan());
        assert_eq!(quantile(&[f64::NAN, 2.0], 0.5), 2.0);
    }

    #[test]
    fn ratio_uses_only_problems_both_solved() {
        let ours = [ok(11.0, 0.1), ok(22.0, 0.2), fail(0.3), ok(5.0, 0.4)];
        let refs = [ok(10.0, 1.0), ok(20.0, 1.0), ok(30.0, 1.0), fail(1.0)];
        let s = summarize("c2g", &ours, Some(("RRT*", &refs)), &[10.0, 20.0, 25.0, 5.0]);
        assert_eq!((s.runs, s.successes, s.compared), (4, 3, 2));
        assert!((s.success_rate - 0.75).abs() < 1e-12);
        assert!((s.length_ratio.unwrap() - 33.0 / 30.0).abs() < 1e-12);
        assert!((s.length_ratio_median.unwrap() - 1.1).abs() < 1e-12);
        assert!((s.lower_bound_ratio.unwrap() - (1.1 + 1.1 + 1.0) / 3.0).abs() < 1e-12);
        assert!((s.time_median_s.unwrap() - 0.25).abs() < 1e-12);
        assert!((s.gear_switches_mean.unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn empty_and_unsolved_suites_give_nan_not_panic() {
        let s = summarize("x", &[], None, &[]);
        assert_eq!(s.success_rate, 0.0);
        assert!(s.mean_length.is_none() && s.time_median_s.is_none());
        let s = summarize("x", &[fail(1.0)], Some(("r", &[fail(1.0)])), &[3.0]);
        assert_eq!(s.length_ratio, None);
        assert_eq!(s.lower_bound_ratio, None);
    }
}
