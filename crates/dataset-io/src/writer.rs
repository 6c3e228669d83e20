//! The streaming dataset writer: one shard at a time, each written to a temporary name,
//! synced and renamed, with a journal manifest rewritten after every shard so that an
//! interrupted run resumes where it stopped.

use crate::error::{DatasetError, Result, io};
use crate::fsutil::{self, sha256_hex};
use crate::manifest::{FORMAT_VERSION, MANIFEST_FILE, Manifest, ManifestHeader, ShardEntry, Slice};
use crate::shard::{self, ShardData};
use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Writes one dataset (or one slice of it) into a folder.
///
/// Shards are written with [`write_shard`](Self::write_shard), in any order; after each
/// one the journal `inprogress.<manifest name>` is rewritten atomically. [`finish`](Self::finish)
/// writes the final manifest (`manifest.ron`, or `manifest.part-K-of-N.ron` for a slice)
/// once every shard of the slice is there, and removes the journal.
#[derive(Debug)]
pub struct DatasetWriter {
    dir: PathBuf,
    manifest: Manifest,
    journal: PathBuf,
    target: PathBuf,
}

impl DatasetWriter {
    /// Starts a new dataset in `dir` (created if needed). Fails with
    /// [`DatasetError::AlreadyExists`] if the folder already holds a manifest, a journal or a
    /// shard.
    pub fn create(dir: impl AsRef<Path>, header: ManifestHeader, slice: Slice) -> Result<Self> {
        let dir = dir.as_ref();
        header.validate()?;
        fs::create_dir_all(dir).map_err(io("create folder", dir))?;
        for entry in fs::read_dir(dir).map_err(io("list", dir))? {
            let name = entry.map_err(io("list", dir))?.file_name().to_string_lossy().into_owned();
            if is_dataset_file(&name) {
                return Err(DatasetError::AlreadyExists { dir: dir.to_path_buf(), file: name });
            }
        }
        Ok(Self::fresh(dir, header, slice))
    }

    /// Continues a dataset in `dir`, or starts it if the folder holds nothing for this
    /// slice. Shards already recorded by this slice's journal or manifest are kept if their
    /// file is still there with the recorded size and checksum, and are redone otherwise.
    /// A folder written for a different header is an error
    /// ([`DatasetError::HeaderMismatch`]); nothing is deleted.
    pub fn resume(dir: impl AsRef<Path>, header: ManifestHeader, slice: Slice) -> Result<Self> {
        let dir = dir.as_ref();
        header.validate()?;
        fs::create_dir_all(dir).map_err(io("create folder", dir))?;
        let mut w = Self::fresh(dir, header, slice);
        let previous = [&w.journal, &w.target].into_iter().find(|p| p.exists()).cloned();
        if let Some(path) = previous {
            let old = Manifest::read(&path)?;
            if let Some(reason) = old.header.difference(&w.manifest.header) {
                return Err(DatasetError::HeaderMismatch { path, dir: dir.to_path_buf(), reason });
            }
            if old.slice != slice {
                return Err(DatasetError::HeaderMismatch {
                    path,
                    dir: dir.to_path_buf(),
                    reason: format!("slice {:?} on disk, {slice:?} now", old.slice),
                });
            }
            for entry in old.shards {
                if file_matches(dir, &entry)? {
                    w.manifest.shards.push(entry);
                }
            }
        }
        Ok(w)
    }

    fn fresh(dir: &Path, header: ManifestHeader, slice: Slice) -> Self {
        let name = slice.manifest_name();
        Self {
            dir: dir.to_path_buf(),
            journal: dir.join(format!("inprogress.{name}")),
            target: dir.join(name),
            manifest: Manifest {
                format_version: FORMAT_VERSION,
                header,
                slice,
                shards: Vec::new(),
            },
        }
    }

    /// The dataset folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The header every shard is written for.
    #[must_use]
    pub fn header(&self) -> &ManifestHeader {
        &self.manifest.header
    }

    /// The shard numbers this writer's slice covers.
    #[must_use]
    pub fn shards(&self) -> Range<u32> {
        self.manifest.slice.shards(self.manifest.header.num_shards())
    }

    /// Global workspace indices of shard `shard`.
    pub fn shard_workspaces(&self, shard: u32) -> Result<Range<u32>> {
        self.manifest.header.shard_workspaces(shard)
    }

    /// Whether shard `shard` is recorded and its file is on disk with the recorded size and
    /// checksum.
    pub fn is_complete(&self, shard: u32) -> Result<bool> {
        match self.entry(shard) {
            Some(e) => file_matches(&self.dir, e),
            None => Ok(false),
        }
    }

    /// The shards of this slice that still have to be written, in increasing order.
    pub fn pending(&self) -> Result<Vec<u32>> {
        let mut out = Vec::new();
        for k in self.shards() {
            if !self.is_complete(k)? {
                out.push(k);
            }
        }
        Ok(out)
    }

    fn entry(&self, shard: u32) -> Option<&ShardEntry> {
        self.manifest.shards.iter().find(|e| e.shard == shard)
    }

    /// Validates, encodes and atomically writes shard `shard`, then records it in the
    /// journal. Writing a shard that is already complete with the same bytes does nothing;
    /// with different bytes it is a [`DatasetError::ShardConflict`] and the old file stays.
    pub fn write_shard(&mut self, shard: u32, data: &ShardData) -> Result<ShardEntry> {
        let range = self.shards();
        if !range.contains(&shard) {
            return Err(DatasetError::ShardOutOfRange {
                shard,
                what: "this slice",
                start: range.start,
                end: range.end,
            });
        }
        let ws = self.manifest.header.shard_workspaces(shard)?;
        let invalid = |reason| DatasetError::InvalidShardData { shard, reason };
        shard::validate(&self.manifest.header, &ws, data).map_err(invalid)?;
        let bytes = shard::encode(&self.manifest.header, shard, data).map_err(invalid)?;
        let sha = sha256_hex(&bytes);
        let file = ManifestHeader::shard_file_name(shard);
        let path = self.dir.join(&file);
        let entry = ShardEntry {
            shard,
            file,
            first_workspace: ws.start,
            end_workspace: ws.end,
            pairs: data.pairs.len() as u64,
            bytes: bytes.len() as u64,
            sha256: sha,
        };

        if let Ok(existing) = fs::read(&path) {
            let existing_sha = sha256_hex(&existing);
            if existing_sha == entry.sha256 {
                // The same bytes are already on disk: record them and write nothing.
                self.record(entry.clone())?;
                return Ok(entry);
            }
            if self.vouched_for(shard, &existing_sha)? {
                return Err(DatasetError::ShardConflict {
                    path,
                    existing: existing_sha,
                    new: entry.sha256,
                });
            }
        }
        fsutil::atomic_write(&path, &bytes)?;
        self.record(entry.clone())?;
        Ok(entry)
    }

    /// Whether any manifest or journal in the folder records shard `shard` with checksum
    /// `sha`, i.e. whether the file on disk is somebody's good data.
    fn vouched_for(&self, shard: u32, sha: &str) -> Result<bool> {
        for item in fs::read_dir(&self.dir).map_err(io("list", &self.dir))? {
            let path = item.map_err(io("list", &self.dir))?.path();
            let name =
                path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let is_manifest = name.ends_with(".ron")
                && (name.starts_with("manifest") || name.starts_with("inprogress.manifest"));
            if !is_manifest {
                continue;
            }
            // An unreadable manifest vouches for nothing.
            if let Ok(m) = Manifest::read(&path)
                && m.shards.iter().any(|e| e.shard == shard && e.sha256 == sha)
            {
                return Ok(true);
            }
        }
        Ok(false)
    }

    fn record(&mut self, entry: ShardEntry) -> Result<()> {
        let shards = &mut self.manifest.shards;
        match shards.binary_search_by_key(&entry.shard, |e| e.shard) {
            Ok(i) => {
                if let Some(slot) = shards.get_mut(i) {
                    *slot = entry;
                }
            }
            Err(i) => shards.insert(i, entry),
        }
        self.manifest.write(&self.journal)
    }

    /// The manifest as recorded so far.
    #[must_use]
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Writes the final manifest once every shard of the slice is complete, removes the
    /// journal and returns the manifest. With shards missing it is
    /// [`DatasetError::Incomplete`] and the journal stays for a later resume.
    pub fn finish(self) -> Result<Manifest> {
        let (missing, first) = self.manifest.missing_shards();
        if let Some(first) = first {
            return Err(DatasetError::Incomplete {
                dir: self.dir.clone(),
                missing,
                total: self.shards().len(),
                first,
            });
        }
        self.manifest.write(&self.target)?;
        match fs::remove_file(&self.journal) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(DatasetError::Io {
                    op: "remove",
                    path: self.journal.clone(),
                    source: e,
                });
            }
        }
        Ok(self.manifest)
    }
}

/// Whether a name is one of the files a dataset folder holds.
fn is_dataset_file(name: &str) -> bool {
    (name.starts_with("shard-") && name.ends_with(".safetensors"))
        || name == MANIFEST_FILE
        || (name.starts_with("manifest.part-") && name.ends_with(".ron"))
        || name.starts_with("inprogress.manifest")
}

/// Whether the entry's file exists with the recorded size and checksum.
fn file_matches(dir: &Path, entry: &ShardEntry) -> Result<bool> {
    let path = dir.join(&entry.file);
    let meta = match fs::metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(DatasetError::Io { op: "stat", path, source: e }),
    };
    if meta.len() != entry.bytes {
        return Ok(false);
    }
    let bytes = fs::read(&path).map_err(io("read", &path))?;
    Ok(sha256_hex(&bytes) == entry.sha256)
}
