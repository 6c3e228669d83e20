//! Triplets as dataset rows and back, the triplet invariants `verify` checks, and the ratio
//! histograms written next to each dataset.

use dataset_io::{Dataset, TripletCheck, WorkspaceEntry};
use rs_curves::{Pose, ReedsShepp};
use std::path::Path;
use tree_sampler::{Histogram, SampleKind, Triplet};
use world::CollisionChecker;

use crate::error::{Result, RunError};
use crate::layout::HISTOGRAM_FILE;

/// A triplet as a dataset row `(x0, y0, θ0, x1, y1, θ1)`; the cost and kind are stored in
/// their own columns.
#[must_use]
pub fn triplet_row(t: &Triplet) -> [f64; 6] {
    [t.s.x, t.s.y, t.s.theta, t.t.x, t.t.y, t.t.theta]
}

/// A dataset row with its cost and sample-kind code as a triplet.
///
/// # Errors
/// [`RunError::UnknownSampleKind`] for a code tree-sampler does not define.
pub fn row_triplet(pair: &[f64; 6], cost: f64, kind: u8) -> Result<Triplet> {
    let kind = SampleKind::from_code(kind).ok_or(RunError::UnknownSampleKind { code: kind })?;
    let [x0, y0, t0, x1, y1, t1] = *pair;
    Ok(Triplet {
        s: Pose { x: x0, y: y0, theta: t0 },
        t: Pose { x: x1, y: y1, theta: t1 },
        cost,
        kind,
    })
}

/// tree-sampler's invariants on every stored triplet: finite, cost at least the obstacle-free
/// Reeds-Shepp length, both poses collision-free, known sample kind.
#[derive(Debug, Clone, Copy, Default)]
pub struct TreeInvariants;

impl TripletCheck for TreeInvariants {
    type Prepared = (ReedsShepp, CollisionChecker);
    type Error = RunError;

    fn prepare(&self, entry: &WorkspaceEntry) -> Result<Self::Prepared> {
        let rs = ReedsShepp::new(entry.rho)?;
        let checker = CollisionChecker::new(&entry.workspace, entry.rho)?;
        Ok((rs, checker))
    }

    fn check(
        &self,
        (rs, checker): &Self::Prepared,
        pair: &[f64; 6],
        cost: f64,
        kind: u8,
    ) -> Result<()> {
        let t = row_triplet(pair, cost, kind)?;
        Ok(tree_sampler::check_triplet(rs, checker, &t)?)
    }
}

/// Reads a complete dataset back and writes its ratio histogram (`ratio_histogram.csv`,
/// tree-sampler's `lo,hi,count` format, with the profile's `bins`) next to its manifest.
///
/// # Errors
/// The dataset's read errors, an unknown sample kind, or the write's IO error.
pub fn write_histogram(dir: &Path, bins: &[f64]) -> Result<Histogram> {
    let ds = Dataset::open(dir)?;
    let mut total = Histogram::new(bins);
    for k in 0..ds.num_shards() {
        let s = ds.read_shard(k)?;
        let mut triplets = Vec::with_capacity(s.len());
        for ((pair, &cost), &kind) in s.pairs.iter().zip(&s.costs).zip(&s.kind) {
            triplets.push(
                row_triplet(pair, cost, kind).map_err(|e| e.context(dir.display().to_string()))?,
            );
        }
        let h = tree_sampler::ratio_histogram(&triplets, bins);
        total.below += h.below;
        total.above += h.above;
        for (a, b) in total.counts.iter_mut().zip(&h.counts) {
            *a += b;
        }
    }
    let path = dir.join(HISTOGRAM_FILE);
    std::fs::write(&path, total.to_csv()).map_err(|e| RunError::io(&path, e))?;
    Ok(total)
}

/// Reads a `ratio_histogram.csv` (`lo,hi,count`, the first and last rows open-ended) into the
/// bin edges and counts of its finite bins.
///
/// # Errors
/// [`RunError::Io`], or [`RunError::BadHistogram`] naming the line.
pub fn read_histogram(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| RunError::io(path, e))?;
    let mut edges = Vec::new();
    let mut counts = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let bad = |reason: String| RunError::BadHistogram {
            path: path.to_path_buf(),
            line: i + 1,
            reason,
        };
        let f: Vec<&str> = line.split(',').collect();
        let [lo, hi, c] = f.as_slice() else {
            return Err(bad(format!("expected lo,hi,count, found {line:?}")));
        };
        let parse = |s: &str| -> Result<f64> {
            s.trim().parse::<f64>().map_err(|_| bad(format!("bad number {s:?}")))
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

/// The two training histograms side by side, as fractions.
#[must_use]
pub fn histogram_table(adaptive: &Histogram, uniform: &Histogram) -> String {
    let frac = |c: u64, h: &Histogram| c as f64 / h.total().max(1) as f64;
    let mut s = String::from("  ratio cost/euclidean   adaptive   uniform\n");
    let mut line = |label: String, a: u64, u: u64| {
        s.push_str(&format!(
            "  {label:<20} {:>9.4} {:>9.4}\n",
            frac(a, adaptive),
            frac(u, uniform)
        ));
    };
    line(
        format!("< {}", adaptive.edges.first().copied().unwrap_or(0.0)),
        adaptive.below,
        uniform.below,
    );
    for (i, w) in adaptive.edges.windows(2).enumerate() {
        if let ([lo, hi], Some(a), Some(u)) = (w, adaptive.counts.get(i), uniform.counts.get(i)) {
            line(format!("[{lo:.2}, {hi:.2})"), *a, *u);
        }
    }
    line(
        format!(">= {}", adaptive.edges.last().copied().unwrap_or(0.0)),
        adaptive.above,
        uniform.above,
    );
    s.push_str(&format!(
        "  peak/mean            {:>9.2} {:>9.2}\n",
        adaptive.peak_to_mean(),
        uniform.peak_to_mean()
    ));
    s
}
