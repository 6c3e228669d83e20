//! Reading a dataset: by shard, by workspace, or as seeded random batches that stream the
//! shards a few at a time.

use crate::error::{DatasetError, Result};
use crate::fsutil::{self, sha256_hex};
use crate::manifest::{MANIFEST_FILE, Manifest, ShardEntry};
use crate::shard::{self, ShardData, WorkspaceEntry};
use std::path::{Path, PathBuf};

/// One workspace with all of its pairs, as returned by [`Dataset::read_workspace`].
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceData {
    /// The workspace: index, geometry, turning radius, point cloud.
    pub entry: WorkspaceEntry,
    /// Its pairs `(x0, y0, θ0, x1, y1, θ1)`.
    pub pairs: Vec<[f64; 6]>,
    /// Their costs.
    pub costs: Vec<f64>,
    /// Their sample kinds.
    pub kind: Vec<u8>,
}

/// An open, complete dataset (a folder with `manifest.ron`).
#[derive(Clone, Debug)]
pub struct Dataset {
    dir: PathBuf,
    manifest_path: PathBuf,
    manifest: Manifest,
}

impl Dataset {
    /// Opens the dataset in `dir`: reads `manifest.ron`, checks its format version and that
    /// every shard file named stays inside the folder. Shards are read later, on demand.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        let manifest_path = dir.join(MANIFEST_FILE);
        if !manifest_path.exists() {
            let parts = std::fs::read_dir(&dir)
                .map(|it| {
                    it.filter_map(|e| e.ok())
                        .filter(|e| e.file_name().to_string_lossy().starts_with("manifest.part-"))
                        .count()
                })
                .unwrap_or(0);
            let hint = if parts > 0 {
                format!(" but {parts} slice manifests: run `cargo xtask merge` first")
            } else {
                String::new()
            };
            return Err(DatasetError::NoManifest { dir, hint });
        }
        let manifest = Manifest::read(&manifest_path)?;
        Ok(Self { dir, manifest_path, manifest })
    }

    /// The dataset folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The manifest.
    #[must_use]
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Number of shards listed in the manifest.
    #[must_use]
    pub fn num_shards(&self) -> usize {
        self.manifest.shards.len()
    }

    /// Total number of pairs.
    #[must_use]
    pub fn num_pairs(&self) -> u64 {
        self.manifest.num_pairs()
    }

    /// Global indices of the workspaces the listed shards hold, increasing.
    #[must_use]
    pub fn workspaces(&self) -> Vec<u32> {
        self.manifest.shards.iter().flat_map(|e| e.first_workspace..e.end_workspace).collect()
    }

    /// The path of the `k`-th listed shard.
    pub fn shard_path(&self, k: usize) -> Result<PathBuf> {
        let e = self.entry(k)?;
        fsutil::shard_path(&self.dir, &self.manifest_path, &e.file)
    }

    fn entry(&self, k: usize) -> Result<&ShardEntry> {
        self.manifest.shards.get(k).ok_or(DatasetError::ShardOutOfRange {
            shard: u32::try_from(k).unwrap_or(u32::MAX),
            what: "the dataset",
            start: 0,
            end: u32::try_from(self.num_shards()).unwrap_or(u32::MAX),
        })
    }

    /// Reads the raw bytes of the `k`-th listed shard and checks size and SHA-256.
    pub(crate) fn read_shard_bytes(&self, k: usize) -> Result<(PathBuf, Vec<u8>)> {
        let e = self.entry(k)?;
        let path = fsutil::shard_path(&self.dir, &self.manifest_path, &e.file)?;
        let bytes = fsutil::read_file(&path, || DatasetError::MissingShard { path: path.clone() })?;
        if bytes.len() as u64 != e.bytes {
            return Err(DatasetError::TruncatedShard {
                path,
                expected: e.bytes,
                actual: bytes.len() as u64,
            });
        }
        let sha = sha256_hex(&bytes);
        if sha != e.sha256 {
            return Err(DatasetError::ChecksumMismatch {
                path,
                expected: e.sha256.clone(),
                actual: sha,
            });
        }
        Ok((path, bytes))
    }

    /// Reads the `k`-th listed shard (0-based position in the manifest, which for a complete
    /// dataset is the shard number), checking size, checksum and schema.
    pub fn read_shard(&self, k: usize) -> Result<ShardData> {
        let (path, bytes) = self.read_shard_bytes(k)?;
        let e = self.entry(k)?;
        let range = e.first_workspace..e.end_workspace;
        let data = shard::decode(&self.manifest.header, e.shard, &range, &bytes)
            .map_err(|reason| DatasetError::CorruptShard { path: path.clone(), reason })?;
        if data.pairs.len() as u64 != e.pairs {
            return Err(DatasetError::CorruptShard {
                path,
                reason: format!("{} pairs, manifest says {}", data.pairs.len(), e.pairs),
            });
        }
        Ok(data)
    }

    /// Reads one workspace and all of its pairs (loads the one shard that holds it).
    pub fn read_workspace(&self, index: u32) -> Result<WorkspaceData> {
        let k = self
            .manifest
            .shards
            .iter()
            .position(|e| (e.first_workspace..e.end_workspace).contains(&index))
            .ok_or_else(|| DatasetError::NoSuchWorkspace { dir: self.dir.clone(), index })?;
        let data = self.read_shard(k)?;
        let mut out = WorkspaceData {
            entry: data
                .workspace(index)
                .cloned()
                .ok_or_else(|| DatasetError::NoSuchWorkspace { dir: self.dir.clone(), index })?,
            pairs: Vec::new(),
            costs: Vec::new(),
            kind: Vec::new(),
        };
        for i in 0..data.len() {
            if data.workspace_index.get(i) == Some(&index)
                && let (Some(p), Some(c), Some(k)) =
                    (data.pairs.get(i), data.costs.get(i), data.kind.get(i))
            {
                out.pairs.push(*p);
                out.costs.push(*c);
                out.kind.push(*k);
            }
        }
        Ok(out)
    }

    /// Only the workspaces of one shard (geometry and point clouds), for evaluation code
    /// that needs no pairs. Still reads and checks the whole shard file.
    pub fn read_shard_workspaces(&self, k: usize) -> Result<Vec<WorkspaceEntry>> {
        Ok(self.read_shard(k)?.workspaces)
    }

    /// The path of the manifest.
    #[must_use]
    pub fn manifest_path(&self) -> &Path {
        &self.manifest_path
    }
}
