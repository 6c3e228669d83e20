//! The error type of the evaluation crate.

use std::path::PathBuf;

/// What can go wrong while building suites, running planners, drawing figures or writing
/// the report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A field of the `eval` section of a profile has an impossible value.
    #[error("eval config field `{field}` = {value} is invalid: {reason}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// The value that was given.
        value: String,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// Reading or writing a file failed.
    #[error("cannot access {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A JSON file could not be parsed or written.
    #[error("JSON error in {path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// Drawing a figure failed.
    #[error("figure {figure}: {message}")]
    Plot {
        /// The figure's file stem.
        figure: String,
        /// What the backend reported.
        message: String,
    },
    /// A suite could not be built: the generator kept producing problems that are not
    /// solvable or not collision-free.
    #[error("suite `{suite}`: {reason}")]
    Suite {
        /// The suite's name.
        suite: String,
        /// What failed.
        reason: String,
    },
    /// An upstream crate (world, tree-sampler, dataset-io, hof-net, planner) returned an
    /// error.
    #[error("{stage}: {source}")]
    Upstream {
        /// Which crate or step.
        stage: &'static str,
        /// The upstream error itself (downcast it to the crate's error type to match on it).
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A folder to solve holds no problem file (`.json` or `.ron`).
    #[error("no .json or .ron problem files in {}", dir.display())]
    NoProblemFiles {
        /// The folder.
        dir: PathBuf,
    },
    /// The lineup or the runner's own bookkeeping is inconsistent (a bug, not an input).
    #[error("eval: {what}")]
    Inconsistent {
        /// What did not match.
        what: String,
    },
}

impl EvalError {
    /// Wraps an IO error with the path it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> EvalError {
        EvalError::Io { path: path.into(), source }
    }

    /// Wraps an upstream error, keeping it as the source.
    pub(crate) fn upstream(
        stage: &'static str,
        e: impl std::error::Error + Send + Sync + 'static,
    ) -> EvalError {
        EvalError::Upstream { stage, source: Box::new(e) }
    }
}
