//! The run crate's one error type.

use std::path::PathBuf;

/// Everything a run can fail on. Upstream crates' errors are kept as sources.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A profile's text is not valid RON for a [`crate::Profile`] (syntax, unknown field,
    /// wrong type).
    #[error("profile {origin}: {source}")]
    ProfileSyntax {
        /// Where the text came from (a path, or `embedded quick`).
        origin: String,
        /// The parser's error, with its position.
        #[source]
        source: Box<ron::error::SpannedError>,
    },
    /// A profile parsed but one of its values is impossible.
    #[error("profile {origin}")]
    InvalidProfile {
        /// Where the text came from.
        origin: String,
        /// What is wrong.
        #[source]
        source: Box<RunError>,
    },
    /// A top-level or `dataset` field of a profile has an impossible value.
    #[error("{field} = {value}: {reason}")]
    InvalidField {
        /// The field's path, e.g. `dataset.num_workspaces`.
        field: &'static str,
        /// The value given.
        value: String,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// A section of a profile is rejected by the crate that owns it.
    #[error("section `{section}`")]
    Section {
        /// The section's name.
        section: &'static str,
        /// The owning crate's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// No profile of that name, and no such file.
    #[error("no profile `{name}`: {path} does not exist (profiles: {available})")]
    NoProfile {
        /// The name asked for.
        name: String,
        /// Where it was looked for.
        path: PathBuf,
        /// The profiles that exist, comma-separated.
        available: String,
    },
    /// A profile file's `name` differs from its file name.
    #[error(
        "profile {origin}: name `{name}` differs from the file name; outputs go to \
         datasets/<name>/, so rename one of them"
    )]
    NameMismatch {
        /// The file.
        origin: String,
        /// The name inside it.
        name: String,
    },
    /// A command-line override or option is impossible (`--threads 0`, `--steps 0`).
    #[error("{option} {value}: {reason}")]
    InvalidOption {
        /// The option, e.g. `--threads`.
        option: &'static str,
        /// Its value.
        value: String,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// Reading or writing a file failed.
    #[error("cannot access {path}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A RON record (stamp, evaluation, report) could not be written.
    #[error("serialising {what}")]
    Serialise {
        /// What was being written.
        what: String,
        /// The serialiser's error.
        #[source]
        source: Box<ron::Error>,
    },
    /// A `ratio_histogram.csv` line is not `lo,hi,count`.
    #[error("{path}:{line}: {reason}")]
    BadHistogram {
        /// The file.
        path: PathBuf,
        /// Its 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A stored row names a sample kind tree-sampler does not define.
    #[error("unknown sample kind {code}")]
    UnknownSampleKind {
        /// The stored code.
        code: u8,
    },
    /// Every attempt at a workspace failed; the last attempt's error is the source.
    #[error("workspace {index}: every one of {attempts} attempts failed")]
    WorkspaceFailed {
        /// The global workspace index.
        index: u32,
        /// How many attempts were made.
        attempts: u32,
        /// The last attempt's error.
        #[source]
        source: Box<RunError>,
    },
    /// A step of a stage failed; `context` says which (e.g. the dataset folder).
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// Why it failed.
        #[source]
        source: Box<RunError>,
    },
    /// A worker thread panicked while holding shared state.
    #[error("a worker thread panicked")]
    Poisoned,
    /// The worker pool could not be built.
    #[error("building the worker pool")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// rs-curves.
    #[error(transparent)]
    Rs(Box<rs_curves::RsError>),
    /// world.
    #[error(transparent)]
    World(Box<world::WorldError>),
    /// tree-sampler.
    #[error(transparent)]
    Tree(Box<tree_sampler::TreeError>),
    /// dataset-io.
    #[error(transparent)]
    Dataset(Box<dataset_io::DatasetError>),
    /// hof-net.
    #[error(transparent)]
    Net(Box<hof_net::NetError>),
    /// eval.
    #[error(transparent)]
    Eval(Box<eval::EvalError>),
}

/// Upstream errors are boxed, so that a `Result` of this crate stays small.
macro_rules! boxed_from {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        $(impl From<$ty> for RunError {
            fn from(e: $ty) -> RunError {
                RunError::$variant(Box::new(e))
            }
        })*
    };
}

boxed_from!(
    Rs(rs_curves::RsError),
    World(world::WorldError),
    Tree(tree_sampler::TreeError),
    Dataset(dataset_io::DatasetError),
    Net(hof_net::NetError),
    Eval(eval::EvalError),
);

impl From<ron::Error> for RunError {
    fn from(source: ron::Error) -> RunError {
        RunError::Serialise { what: "a RON record".into(), source: Box::new(source) }
    }
}

/// The crate's result type.
pub type Result<T, E = RunError> = std::result::Result<T, E>;

impl RunError {
    /// Wraps an IO error with the path it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> RunError {
        RunError::Io { path: path.into(), source }
    }

    /// Wraps `self` under a sentence saying what was being done.
    #[must_use]
    pub fn context(self, context: impl Into<String>) -> RunError {
        RunError::Context { context: context.into(), source: Box::new(self) }
    }
}

/// Adds a context sentence to a result's error.
pub(crate) trait ResultExt<T> {
    /// As [`RunError::context`], built lazily.
    fn ctx<S: Into<String>>(self, f: impl FnOnce() -> S) -> Result<T>;
}

impl<T, E: Into<RunError>> ResultExt<T> for std::result::Result<T, E> {
    fn ctx<S: Into<String>>(self, f: impl FnOnce() -> S) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}
