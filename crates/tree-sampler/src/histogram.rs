//! The histogram of the ratio of cost to Euclidean distance over a set of triplets (the
//! paper's Fig. 7), and its CSV text.

use serde::{Deserialize, Serialize};

use crate::samples::Triplet;

/// Counts of values in consecutive half-open bins `[edges[i], edges[i + 1])`, plus the
/// values below the first edge and at or above the last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bin edges, increasing.
    pub edges: Vec<f64>,
    /// `counts[i]` counts values in `[edges[i], edges[i + 1])`; `edges.len() - 1` entries.
    pub counts: Vec<u64>,
    /// Values below `edges[0]` (and NaN).
    pub below: u64,
    /// Values at or above the last edge (and +∞).
    pub above: u64,
}

/// Which slot `value` falls in: 0 below the first edge, `edges.len()` at or above the last,
/// `i + 1` for bin `i`.
pub(crate) fn slot(edges: &[f64], value: f64) -> usize {
    if value.is_nan() {
        return 0;
    }
    edges.partition_point(|&e| e <= value)
}

impl Histogram {
    /// An empty histogram over `edges`.
    #[must_use]
    pub fn new(edges: &[f64]) -> Histogram {
        Histogram {
            edges: edges.to_vec(),
            counts: vec![0; edges.len().saturating_sub(1)],
            below: 0,
            above: 0,
        }
    }

    /// Counts one value.
    pub fn add(&mut self, value: f64) {
        let s = slot(&self.edges, value);
        if s == 0 {
            self.below += 1;
        } else if s >= self.edges.len() {
            self.above += 1;
        } else if let Some(c) = self.counts.get_mut(s - 1) {
            *c += 1;
        }
    }

    /// All counted values.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.below + self.above + self.counts.iter().sum::<u64>()
    }

    /// The largest count of any slot divided by the mean count over the slots that are not
    /// empty: 1 for a perfectly flat histogram, large when one bin dominates.
    #[must_use]
    pub fn peak_to_mean(&self) -> f64 {
        let all: Vec<u64> = std::iter::once(self.below)
            .chain(self.counts.iter().copied())
            .chain(std::iter::once(self.above))
            .collect();
        let nonzero: Vec<u64> = all.into_iter().filter(|&c| c > 0).collect();
        if nonzero.is_empty() {
            return 0.0;
        }
        let mean = nonzero.iter().sum::<u64>() as f64 / nonzero.len() as f64;
        nonzero.iter().copied().max().unwrap_or(0) as f64 / mean
    }

    /// CSV text with header `lo,hi,count`: one row for the values below the first edge
    /// (`lo = -inf`), one per bin, one for the values at or above the last edge (`hi = inf`).
    #[must_use]
    pub fn to_csv(&self) -> String {
        let mut out = String::from("lo,hi,count\n");
        let first = self.edges.first().copied().unwrap_or(f64::INFINITY);
        let last = self.edges.last().copied().unwrap_or(f64::NEG_INFINITY);
        out.push_str(&format!("-inf,{first},{}\n", self.below));
        for (w, c) in self.edges.windows(2).zip(&self.counts) {
            if let [lo, hi] = w {
                out.push_str(&format!("{lo},{hi},{c}\n"));
            }
        }
        out.push_str(&format!("{last},inf,{}\n", self.above));
        out
    }
}

/// The histogram of `cost / euclidean(s, t)` over `triplets` on the bin edges `bins`
/// (pairs at the same position have an infinite ratio and land above the last edge).
#[must_use]
pub fn ratio_histogram(triplets: &[Triplet], bins: &[f64]) -> Histogram {
    let mut h = Histogram::new(bins);
    for t in triplets {
        h.add(t.ratio());
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_land_in_the_right_slots() {
        let mut h = Histogram::new(&[1.0, 1.5, 2.0]);
        for v in [0.5, 1.0, 1.2, 1.5, 1.99, 2.0, f64::INFINITY, f64::NAN] {
            h.add(v);
        }
        assert_eq!((h.below, h.counts.clone(), h.above), (2, vec![2, 2], 2));
        assert_eq!(h.total(), 8);
        assert_eq!(h.to_csv(), "lo,hi,count\n-inf,1,2\n1,1.5,2\n1.5,2,2\n2,inf,2\n");
        assert!((h.peak_to_mean() - 1.0).abs() < 1e-12);
    }
}
