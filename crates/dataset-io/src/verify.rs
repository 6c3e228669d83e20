//! `verify`: reads every shard of a dataset and checks counts, checksums, the schema, value
//! ranges and caller-supplied invariants, stopping at the first problem.

use crate::error::{DatasetError, Result};
use crate::manifest::{DatasetKind, Split};
use crate::reader::Dataset;
use crate::shard::{self, WorkspaceEntry};
use std::fmt;
use std::path::{Path, PathBuf};

/// Invariants that dataset-io cannot know (they need Reeds-Shepp lengths and collision
/// checks), supplied by the caller: the xtask passes tree-sampler's triplet check.
///
/// `prepare` runs once per workspace (build a collision checker there); `check` once per
/// pair. Both return the check's own error, which `verify` keeps as the source of
/// [`DatasetError::CheckFailed`].
pub trait TripletCheck {
    /// Per-workspace state built by `prepare`.
    type Prepared;
    /// What a violated invariant is reported as.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Prepares the checks of one workspace.
    fn prepare(&self, entry: &WorkspaceEntry) -> Result<Self::Prepared, Self::Error>;

    /// Checks one pair `(x0, y0, θ0, x1, y1, θ1)` with its cost and sample kind.
    fn check(
        &self,
        prepared: &Self::Prepared,
        pair: &[f64; 6],
        cost: f64,
        kind: u8,
    ) -> Result<(), Self::Error>;
}

/// No caller invariants: `verify` checks only what dataset-io knows.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoCheck;

impl TripletCheck for NoCheck {
    type Prepared = ();
    type Error = std::convert::Infallible;

    fn prepare(&self, _: &WorkspaceEntry) -> Result<(), Self::Error> {
        Ok(())
    }

    fn check(&self, (): &(), _: &[f64; 6], _: f64, _: u8) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// What `verify` found in a sound dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyReport {
    /// The dataset folder.
    pub dir: PathBuf,
    /// The profile that made it.
    pub profile: String,
    /// Adaptive or uniform.
    pub kind: DatasetKind,
    /// Training or held out.
    pub split: Split,
    /// Shards read.
    pub shards: usize,
    /// Workspaces read.
    pub workspaces: usize,
    /// Workspaces that hold no pair at all.
    pub empty_workspaces: usize,
    /// Pairs read.
    pub pairs: u64,
    /// Pairs per sample kind, with the kind's name where the manifest gives one.
    pub pairs_by_kind: Vec<(u8, String, u64)>,
    /// Bytes of shard files read and checksummed.
    pub bytes: u64,
    /// Smallest, mean and largest cost.
    pub cost_min: f64,
    /// Mean cost.
    pub cost_mean: f64,
    /// Largest cost.
    pub cost_max: f64,
}

impl fmt::Display for VerifyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: OK ({} {:?}/{:?}): {} shards, {} workspaces ({} without pairs), {} pairs, {:.2} MB, checksums match",
            self.dir.display(),
            self.profile,
            self.kind,
            self.split,
            self.shards,
            self.workspaces,
            self.empty_workspaces,
            self.pairs,
            self.bytes as f64 / 1e6
        )?;
        write!(
            f,
            "  cost min {:.4} mean {:.4} max {:.4}; by kind:",
            self.cost_min, self.cost_mean, self.cost_max
        )?;
        for (code, name, n) in &self.pairs_by_kind {
            write!(f, " {name}({code})={n}")?;
        }
        Ok(())
    }
}

/// Verifies the dataset in `dir`; see [`verify_with_progress`].
pub fn verify<C: TripletCheck>(dir: impl AsRef<Path>, checks: &C) -> Result<VerifyReport> {
    verify_with_progress(dir, checks, &mut |_, _| {})
}

/// Verifies the dataset in `dir`: the manifest (format version, paths inside the folder,
/// consistent ranges, every shard present), then for each shard its size, SHA-256, schema,
/// pair count, finite values (cloud points in [0, 1]², ρ > 0, costs ≥ 0), workspace indices
/// and kinds in range, and `checks` on every pair. Returns the first problem as the error;
/// `progress(done, total)` is called after each shard.
pub fn verify_with_progress<C: TripletCheck>(
    dir: impl AsRef<Path>,
    checks: &C,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<VerifyReport> {
    let ds = Dataset::open(dir)?;
    let m = ds.manifest();
    let (missing, first) = m.missing_shards();
    if let Some(first) = first {
        return Err(DatasetError::Incomplete {
            dir: ds.dir().to_path_buf(),
            missing,
            total: m.header.num_shards() as usize,
            first,
        });
    }
    let kinds = &m.header.sample_kinds;
    let mut by_kind = [0u64; 256];
    let mut report = VerifyReport {
        dir: ds.dir().to_path_buf(),
        profile: m.header.profile.clone(),
        kind: m.header.kind,
        split: m.header.split,
        shards: 0,
        workspaces: 0,
        empty_workspaces: 0,
        pairs: 0,
        pairs_by_kind: Vec::new(),
        bytes: 0,
        cost_min: f64::INFINITY,
        cost_mean: 0.0,
        cost_max: f64::NEG_INFINITY,
    };
    let mut cost_sum = 0.0;
    let total = ds.num_shards();
    for (k, entry) in m.shards.iter().enumerate() {
        let (path, bytes) = ds.read_shard_bytes(k)?;
        let range = entry.first_workspace..entry.end_workspace;
        let data = shard::decode(&m.header, entry.shard, &range, &bytes)
            .map_err(|reason| DatasetError::CorruptShard { path: path.clone(), reason })?;
        let invalid = |location: String, reason: String| DatasetError::InvalidData {
            path: path.clone(),
            location,
            reason,
        };
        if data.pairs.len() as u64 != entry.pairs {
            return Err(invalid(
                "pair count".into(),
                format!("{} pairs, manifest says {}", data.pairs.len(), entry.pairs),
            ));
        }
        shard::validate(&m.header, &range, &data).map_err(|r| invalid("values".into(), r))?;
        let mut prepared = Vec::with_capacity(data.workspaces.len());
        for w in &data.workspaces {
            if let Some(p) =
                w.points.iter().find(|p| p.iter().any(|v| !(-1e-6..=1.0 + 1e-6).contains(v)))
            {
                return Err(invalid(
                    format!("workspace {}", w.index),
                    format!("cloud point {p:?} outside [0, 1]²"),
                ));
            }
            prepared.push(checks.prepare(w).map_err(|e| DatasetError::CheckFailed {
                path: path.clone(),
                location: format!("workspace {}", w.index),
                source: Box::new(e),
            })?);
        }
        let mut per_ws = vec![0u64; data.workspaces.len()];
        for (row, (((pair, &cost), &wi), &kind)) in data
            .pairs
            .iter()
            .zip(&data.costs)
            .zip(&data.workspace_index)
            .zip(&data.kind)
            .enumerate()
        {
            let slot = (wi - range.start) as usize;
            let at = || format!("workspace {wi}, row {row}");
            if !kinds.is_empty() && usize::from(kind) >= kinds.len() {
                return Err(invalid(
                    at(),
                    format!("kind {kind}, the manifest names only {kinds:?}"),
                ));
            }
            if let Some(p) = prepared.get(slot) {
                checks.check(p, pair, cost, kind).map_err(|e| DatasetError::CheckFailed {
                    path: path.clone(),
                    location: at(),
                    source: Box::new(e),
                })?;
            }
            if let Some(c) = per_ws.get_mut(slot) {
                *c += 1;
            }
            by_kind[usize::from(kind)] += 1;
            cost_sum += cost;
            report.cost_min = report.cost_min.min(cost);
            report.cost_max = report.cost_max.max(cost);
        }
        report.shards += 1;
        report.workspaces += data.workspaces.len();
        report.empty_workspaces += per_ws.iter().filter(|&&c| c == 0).count();
        report.pairs += data.pairs.len() as u64;
        report.bytes += bytes.len() as u64;
        progress(k + 1, total);
    }
    if report.pairs > 0 {
        report.cost_mean = cost_sum / report.pairs as f64;
    } else {
        report.cost_min = 0.0;
        report.cost_max = 0.0;
    }
    for (code, &n) in by_kind.iter().enumerate() {
        if n > 0 {
            let code = code as u8;
            let name =
                kinds.get(usize::from(code)).cloned().unwrap_or_else(|| format!("kind{code}"));
            report.pairs_by_kind.push((code, name, n));
        }
    }
    Ok(report)
}
