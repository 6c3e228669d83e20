//! The one error type of hof-net: every variant names the file, field or step at fault.

use std::path::PathBuf;

/// Everything that can go wrong while building, training, saving, loading or evaluating a
/// network.
///
/// Each variant carries the values that explain the problem (the file, the tensor, the
/// expected and found shapes, the step), so that the message alone says what to fix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NetError {
    /// A configuration field has a value the network cannot be built or trained with.
    #[error("{field} = {value}: {reason}")]
    InvalidConfig {
        /// The field, e.g. `model.width`.
        field: &'static str,
        /// Its value, printed.
        value: String,
        /// Why it is refused and what would be accepted.
        reason: &'static str,
    },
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
    /// A model, checkpoint or sidecar file is missing.
    #[error("{path} does not exist: {hint}")]
    MissingFile {
        /// The file that was looked for.
        path: PathBuf,
        /// What normally creates it.
        hint: &'static str,
    },
    /// A file could not be parsed (bad RON, bad safetensors header, wrong dtype).
    #[error("{path}: {reason}")]
    BadFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A file was written by another version of the model or checkpoint format.
    #[error(
        "{path} has format version {found}, this build reads version {expected}: retrain or \
         convert the model with a matching build"
    )]
    FormatVersion {
        /// The file.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads and writes.
        expected: u32,
    },
    /// A tensor the architecture needs is not in the weights file.
    #[error("{path} has no tensor `{tensor}` (architecture in the sidecar needs it)")]
    MissingTensor {
        /// The weights file.
        path: PathBuf,
        /// The tensor's name.
        tensor: String,
    },
    /// A tensor has another shape than the architecture in the sidecar says.
    #[error("{path}: tensor `{tensor}` has shape {found:?}, the architecture needs {expected:?}")]
    ShapeMismatch {
        /// The weights file.
        path: PathBuf,
        /// The tensor's name.
        tensor: String,
        /// The shape the architecture needs.
        expected: Vec<usize>,
        /// The shape in the file.
        found: Vec<usize>,
    },
    /// The weights file is not the one the sidecar was written with.
    #[error("{path}: SHA-256 {found} differs from {expected} recorded in the sidecar")]
    ChecksumMismatch {
        /// The weights file.
        path: PathBuf,
        /// The checksum in the sidecar.
        expected: String,
        /// The checksum of the file on disk.
        found: String,
    },
    /// A checkpoint or model was made with a different configuration than the current one.
    #[error("{path} was written with a different {what}: {detail}; start without --resume")]
    ConfigMismatch {
        /// The checkpoint or model file.
        path: PathBuf,
        /// Which configuration (`model`, `train`, `dataset`).
        what: &'static str,
        /// The first difference found.
        detail: String,
    },
    /// A training or evaluation input holds a NaN or infinite number.
    #[error("{source_name}: pair {pair} has non-finite {field} = {value}")]
    NonFiniteInput {
        /// Where the data came from (dataset folder and workspace).
        source_name: String,
        /// The pair's row within its workspace.
        pair: usize,
        /// The column, e.g. `x0` or `cost`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A point cloud is empty or holds a non-finite coordinate.
    #[error("{source_name}: point cloud {reason}")]
    BadCloud {
        /// Where the cloud came from.
        source_name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The training loss became NaN or infinite; the last good checkpoint is kept.
    #[error(
        "training loss is {loss} at step {step}; stopped, the last good checkpoint (step \
         {last_checkpoint}) is kept: lower train.lr or set train.grad_clip"
    )]
    NonFiniteLoss {
        /// The step whose loss was not finite.
        step: u64,
        /// The loss value.
        loss: f64,
        /// The step of the last checkpoint on disk (0 if none).
        last_checkpoint: u64,
    },
    /// The model was trained for another turning radius or workspace size.
    #[error("model {what} is {model}, the workspace asks for {asked}: {hint}")]
    Incompatible {
        /// What differs (`rho`, `workspace width`, ...).
        what: &'static str,
        /// The model's value.
        model: f64,
        /// The requested value.
        asked: f64,
        /// What to do about it.
        hint: &'static str,
    },
    /// A data source has nothing to train or validate on.
    #[error("{what}: {reason}")]
    NoData {
        /// Which data (`training workspaces`, `validation workspaces`).
        what: &'static str,
        /// Why it is empty.
        reason: String,
    },
    /// The dataset reader failed.
    #[error(transparent)]
    Dataset(#[from] dataset_io::DatasetError),
    /// A candle operation failed (a shape bug in the encoder, an out-of-memory).
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}

impl NetError {
    /// An [`NetError::Io`] for `path`.
    pub(crate) fn io(op: &'static str, path: &std::path::Path, source: std::io::Error) -> Self {
        NetError::Io { op, path: path.to_path_buf(), source }
    }
}
