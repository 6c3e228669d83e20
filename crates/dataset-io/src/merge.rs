//! Joining the slice manifests written by `--shard K/N` jobs into one `manifest.ron`.

use crate::error::{DatasetError, Result, io};
use crate::manifest::{FORMAT_VERSION, MANIFEST_FILE, Manifest, Slice};
use std::fs;
use std::path::{Path, PathBuf};

/// Merges every `manifest.part-K-of-N.ron` in `dir` into `manifest.ron` and returns it.
///
/// All parts must have the same header and the same N, each K in `0..N` must appear once,
/// and every listed shard file must exist with its recorded size (checksums are left to
/// `verify`). The part manifests are kept. Merging an already merged folder with no parts
/// returns the existing manifest.
pub fn merge_manifests(dir: impl AsRef<Path>) -> Result<Manifest> {
    let dir = dir.as_ref();
    let merge_err = |reason: String| DatasetError::Merge { dir: dir.to_path_buf(), reason };
    let mut parts: Vec<(PathBuf, Manifest)> = Vec::new();
    for item in fs::read_dir(dir).map_err(io("list", dir))? {
        let path = item.map_err(io("list", dir))?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with("manifest.part-") && name.ends_with(".ron") {
            let m = Manifest::read(&path)?;
            parts.push((path, m));
        }
    }
    let target = dir.join(MANIFEST_FILE);
    if parts.is_empty() {
        if target.exists() {
            return Manifest::read(&target);
        }
        return Err(merge_err("no manifest.part-*.ron files".into()));
    }
    parts.sort_by_key(|(_, m)| m.slice.index);
    let Some((first_path, first)) = parts.first() else {
        return Err(merge_err("no manifest.part-*.ron files".into()));
    };
    let count = first.slice.count;
    for (path, m) in &parts {
        if let Some(reason) = m.header.difference(&first.header) {
            return Err(merge_err(format!(
                "{} and {} differ in {reason}",
                path.display(),
                first_path.display()
            )));
        }
        if m.slice.count != count {
            return Err(merge_err(format!(
                "{} is a slice of {} parts, {} of {count}",
                path.display(),
                m.slice.count,
                first_path.display()
            )));
        }
    }
    let found: Vec<u32> = parts.iter().map(|(_, m)| m.slice.index).collect();
    if let Some(k) = (0..count).find(|k| found.binary_search(k).is_err()) {
        return Err(merge_err(format!("slice {k}/{count} is missing (found {found:?})")));
    }
    if found.windows(2).any(|w| w[0] == w[1]) {
        return Err(merge_err(format!("a slice appears twice (found {found:?})")));
    }
    let mut merged = Manifest {
        format_version: FORMAT_VERSION,
        header: first.header.clone(),
        slice: Slice::WHOLE,
        shards: parts.iter().flat_map(|(_, m)| m.shards.iter().cloned()).collect(),
    };
    merged.shards.sort_by_key(|e| e.shard);
    let (missing, first_missing) = merged.missing_shards();
    if let Some(first) = first_missing {
        return Err(DatasetError::Incomplete {
            dir: dir.to_path_buf(),
            missing,
            total: merged.header.num_shards() as usize,
            first,
        });
    }
    for e in &merged.shards {
        let path = dir.join(&e.file);
        let len = fs::metadata(&path)
            .map_err(|_| DatasetError::MissingShard { path: path.clone() })?
            .len();
        if len != e.bytes {
            return Err(DatasetError::TruncatedShard { path, expected: e.bytes, actual: len });
        }
    }
    merged.check(&target)?;
    merged.write(&target)?;
    Ok(merged)
}
