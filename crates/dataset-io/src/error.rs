//! The one error type of dataset-io: every variant names the file or the field at fault.

use std::path::PathBuf;

/// Everything that can go wrong while writing, reading, verifying or merging a dataset.
///
/// Each variant carries the path of the file at fault and the values that explain the
/// problem, so that the message alone tells which file to delete or regenerate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// An operating-system call failed on a file or folder.
    #[error("{op} {path}: {source}")]
    Io {
        /// What was being done (`read`, `write`, `rename`, ...).
        op: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A manifest could not be parsed as RON of the expected shape.
    #[error("manifest {path} is not a valid dataset manifest: {reason}")]
    BadManifest {
        /// The manifest file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// A manifest was written by a different version of the on-disk format.
    #[error(
        "manifest {path} has format version {found}, this build reads version {expected}: \
         regenerate the dataset with this build"
    )]
    WrongFormatVersion {
        /// The manifest file.
        path: PathBuf,
        /// The version found in the file.
        found: u32,
        /// The version this build reads and writes.
        expected: u32,
    },
    /// A manifest names a shard file that is not a plain file name inside the dataset folder.
    #[error(
        "manifest {manifest} points outside its folder with shard file {file:?}: \
         shard files must be plain names inside the dataset folder"
    )]
    PathEscapesFolder {
        /// The manifest file.
        manifest: PathBuf,
        /// The offending file name as written in the manifest.
        file: String,
    },
    /// No `manifest.ron` in the folder.
    #[error("{dir} holds no manifest.ron{hint}")]
    NoManifest {
        /// The dataset folder.
        dir: PathBuf,
        /// Extra advice, e.g. that slice manifests are waiting to be merged.
        hint: String,
    },
    /// A manifest is internally inconsistent (wrong shard ranges, counts, duplicates).
    #[error("manifest {path} is inconsistent: {reason}")]
    InconsistentManifest {
        /// The manifest file.
        path: PathBuf,
        /// What does not add up.
        reason: String,
    },
    /// A shard listed in the manifest does not exist.
    #[error("shard {path} is missing")]
    MissingShard {
        /// The shard file.
        path: PathBuf,
    },
    /// A shard file is shorter or longer than the manifest says.
    #[error(
        "shard {path} is truncated or has the wrong size: {actual} bytes, manifest says {expected}"
    )]
    TruncatedShard {
        /// The shard file.
        path: PathBuf,
        /// Size recorded in the manifest.
        expected: u64,
        /// Size on disk.
        actual: u64,
    },
    /// A shard file's SHA-256 does not match the manifest.
    #[error("shard {path} is corrupt: sha256 {actual}, manifest says {expected}")]
    ChecksumMismatch {
        /// The shard file.
        path: PathBuf,
        /// Checksum recorded in the manifest.
        expected: String,
        /// Checksum of the bytes on disk.
        actual: String,
    },
    /// A shard file is not a valid safetensors file of this dataset's schema.
    #[error("shard {path} is corrupt: {reason}")]
    CorruptShard {
        /// The shard file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A shard holds a value that breaks the dataset's invariants (NaN, negative cost,
    /// out-of-range index) (see [`DatasetError::CheckFailed`] for a caller check).
    #[error("shard {path}, {location}: {reason}")]
    InvalidData {
        /// The shard file.
        path: PathBuf,
        /// Where in the shard: a workspace index, a row.
        location: String,
        /// What is wrong.
        reason: String,
    },
    /// A caller-supplied [`crate::TripletCheck`] rejected a workspace or a row.
    #[error("shard {path}, {location}: {source}")]
    CheckFailed {
        /// The shard file.
        path: PathBuf,
        /// Where in the shard: a workspace index, a row.
        location: String,
        /// The check's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Data handed to the writer does not fit the header (wrong workspace range, ragged
    /// arrays, non-finite values).
    #[error("shard {shard} cannot be written: {reason}")]
    InvalidShardData {
        /// The shard number.
        shard: u32,
        /// What is wrong.
        reason: String,
    },
    /// A shard number outside the dataset or outside this writer's slice.
    #[error("shard {shard} is outside {what} (shards {start}..{end})")]
    ShardOutOfRange {
        /// The shard number asked for.
        shard: u32,
        /// `the dataset` or `this slice`.
        what: &'static str,
        /// First valid shard.
        start: u32,
        /// One past the last valid shard.
        end: u32,
    },
    /// A workspace index that the dataset does not hold.
    #[error("dataset {dir} holds no workspace {index}")]
    NoSuchWorkspace {
        /// The dataset folder.
        dir: PathBuf,
        /// The index asked for.
        index: u32,
    },
    /// The folder already holds a dataset made from a different header (another profile,
    /// kind, split or size).
    #[error("{path} was written for a different dataset ({reason}); delete {dir} to regenerate it")]
    HeaderMismatch {
        /// The existing manifest or journal.
        path: PathBuf,
        /// The dataset folder.
        dir: PathBuf,
        /// Which header field differs.
        reason: String,
    },
    /// `DatasetWriter::create` found existing dataset files.
    #[error("{dir} already holds dataset files ({file}); use resume or delete the folder")]
    AlreadyExists {
        /// The dataset folder.
        dir: PathBuf,
        /// One of the existing files.
        file: String,
    },
    /// A complete shard on disk differs from the bytes now being written: the generator is
    /// not deterministic, or the folder holds another run's data. The old file is kept.
    #[error(
        "shard {path} is complete with sha256 {existing} but the new data hashes to {new}; \
         the existing file was kept"
    )]
    ShardConflict {
        /// The shard file.
        path: PathBuf,
        /// Checksum of the file on disk.
        existing: String,
        /// Checksum of the new bytes.
        new: String,
    },
    /// `finish` or `merge` found shards missing.
    #[error("dataset {dir} is incomplete: {missing} of {total} shards missing (first: {first})")]
    Incomplete {
        /// The dataset folder.
        dir: PathBuf,
        /// How many shards are missing.
        missing: usize,
        /// How many shards there should be.
        total: usize,
        /// The first missing shard number.
        first: u32,
    },
    /// Slice manifests that cannot be merged (different headers, missing or duplicate slices).
    #[error("cannot merge {dir}: {reason}")]
    Merge {
        /// The dataset folder.
        dir: PathBuf,
        /// Why.
        reason: String,
    },
    /// A configuration value (slice, batch sizes) is out of range.
    #[error("invalid {field} = {value}: {reason}")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// Its value, printed.
        value: String,
        /// The allowed range.
        reason: &'static str,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = DatasetError> = std::result::Result<T, E>;

/// Wraps an `std::io::Error` with the operation and path.
pub(crate) fn io(
    op: &'static str,
    path: impl Into<PathBuf>,
) -> impl FnOnce(std::io::Error) -> DatasetError {
    let path = path.into();
    move |source| DatasetError::Io { op, path, source }
}
