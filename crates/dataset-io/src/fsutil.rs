//! File-system helpers: atomic writes, SHA-256, and the check that keeps shard paths inside
//! their dataset folder.

use crate::error::{DatasetError, Result, io};
use sha2::{Digest, Sha256};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// The SHA-256 of `bytes` as 64 lowercase hexadecimal digits.
#[must_use]
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut out = String::with_capacity(64);
    for b in digest.iter() {
        out.push(char::from(HEX[usize::from(b >> 4)]));
        out.push(char::from(HEX[usize::from(b & 0xf)]));
    }
    out
}

const HEX: &[u8; 16] = b"0123456789abcdef";

/// Writes `bytes` to `path` so that readers see either the old file or the complete new
/// one: a temporary sibling is written, flushed to disk, renamed over `path`, and the folder
/// is synced.
pub(crate) fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut file = File::create(&tmp).map_err(io("create", &tmp))?;
        file.write_all(bytes).map_err(io("write", &tmp))?;
        file.sync_all().map_err(io("sync", &tmp))?;
        drop(file);
        fs::rename(&tmp, path).map_err(io("rename", path))?;
        sync_dir(dir)
    })();
    if result.is_err() {
        // The temporary file is ours and incomplete; losing it loses nothing.
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Flushes a folder's entries (the rename) to disk where the platform allows it.
fn sync_dir(dir: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        let d = File::open(dir).map_err(io("open", dir))?;
        d.sync_all().map_err(io("sync", dir))?;
    }
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Resolves a shard file name from `manifest` against the dataset folder `dir`, refusing
/// anything that is not one plain file-name component (no separators, `..`, roots or
/// drive prefixes) and, when the file exists, anything whose real path (after symbolic
/// links) lies outside the folder.
pub(crate) fn shard_path(dir: &Path, manifest: &Path, file: &str) -> Result<PathBuf> {
    let escape = || DatasetError::PathEscapesFolder {
        manifest: manifest.to_path_buf(),
        file: file.to_owned(),
    };
    let mut components = Path::new(file).components();
    let plain = matches!(components.next(), Some(Component::Normal(_)))
        && components.next().is_none()
        && !file.contains('/')
        && !file.contains('\\')
        && !file.starts_with('.');
    if !plain {
        return Err(escape());
    }
    let path = dir.join(file);
    if let (Ok(real), Ok(real_dir)) = (fs::canonicalize(&path), fs::canonicalize(dir))
        && real.parent() != Some(real_dir.as_path())
    {
        return Err(escape());
    }
    Ok(path)
}

/// Reads a whole file, mapping "not found" to `missing`.
pub(crate) fn read_file(path: &Path, missing: impl FnOnce() -> DatasetError) -> Result<Vec<u8>> {
    match fs::read(path) {
        Ok(b) => Ok(b),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(missing()),
        Err(e) => Err(DatasetError::Io { op: "read", path: path.to_path_buf(), source: e }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_abc_is_the_fips_vector() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn only_plain_names_are_accepted() {
        let dir = Path::new("/nonexistent-dataset");
        let m = Path::new("/nonexistent-dataset/manifest.ron");
        for bad in
            ["../x.safetensors", "/etc/passwd", "a/b.safetensors", "..", ".", "", ".hidden", "a\\b"]
        {
            assert!(
                matches!(shard_path(dir, m, bad), Err(DatasetError::PathEscapesFolder { .. })),
                "{bad:?} was accepted"
            );
        }
        assert_eq!(
            shard_path(dir, m, "shard-00000.safetensors").ok(),
            Some(dir.join("shard-00000.safetensors"))
        );
    }
}
