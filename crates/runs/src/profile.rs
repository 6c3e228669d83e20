//! Run profiles (`datasets/<name>.ron`): one RON file describes a whole run, with every
//! seed. Each stage has its own section; a missing section takes its defaults, an unknown
//! field is an error. `quick` is embedded in the crate and is the default.

use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::error::{Result, RunError};

/// The text of `datasets/quick.ron`, built into the crate.
pub const QUICK: &str = include_str!("../../../datasets/quick.ron");

/// The repository root (two folders above this crate's manifest): profiles by name are
/// `datasets/<name>.ron` under it, and outputs go to `datasets/<name>/`.
#[must_use]
pub fn project_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.ancestors().nth(2).map_or(dir.clone(), Path::to_path_buf)
}

/// A whole run: workspaces, dataset, sampler (and, as the project grows, model, training,
/// planner and evaluation sections, each `#[serde(default)]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// The profile's name; outputs go to `datasets/<name>/`. Letters, digits, `-` and `_`.
    pub name: String,
    /// Master seed: every random choice of the run is derived from it (see
    /// [`derive_seed`]).
    pub seed: u64,
    /// Minimum turning radius ρ of the car, metres.
    pub rho: f64,
    /// How random workspaces are drawn (the world crate's generator).
    #[serde(default)]
    pub workspaces: world::GeneratorConfig,
    /// How many workspaces, and how they are laid out on disk.
    #[serde(default)]
    pub dataset: DatasetSection,
    /// Two-phase trees and pair samplers (tree-sampler).
    #[serde(default)]
    pub sampler: tree_sampler::GenConfig,
    /// The network's architecture (hof-net).
    #[serde(default)]
    pub model: hof_net::ModelConfig,
    /// The training loop (hof-net).
    #[serde(default)]
    pub train: hof_net::TrainConfig,
    /// The evaluation: suite sizes, baseline budgets, figures (the eval crate).
    #[serde(default)]
    pub eval: eval::EvalConfig,
    /// The c2g planner's settings (the planner crate) for `eval` and `plan`; the default is
    /// the paper's greedy planner.
    #[serde(default)]
    pub planner: planner::PlannerConfig,
}

/// Sizes of the dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DatasetSection {
    /// Training workspaces, global indices `0..num_workspaces`. Default 32.
    pub num_workspaces: u32,
    /// Held-out workspaces, never trained on, global indices following the training ones.
    /// Default 8.
    pub validation_workspaces: u32,
    /// Points in each obstacle point cloud. Default 512.
    pub points_per_cloud: u32,
    /// Workspaces per shard file. Default 8.
    pub shard_size: u32,
}

impl Default for DatasetSection {
    fn default() -> Self {
        Self { num_workspaces: 32, validation_workspaces: 8, points_per_cloud: 512, shard_size: 8 }
    }
}

/// A profile with the exact text it was parsed from (the text goes into every manifest).
#[derive(Debug, Clone)]
pub struct ProfileSource {
    /// The parsed, validated profile.
    pub profile: Profile,
    /// The RON text.
    pub text: String,
    /// Where it came from: a path, or `embedded quick`.
    pub origin: String,
}

/// Random streams derived from the master seed.
#[derive(Debug, Clone, Copy)]
#[repr(u64)]
pub enum Stream {
    /// The workspace generator's seed.
    Workspace = 1,
    /// The obstacle point cloud's seed.
    Cloud = 2,
    /// The tree-sampler seed.
    Sampler = 3,
}

/// A seed for item `index` of random stream `stream`, derived from the master `seed` by
/// SplitMix64 mixing: independent of every other (stream, index), the same on every machine
/// and whatever the thread that asks.
#[must_use]
pub fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    splitmix(splitmix(seed ^ splitmix(stream)) ^ index)
}

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Profile {
    /// Loads a profile by name (`datasets/<name>.ron` in the repository, or the embedded
    /// `quick`) or by path (anything containing a `/` or ending in `.ron`), and validates it.
    ///
    /// # Errors
    /// [`RunError::NoProfile`], [`RunError::Io`], or the parse and validation errors of
    /// [`Profile::parse`].
    pub fn load(name_or_path: &str) -> Result<Profile> {
        Ok(Self::load_source(name_or_path)?.profile)
    }

    /// As [`Profile::load`], keeping the text.
    ///
    /// # Errors
    /// As [`Profile::load`].
    pub fn load_source(name_or_path: &str) -> Result<ProfileSource> {
        let is_path = name_or_path.contains('/') || name_or_path.ends_with(".ron");
        let path = if is_path {
            PathBuf::from(name_or_path)
        } else {
            project_root().join("datasets").join(format!("{name_or_path}.ron"))
        };
        let (text, origin) = if path.exists() {
            let text = std::fs::read_to_string(&path).map_err(|e| RunError::io(&path, e))?;
            (text, path.display().to_string())
        } else if !is_path && name_or_path == "quick" {
            (QUICK.to_owned(), "embedded quick".to_owned())
        } else {
            return Err(RunError::NoProfile {
                name: name_or_path.to_owned(),
                path,
                available: available().join(", "),
            });
        };
        let profile = Self::parse(&text, &origin)?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        if path.exists() && stem.as_deref() != Some(profile.name.as_str()) {
            return Err(RunError::NameMismatch { origin, name: profile.name });
        }
        Ok(ProfileSource { profile, text, origin })
    }

    /// Parses and validates profile text; `origin` names it in errors. A site's base file
    /// (`workspaces.site.file`) is read relative to the folder of `origin` where that is a
    /// file, and relative to the repository's `datasets/` otherwise.
    ///
    /// # Errors
    /// [`RunError::ProfileSyntax`] for text that is not a profile, and
    /// [`RunError::InvalidProfile`] around [`Profile::validate`]'s error.
    pub fn parse(text: &str, origin: &str) -> Result<Profile> {
        let mut profile: Profile = ron::from_str(text).map_err(|e| RunError::ProfileSyntax {
            origin: origin.to_owned(),
            source: Box::new(e),
        })?;
        profile.workspaces.load_site(&site_dir(origin)).map_err(|e| RunError::InvalidProfile {
            origin: origin.to_owned(),
            source: Box::new(RunError::Section { section: "workspaces", source: e.into() }),
        })?;
        profile.validate().map_err(|e| RunError::InvalidProfile {
            origin: origin.to_owned(),
            source: Box::new(e),
        })?;
        Ok(profile)
    }

    /// Checks every section; the error names the field and its value.
    ///
    /// # Errors
    /// [`RunError::InvalidField`] for a top-level or `dataset` field, [`RunError::Section`]
    /// with the owning crate's error for any other section.
    pub fn validate(&self) -> Result<()> {
        let field = |field, value: String, reason| RunError::InvalidField { field, value, reason };
        let name_ok = !self.name.is_empty()
            && self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !name_ok {
            return Err(field(
                "name",
                format!("{:?}", self.name),
                "use letters, digits, `-` and `_` only (it names a folder)",
            ));
        }
        if !(self.rho.is_finite() && self.rho > 0.0) {
            return Err(field(
                "rho",
                self.rho.to_string(),
                "the turning radius must be finite and > 0",
            ));
        }
        let section = |section, e: Box<dyn std::error::Error + Send + Sync>| RunError::Section {
            section,
            source: e,
        };
        self.workspaces.validate().map_err(|e| section("workspaces", e.into()))?;
        self.sampler.validate().map_err(|e| section("sampler", e.into()))?;
        self.model.validate().map_err(|e| section("model", e.into()))?;
        self.train.validate().map_err(|e| section("train", e.into()))?;
        self.eval.validate().map_err(|e| section("eval", e.into()))?;
        self.planner.validate().map_err(|e| section("planner", e.into()))?;
        if let Some(g) = &self.eval.cluttered_from {
            let same = g.bounds == self.workspaces.bounds
                && g.robot == self.workspaces.robot
                && g.site.is_none();
            if !same {
                return Err(field(
                    "eval.cluttered_from",
                    format!("bounds {:?}, robot {:?}", g.bounds, g.robot),
                    "must have the bounds and robot of `workspaces` and no site of its own",
                ));
            }
        }
        let d = &self.dataset;
        if d.num_workspaces == 0 {
            return Err(field(
                "dataset.num_workspaces",
                "0".into(),
                "a dataset needs at least one training workspace",
            ));
        }
        if d.points_per_cloud == 0 {
            return Err(field(
                "dataset.points_per_cloud",
                "0".into(),
                "the encoder needs at least one point",
            ));
        }
        if d.shard_size == 0 {
            return Err(field(
                "dataset.shard_size",
                "0".into(),
                "a shard holds at least one workspace",
            ));
        }
        if d.num_workspaces.checked_add(d.validation_workspaces).is_none() {
            return Err(field(
                "dataset.num_workspaces + dataset.validation_workspaces",
                format!("{} + {}", d.num_workspaces, d.validation_workspaces),
                "overflows u32",
            ));
        }
        Ok(())
    }

    /// Global indices of the training workspaces.
    #[must_use]
    pub fn train_workspaces(&self) -> Range<u32> {
        0..self.dataset.num_workspaces
    }

    /// Global indices of the held-out workspaces.
    #[must_use]
    pub fn validation_workspaces(&self) -> Range<u32> {
        let n = self.dataset.num_workspaces;
        n..n + self.dataset.validation_workspaces
    }

    /// The seed of stream `stream` for attempt `attempt` (0 first) at workspace `index`.
    #[must_use]
    pub fn seed_for(&self, stream: Stream, index: u32, attempt: u32) -> u64 {
        derive_seed(self.seed, stream as u64, u64::from(index) | (u64::from(attempt) << 32))
    }

    /// The output folder of this profile: `datasets/<name>/` in the repository.
    #[must_use]
    pub fn output_dir(&self) -> PathBuf {
        project_root().join("datasets").join(&self.name)
    }
}

/// The folder a profile's site file is relative to: the profile file's folder, or
/// `datasets/` for text that came from no file (the embedded `quick`).
fn site_dir(origin: &str) -> PathBuf {
    let path = Path::new(origin);
    match path.parent() {
        Some(dir) if path.is_file() => dir.to_path_buf(),
        _ => project_root().join("datasets"),
    }
}

/// Names of the profiles in `datasets/`.
fn available() -> Vec<String> {
    let dir = project_root().join("datasets");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map(|it| {
            it.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .collect()
        })
        .unwrap_or_default();
    if !names.iter().any(|n| n == "quick") {
        names.push("quick".into());
    }
    names.sort();
    names
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn every_committed_profile_loads() {
        let names = available();
        for name in ["tiny", "quick", "standard", "paper", "parking", "parking_map"] {
            assert!(names.contains(&name.to_string()), "{name} missing from {names:?}");
        }
        for name in &names {
            let p = Profile::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&p.name, name);
        }
        assert_eq!(Profile::parse(QUICK, "embedded").unwrap(), Profile::load("quick").unwrap());
    }

    /// Edits the `tiny` profile text and checks that the error mentions `needle`.
    fn check_rejected(from: &str, to: &str, needle: &str) {
        let text = std::fs::read_to_string(project_root().join("datasets/tiny.ron")).unwrap();
        assert!(text.contains(from), "tiny.ron has no {from:?}");
        let edited = text.replacen(from, to, 1);
        let err = Profile::parse(&edited, "edited tiny").unwrap_err();
        let msg = crate::error_chain(&err);
        assert!(msg.contains(needle), "{from:?} -> {to:?}: {msg}");
    }

    #[test]
    fn impossible_profiles_are_clear_errors() {
        check_rejected("num_workspaces: 3", "num_workspaces: 0", "num_workspaces = 0");
        check_rejected("alpha: 1.5", "alpha: 0.0", "alpha");
        check_rejected("alpha: 1.5", "alpha: -1.0", "alpha");
        check_rejected("size: (0.8, 2.0)", "size: (0.8, 20.0)", "size");
        check_rejected("rho: 1.0", "rho: 0.0", "rho");
        check_rejected("shard_size: 2", "shard_size: 0", "shard_size");
        check_rejected("points_per_cloud: 64", "points_per_cloud: 0", "points_per_cloud");
        check_rejected("seed: ", "colour: 3, seed: ", "colour");
        check_rejected("pairs: 200", "pairs: 200, pears: 3", "pears");
        check_rejected(
            "cluttered_workspaces: 2,",
            "cluttered_workspaces: 2, cluttered_from: Some((bounds: (0.0, 9.0, 0.0, 6.0))),",
            "cluttered_from",
        );
    }

    #[test]
    fn the_cluttered_suite_can_draw_from_its_own_generator() {
        let text = std::fs::read_to_string(project_root().join("datasets/tiny.ron")).unwrap();
        let other = "cluttered_workspaces: 2, cluttered_from: Some((name: \"walls\", \
            bounds: (0.0, 6.0, 0.0, 6.0), count: (4, 4), size: (0.5, 0.6), gap: 0.2)),";
        let edited = text.replacen("cluttered_workspaces: 2,", other, 1);
        let (plain, walls) =
            (Profile::parse(&text, "tiny").unwrap(), Profile::parse(&edited, "edited").unwrap());
        let (a, b) = (crate::suite_context(&plain), crate::suite_context(&walls));
        assert_eq!(a.generator, plain.workspaces);
        assert_eq!((b.generator.count, b.generator.name.as_str()), ([4, 4], "walls"));
        assert_eq!(
            (b.generator.bounds, b.generator.robot),
            (a.generator.bounds, a.generator.robot)
        );
        assert_eq!(a.excluded_seeds, b.excluded_seeds);
        // Left out when unset, so the fingerprints of profiles without it do not move.
        assert!(!ron::to_string(&plain.eval).unwrap().contains("cluttered_from"));
    }

    #[test]
    fn seeds_differ_across_streams_and_indices() {
        let p = Profile::load("tiny").unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for stream in [Stream::Workspace, Stream::Cloud, Stream::Sampler] {
            for i in 0..100 {
                for attempt in 0..3 {
                    assert!(seen.insert(p.seed_for(stream, i, attempt)));
                }
            }
        }
    }
}
