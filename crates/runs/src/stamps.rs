//! The pipeline's stage stamps (`<root>/.pipeline/<stage>.ron`): each completed stage
//! records a hash of the profile sections it read and of the stamps (and model sidecars)
//! before it; a stage whose stamp matches and whose outputs exist is up to date.

use eval::StageTiming;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::error::{Result, RunError};
use crate::layout::Layout;
use crate::profile::Profile;

/// Bumped when the evaluation's output changes, so that old evaluations are rerun.
pub const EVAL_VERSION: u32 = 2;

/// Bumped when the report's content changes, so that old reports are redrawn.
pub const REPORT_VERSION: u32 = 2;

/// What a stage leaves behind when it completes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stamp {
    /// The stage's name.
    pub stage: String,
    /// Hash of everything the stage's output depends on.
    pub key: String,
    /// Wall-clock seconds the stage took.
    pub seconds: f64,
}

/// The stamps of one output folder.
#[derive(Debug, Clone)]
pub struct Stamps {
    dir: PathBuf,
}

impl Stamps {
    /// The stamps of `layout`'s output folder.
    #[must_use]
    pub fn new(layout: &Layout) -> Stamps {
        Stamps { dir: layout.stamps() }
    }

    /// The stamp file of `stage` (spaces become `_`).
    #[must_use]
    pub fn path(&self, stage: &str) -> PathBuf {
        self.dir.join(format!("{}.ron", stage.replace(' ', "_")))
    }

    /// The marker a training stage writes when it starts, holding its key, so that a later
    /// run resumes the checkpoint only when it was started with the same settings.
    #[must_use]
    pub fn started_path(&self, stage: &str) -> PathBuf {
        self.dir.join(format!("{}.started", stage.replace(' ', "_")))
    }

    /// The stamp of `stage`, if one was written and reads back.
    #[must_use]
    pub fn read(&self, stage: &str) -> Option<Stamp> {
        let text = std::fs::read_to_string(self.path(stage)).ok()?;
        ron::from_str(&text).ok()
    }

    /// The recorded seconds of `stage` when its stamp holds `key`, `None` when it must run.
    #[must_use]
    pub fn up_to_date(&self, stage: &str, key: &str) -> Option<f64> {
        self.read(stage).filter(|s| s.key == key).map(|s| s.seconds)
    }

    /// Removes the stamp of a stage about to run, so that a kill during it cannot leave it
    /// looking done.
    pub fn clear(&self, stage: &str) {
        let _ = std::fs::remove_file(self.path(stage));
    }

    /// Writes a completed stage's stamp (temporary file, then rename).
    ///
    /// # Errors
    /// [`RunError::Io`] or [`RunError::Serialise`].
    pub fn write(&self, stamp: &Stamp) -> Result<()> {
        let path = self.path(&stamp.stage);
        std::fs::create_dir_all(&self.dir).map_err(|e| RunError::io(&self.dir, e))?;
        let text = ron::ser::to_string_pretty(stamp, ron::ser::PrettyConfig::default()).map_err(
            |source| RunError::Serialise {
                what: path.display().to_string(),
                source: Box::new(source),
            },
        )?;
        let tmp = path.with_extension("ron.tmp");
        std::fs::write(&tmp, text).map_err(|e| RunError::io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| RunError::io(&path, e))?;
        Ok(())
    }

    /// The timings the stamps record, in pipeline order (all marked as not skipped: they are
    /// the times of the runs that made the outputs).
    #[must_use]
    pub fn timings(&self) -> Vec<StageTiming> {
        let mut stamps: Vec<Stamp> = std::fs::read_dir(&self.dir)
            .map(|it| {
                it.filter_map(|e| e.ok())
                    .filter_map(|e| std::fs::read_to_string(e.path()).ok())
                    .filter_map(|t| ron::from_str::<Stamp>(&t).ok())
                    .collect()
            })
            .unwrap_or_default();
        let order = |s: &Stamp| match s.stage.split(' ').next() {
            Some("gen") => 0,
            Some("train") => 1,
            Some("eval") => 2,
            _ => 3,
        };
        stamps.sort_by(|a, b| order(a).cmp(&order(b)).then(a.stage.cmp(&b.stage)));
        stamps
            .into_iter()
            .map(|s| StageTiming { stage: s.stage, seconds: s.seconds, skipped: false })
            .collect()
    }
}

/// A hex SHA-256 of the RON text of `value` and of the keys before it.
///
/// # Errors
/// [`RunError::Serialise`] if `value` does not serialise.
pub fn key_of(value: &impl Serialize, before: &[&str]) -> Result<String> {
    let mut text = ron::to_string(value).map_err(|source| RunError::Serialise {
        what: "a stage key".into(),
        source: Box::new(source),
    })?;
    for b in before {
        text.push('|');
        text.push_str(b);
    }
    Ok(dataset_io::sha256_hex(text.as_bytes()))
}

/// The key of the datasets: every profile section gen reads.
///
/// # Errors
/// As [`key_of`].
pub fn gen_key(p: &Profile) -> Result<String> {
    key_of(&(&p.name, p.seed, p.rho, &p.workspaces, &p.dataset, &p.sampler), &[])
}

/// The key of one training stage: the model and training sections, the dataset and head,
/// after the datasets' key.
///
/// # Errors
/// As [`key_of`].
pub fn train_key(
    p: &Profile,
    kind: dataset_io::DatasetKind,
    head: Option<hof_net::HeadKind>,
    gen_key: &str,
) -> Result<String> {
    key_of(&(&p.model, &p.train, kind.as_str(), format!("{head:?}")), &[gen_key])
}

/// The key of the evaluation: its version, the eval and planner sections, after the
/// datasets' and models' keys.
///
/// # Errors
/// As [`key_of`].
pub fn eval_key(p: &Profile, gen_key: &str, models_key: &str) -> Result<String> {
    key_of(&(EVAL_VERSION, &p.eval, &p.planner), &[gen_key, models_key])
}

/// The key of the report, after the evaluation's.
///
/// # Errors
/// As [`key_of`].
pub fn report_key(eval_key: &str) -> Result<String> {
    key_of(&REPORT_VERSION, &[eval_key])
}

/// A fingerprint of the trained models under `models_dir`: each folder's name and the
/// hash of its sidecar (which holds the weights' checksum), so that new weights rerun eval.
///
/// # Errors
/// [`RunError::Io`] if the folder exists but cannot be listed.
pub fn models_key(models_dir: &Path) -> Result<String> {
    let mut parts: Vec<(String, String)> = Vec::new();
    if models_dir.is_dir() {
        let entries = std::fs::read_dir(models_dir).map_err(|e| RunError::io(models_dir, e))?;
        for e in entries {
            let path = e.map_err(|e| RunError::io(models_dir, e))?.path();
            let sidecar = path.join(hof_net::SIDECAR_FILE);
            if let Ok(bytes) = std::fs::read(&sidecar) {
                let name =
                    path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                parts.push((name, dataset_io::sha256_hex(&bytes)));
            }
        }
    }
    parts.sort();
    key_of(&parts, &[])
}
