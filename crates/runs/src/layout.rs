//! The output folder of a profile (`datasets/<name>/`): where every stage reads and writes.
//! This is the one place that names those folders.

use dataset_io::{DatasetKind, MANIFEST_FILE, Split};
use hof_net::HeadKind;
use std::path::{Path, PathBuf};

/// The file name of a dataset's ratio histogram, next to its manifest.
pub const HISTOGRAM_FILE: &str = "ratio_histogram.csv";

/// The file name of a model's held-out errors, next to its sidecar.
pub const EVALUATION_FILE: &str = "evaluation.ron";

/// Appended to a model folder's name for the lower-bound variant (`adaptive-lower-bound`).
pub const LOWER_BOUND_SUFFIX: &str = "-lower-bound";

/// A profile's output folder and the paths inside it:
///
/// ```text
/// <root>/adaptive/  uniform/                 training datasets
/// <root>/validation/{adaptive,uniform}/      held-out datasets
/// <root>/models/<dataset>[-lower-bound]/     trained models
/// <root>/eval/                               evaluation records
/// <root>/report/                             report.md, summary.json, figures/
/// <root>/.pipeline/<stage>.ron               the pipeline's stage stamps
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    root: PathBuf,
}

impl Layout {
    /// The layout of the output folder `root`.
    #[must_use]
    pub fn new(root: impl Into<PathBuf>) -> Layout {
        Layout { root: root.into() }
    }

    /// The output folder itself.
    #[must_use]
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The folder of one dataset.
    #[must_use]
    pub fn dataset(&self, split: Split, kind: DatasetKind) -> PathBuf {
        match split {
            Split::Train => self.root.join(kind.as_str()),
            Split::Validation => self.root.join("validation").join(kind.as_str()),
        }
    }

    /// The held-out dataset of `kind`, when it was generated (its `manifest.ron` exists).
    #[must_use]
    pub fn validation(&self, kind: DatasetKind) -> Option<PathBuf> {
        let d = self.dataset(Split::Validation, kind);
        d.join(MANIFEST_FILE).is_file().then_some(d)
    }

    /// Every dataset folder of a profile with `validation` held-out workspaces, in order
    /// (training adaptive, uniform, then held-out adaptive, uniform).
    #[must_use]
    pub fn datasets(&self, validation: bool) -> Vec<PathBuf> {
        let mut out = Vec::new();
        for split in [Split::Train, Split::Validation] {
            if split == Split::Validation && !validation {
                continue;
            }
            for kind in [DatasetKind::Adaptive, DatasetKind::Uniform] {
                out.push(self.dataset(split, kind));
            }
        }
        out
    }

    /// Every dataset folder under the output folder that exists (has a final, slice or
    /// in-progress manifest), or the root itself when it is a dataset folder.
    #[must_use]
    pub fn existing_datasets(&self) -> Vec<PathBuf> {
        if is_dataset(&self.root) {
            return vec![self.root.clone()];
        }
        self.datasets(true).into_iter().filter(|d| is_dataset(d)).collect()
    }

    /// The ratio histogram of a training dataset.
    #[must_use]
    pub fn histogram(&self, kind: DatasetKind) -> PathBuf {
        self.dataset(Split::Train, kind).join(HISTOGRAM_FILE)
    }

    /// The folder holding every model.
    #[must_use]
    pub fn models(&self) -> PathBuf {
        self.root.join("models")
    }

    /// The folder of the model trained on `kind` with `head` (`-lower-bound` appended for
    /// that head).
    #[must_use]
    pub fn model(&self, kind: DatasetKind, head: Option<HeadKind>) -> PathBuf {
        let suffix = if head == Some(HeadKind::LowerBound) { LOWER_BOUND_SUFFIX } else { "" };
        self.models().join(format!("{}{suffix}", kind.as_str()))
    }

    /// The evaluation's folder.
    #[must_use]
    pub fn eval(&self) -> PathBuf {
        self.root.join("eval")
    }

    /// The report's folder.
    #[must_use]
    pub fn report(&self) -> PathBuf {
        self.root.join("report")
    }

    /// The pipeline's stamp folder.
    #[must_use]
    pub fn stamps(&self) -> PathBuf {
        self.root.join(".pipeline")
    }
}

/// Whether `dir` holds a dataset's manifest (final, slice or in progress).
fn is_dataset(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut it| {
        it.any(|e| {
            e.is_ok_and(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n == MANIFEST_FILE
                    || n.starts_with("manifest.part-")
                    || n.starts_with("inprogress.manifest")
            })
        })
    })
}
