//! The dataset manifest (`manifest.ron`): format version, the profile that made the data,
//! and the list of shards with their workspace ranges, pair counts, sizes and checksums.

use crate::error::{DatasetError, Result, io};
use crate::fsutil;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The version of the on-disk format this build reads and writes. Bumped whenever the
/// manifest or shard schema changes; readers refuse other versions.
pub const FORMAT_VERSION: u32 = 1;

/// File name of a complete dataset's manifest.
pub const MANIFEST_FILE: &str = "manifest.ron";

/// Which pair sampler filled a dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum DatasetKind {
    /// Adaptive resampling towards high cost / Euclidean-distance ratios (the paper's §IV-C).
    Adaptive,
    /// Uniform sampling of the same trees (the paper's baseline).
    Uniform,
}

impl DatasetKind {
    /// The lower-case name used for folders: `adaptive` or `uniform`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Adaptive => "adaptive",
            Self::Uniform => "uniform",
        }
    }
}

/// Whether a dataset is for training or held out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Split {
    /// Workspaces the network trains on.
    Train,
    /// Held-out workspaces, never trained on (validation loss, evaluation on unseen maps).
    Validation,
}

/// Everything that defines a dataset before any shard is written. Two writers whose headers
/// agree on everything but the profile text produce the same dataset; a folder never mixes
/// shards of headers that differ in anything else.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestHeader {
    /// Name of the profile that made the data (`quick`, `paper`, ...).
    pub profile: String,
    /// The full text of the profile file, so that the run can be reproduced from the
    /// manifest alone.
    pub profile_ron: String,
    /// SHA-256 of `profile_ron` (see [`sha256_hex`](crate::sha256_hex)).
    pub profile_sha256: String,
    /// SHA-256 of the settings that determine the data (the xtask hashes the profile's
    /// seed, ρ, workspace, dataset and sampler sections). Resume and merge compare this, not
    /// the profile text, so editing a profile's training or evaluation sections keeps the
    /// data valid.
    pub data_sha256: String,
    /// Which sampler filled the dataset.
    pub kind: DatasetKind,
    /// Training or held-out data.
    pub split: Split,
    /// Global index of the first workspace.
    pub first_workspace: u32,
    /// Number of workspaces (consecutive global indices from `first_workspace`).
    pub num_workspaces: u32,
    /// Workspaces per shard; the last shard may hold fewer.
    pub workspaces_per_shard: u32,
    /// Points in every obstacle point cloud.
    pub points_per_cloud: u32,
    /// Names of the sample kinds, indexed by the `kind` byte of each pair (empty: not named).
    pub sample_kinds: Vec<String>,
    /// Versions of the crates that produced the data, by crate name.
    pub versions: BTreeMap<String, String>,
}

impl ManifestHeader {
    /// Number of shards: `ceil(num_workspaces / workspaces_per_shard)`.
    #[must_use]
    pub fn num_shards(&self) -> u32 {
        if self.workspaces_per_shard == 0 {
            return 0;
        }
        self.num_workspaces.div_ceil(self.workspaces_per_shard)
    }

    /// The global workspace indices that shard `shard` holds.
    pub fn shard_workspaces(&self, shard: u32) -> Result<Range<u32>> {
        let n = self.num_shards();
        if shard >= n {
            return Err(DatasetError::ShardOutOfRange {
                shard,
                what: "the dataset",
                start: 0,
                end: n,
            });
        }
        let lo = shard * self.workspaces_per_shard;
        let hi = (lo + self.workspaces_per_shard).min(self.num_workspaces);
        Ok(self.first_workspace + lo..self.first_workspace + hi)
    }

    /// The shard that holds global workspace `index`, if any.
    #[must_use]
    pub fn shard_of(&self, index: u32) -> Option<u32> {
        let local = index.checked_sub(self.first_workspace)?;
        (local < self.num_workspaces && self.workspaces_per_shard > 0)
            .then(|| local / self.workspaces_per_shard)
    }

    /// The file name of shard `shard`: `shard-NNNNN.safetensors`.
    #[must_use]
    pub fn shard_file_name(shard: u32) -> String {
        format!("shard-{shard:05}.safetensors")
    }

    /// Checks the sizes: at least one workspace, a positive shard size and cloud size, and
    /// global indices that fit in `u32`.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: u32, reason| {
            Err(DatasetError::InvalidConfig { field, value: value.to_string(), reason })
        };
        if self.num_workspaces == 0 {
            return bad("num_workspaces", 0, "a dataset needs at least one workspace");
        }
        if self.workspaces_per_shard == 0 {
            return bad("workspaces_per_shard", 0, "must be at least 1");
        }
        if self.points_per_cloud == 0 {
            return bad("points_per_cloud", 0, "must be at least 1");
        }
        if self.first_workspace.checked_add(self.num_workspaces).is_none() {
            return bad(
                "num_workspaces",
                self.num_workspaces,
                "first_workspace + num_workspaces overflows u32",
            );
        }
        Ok(())
    }

    /// Names the first field that differs from `other`, if any.
    pub(crate) fn difference(&self, other: &Self) -> Option<String> {
        let diff = |name: &str, a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
            Some(format!("{name}: {a:?} on disk, {b:?} now"))
        };
        if self.profile != other.profile {
            return diff("profile", &self.profile, &other.profile);
        }
        if self.data_sha256 != other.data_sha256 {
            return diff(
                "data_sha256 (the profile's data-determining sections)",
                &self.data_sha256,
                &other.data_sha256,
            );
        }
        if self.kind != other.kind {
            return diff("kind", &self.kind, &other.kind);
        }
        if self.split != other.split {
            return diff("split", &self.split, &other.split);
        }
        if self.first_workspace != other.first_workspace {
            return diff("first_workspace", &self.first_workspace, &other.first_workspace);
        }
        if self.num_workspaces != other.num_workspaces {
            return diff("num_workspaces", &self.num_workspaces, &other.num_workspaces);
        }
        if self.workspaces_per_shard != other.workspaces_per_shard {
            return diff(
                "workspaces_per_shard",
                &self.workspaces_per_shard,
                &other.workspaces_per_shard,
            );
        }
        if self.points_per_cloud != other.points_per_cloud {
            return diff("points_per_cloud", &self.points_per_cloud, &other.points_per_cloud);
        }
        if self.sample_kinds != other.sample_kinds {
            return diff("sample_kinds", &self.sample_kinds, &other.sample_kinds);
        }
        if self.versions != other.versions {
            return diff("versions", &self.versions, &other.versions);
        }
        None
    }
}

/// A deterministic part of a dataset for one job of a batch scheduler: slice `index` of
/// `count` holds the contiguous shard range `[index·S/count, (index+1)·S/count)` of the S
/// shards. Indices are 0-based, as Slurm array and Kubernetes indexed-job indices are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Slice {
    /// Which slice, `0 ≤ index < count`.
    pub index: u32,
    /// How many slices the dataset is cut into.
    pub count: u32,
}

impl Slice {
    /// The whole dataset as one slice.
    pub const WHOLE: Slice = Slice { index: 0, count: 1 };

    /// A slice, checked: `count ≥ 1` and `index < count`.
    pub fn new(index: u32, count: u32) -> Result<Self> {
        if count == 0 {
            return Err(DatasetError::InvalidConfig {
                field: "slice count",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        if index >= count {
            return Err(DatasetError::InvalidConfig {
                field: "slice index",
                value: format!("{index}/{count}"),
                reason: "the index K of K/N is 0-based and must be below N",
            });
        }
        Ok(Self { index, count })
    }

    /// Parses `K/N` (0-based K).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || DatasetError::InvalidConfig {
            field: "slice",
            value: text.to_owned(),
            reason: "expected K/N with integers 0 <= K < N",
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Self::new(k, n)
    }

    /// The shard numbers of this slice when the dataset has `total` shards.
    #[must_use]
    pub fn shards(&self, total: u32) -> Range<u32> {
        let at = |i: u32| (u64::from(total) * u64::from(i) / u64::from(self.count.max(1))) as u32;
        at(self.index)..at(self.index + 1)
    }

    /// Whether this is the whole dataset.
    #[must_use]
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// The manifest file this slice writes: `manifest.ron` for the whole dataset,
    /// `manifest.part-KKKKK-of-NNNNN.ron` for a slice.
    #[must_use]
    pub fn manifest_name(&self) -> String {
        if self.is_whole() {
            MANIFEST_FILE.to_owned()
        } else {
            format!("manifest.part-{:05}-of-{:05}.ron", self.index, self.count)
        }
    }
}

/// One shard as listed in a manifest.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardEntry {
    /// Shard number.
    pub shard: u32,
    /// File name inside the dataset folder (a plain name, never a path).
    pub file: String,
    /// Global index of the first workspace in the shard.
    pub first_workspace: u32,
    /// One past the global index of the last workspace in the shard.
    pub end_workspace: u32,
    /// Number of pairs (rows of `pairs`).
    pub pairs: u64,
    /// File size in bytes.
    pub bytes: u64,
    /// SHA-256 of the file, 64 hexadecimal digits.
    pub sha256: String,
}

/// A dataset manifest: header, slice, and the shards written so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// On-disk format version, [`FORMAT_VERSION`].
    pub format_version: u32,
    /// What the dataset is.
    pub header: ManifestHeader,
    /// Which part of the dataset this manifest covers ([`Slice::WHOLE`] after a merge).
    pub slice: Slice,
    /// Shards in increasing shard number.
    pub shards: Vec<ShardEntry>,
}

/// The part of a manifest read first, so that a manifest of another format version is
/// reported as such rather than as a parse error.
#[derive(Deserialize)]
struct VersionProbe {
    format_version: u32,
}

impl Manifest {
    /// Total number of pairs over the listed shards.
    #[must_use]
    pub fn num_pairs(&self) -> u64 {
        self.shards.iter().map(|s| s.pairs).sum()
    }

    /// The manifest as pretty RON, byte-for-byte deterministic.
    pub fn to_ron(&self) -> Result<String> {
        let cfg = ron::ser::PrettyConfig::new().struct_names(false);
        ron::ser::to_string_pretty(self, cfg)
            .map(|mut s| {
                s.push('\n');
                s
            })
            .map_err(|e| DatasetError::BadManifest {
                path: PathBuf::from("<memory>"),
                reason: e.to_string(),
            })
    }

    /// Parses a manifest, checking the format version first. `path` names the file in errors.
    pub fn from_ron(text: &str, path: &Path) -> Result<Self> {
        let bad = |e: ron::error::SpannedError| DatasetError::BadManifest {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        let probe: VersionProbe = ron::from_str(text).map_err(bad)?;
        if probe.format_version != FORMAT_VERSION {
            return Err(DatasetError::WrongFormatVersion {
                path: path.to_path_buf(),
                found: probe.format_version,
                expected: FORMAT_VERSION,
            });
        }
        ron::from_str(text).map_err(bad)
    }

    /// Reads and checks the manifest at `path`, whose folder is the dataset folder.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(io("read", path))?;
        let m = Self::from_ron(&text, path)?;
        m.check(path)?;
        Ok(m)
    }

    /// Writes the manifest atomically.
    pub(crate) fn write(&self, path: &Path) -> Result<()> {
        fsutil::atomic_write(path, self.to_ron()?.as_bytes())
    }

    /// Checks internal consistency: header sizes, shard numbers increasing and inside the
    /// slice, workspace ranges as the header says, file names that stay in the folder.
    pub fn check(&self, path: &Path) -> Result<()> {
        let bad = |reason: String| DatasetError::InconsistentManifest {
            path: path.to_path_buf(),
            reason,
        };
        self.header.validate().map_err(|e| bad(e.to_string()))?;
        if self.slice.count == 0 || self.slice.index >= self.slice.count {
            return Err(bad(format!(
                "slice {}/{} is not a valid K/N",
                self.slice.index, self.slice.count
            )));
        }
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        let range = self.slice.shards(self.header.num_shards());
        let mut last: Option<u32> = None;
        for e in &self.shards {
            fsutil::shard_path(dir, path, &e.file)?;
            if !range.contains(&e.shard) {
                return Err(bad(format!(
                    "shard {} is outside the slice's shards {range:?}",
                    e.shard
                )));
            }
            if last.is_some_and(|l| e.shard <= l) {
                return Err(bad(format!("shard {} is listed out of order or twice", e.shard)));
            }
            last = Some(e.shard);
            let ws = self.header.shard_workspaces(e.shard).map_err(|err| bad(err.to_string()))?;
            if e.first_workspace != ws.start || e.end_workspace != ws.end {
                return Err(bad(format!(
                    "shard {} lists workspaces {}..{}, the header gives {ws:?}",
                    e.shard, e.first_workspace, e.end_workspace
                )));
            }
            if e.sha256.len() != 64 || !e.sha256.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(bad(format!(
                    "shard {} has a malformed sha256 {:?}",
                    e.shard, e.sha256
                )));
            }
        }
        Ok(())
    }

    /// The first shard of the slice that is not listed, with the number missing.
    #[must_use]
    pub fn missing_shards(&self) -> (usize, Option<u32>) {
        let range = self.slice.shards(self.header.num_shards());
        let mut missing = 0;
        let mut first = None;
        let mut listed = self.shards.iter().map(|s| s.shard).peekable();
        for k in range {
            if listed.peek() == Some(&k) {
                listed.next();
            } else {
                missing += 1;
                first.get_or_insert(k);
            }
        }
        (missing, first)
    }
}
