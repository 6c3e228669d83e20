//! Medians over seeds of anytime planning runs: iterations per second, first-solution time
//! and length, and the best length at chosen checkpoints (the boxes5 figures).

use serde::{Deserialize, Serialize};

use crate::planner::PlanOutcome;

/// One seed's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedFigures {
    /// The seed.
    pub seed: u64,
    /// Iterations done.
    pub iterations: u64,
    /// Seconds spent.
    pub elapsed_s: f64,
    /// Iterations per second.
    pub iterations_per_s: f64,
    /// When the first solution was found.
    pub first_solution_s: Option<f64>,
    /// Its length.
    pub first_length: Option<f64>,
    /// Best length at each checkpoint (`None`: nothing found by then).
    pub length_at: Vec<Option<f64>>,
    /// Best length at the end.
    pub final_length: Option<f64>,
}

impl SeedFigures {
    /// The figures of one run.
    #[must_use]
    pub fn of(seed: u64, outcome: &PlanOutcome, checkpoints_s: &[f64]) -> SeedFigures {
        let first = outcome.first_solution();
        SeedFigures {
            seed,
            iterations: outcome.iterations,
            elapsed_s: outcome.elapsed_s,
            iterations_per_s: outcome.iterations_per_s(),
            first_solution_s: first.map(|f| f.time_s),
            first_length: first.map(|f| f.cost),
            length_at: checkpoints_s.iter().map(|&t| outcome.cost_at(t)).collect(),
            final_length: outcome.solution.as_ref().map(|s| s.length()),
        }
    }
}

/// Medians over seeds; a seed with no value counts as +∞, so a median is `None` when half
/// or more of the seeds found nothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnytimeSummary {
    /// Planner name.
    pub planner: String,
    /// Seeds run.
    pub seeds: usize,
    /// Seeds that found a solution.
    pub successes: usize,
    /// Median iterations per second.
    pub median_iterations_per_s: f64,
    /// Median first-solution time.
    pub median_first_solution_s: Option<f64>,
    /// Median first-solution length.
    pub median_first_length: Option<f64>,
    /// The checkpoints, seconds.
    pub checkpoints_s: Vec<f64>,
    /// Median best length at each checkpoint.
    pub median_length_at: Vec<Option<f64>>,
    /// Median final length.
    pub median_final_length: Option<f64>,
    /// The per-seed figures.
    pub runs: Vec<SeedFigures>,
}

/// The median of values where `None` counts as +∞ (lower median for an even count).
#[must_use]
pub fn median_of(values: impl IntoIterator<Item = Option<f64>>) -> Option<f64> {
    let mut v: Vec<f64> = values.into_iter().map(|x| x.unwrap_or(f64::INFINITY)).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let m = if n % 2 == 1 {
        v.get(n / 2).copied()?
    } else {
        let (a, b) = (v.get(n / 2 - 1).copied()?, v.get(n / 2).copied()?);
        if b.is_finite() { 0.5 * (a + b) } else { b }
    };
    m.is_finite().then_some(m)
}

impl AnytimeSummary {
    /// Summarises per-seed figures taken at `checkpoints_s`.
    #[must_use]
    pub fn new(planner: &str, checkpoints_s: &[f64], runs: Vec<SeedFigures>) -> AnytimeSummary {
        AnytimeSummary {
            planner: planner.to_string(),
            seeds: runs.len(),
            successes: runs.iter().filter(|r| r.final_length.is_some()).count(),
            median_iterations_per_s: median_of(runs.iter().map(|r| Some(r.iterations_per_s)))
                .unwrap_or(0.0),
            median_first_solution_s: median_of(runs.iter().map(|r| r.first_solution_s)),
            median_first_length: median_of(runs.iter().map(|r| r.first_length)),
            checkpoints_s: checkpoints_s.to_vec(),
            median_length_at: (0..checkpoints_s.len())
                .map(|i| median_of(runs.iter().map(|r| r.length_at.get(i).copied().flatten())))
                .collect(),
            median_final_length: median_of(runs.iter().map(|r| r.final_length)),
            runs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_counts_missing_values_as_infinite() {
        assert_eq!(median_of([Some(3.0), Some(1.0), Some(2.0)]), Some(2.0));
        assert_eq!(median_of([Some(3.0), Some(1.0), Some(2.0), Some(10.0)]), Some(2.5));
        assert_eq!(median_of([Some(1.0), None, None]), None);
        assert_eq!(median_of([Some(1.0), Some(2.0), None]), Some(2.0));
        assert_eq!(median_of([]), None);
    }
}
