//! `cargo xtask merge`: joins the slice manifests written by `gen --shard K/N` into each
//! dataset's `manifest.ron`, then writes its ratio histogram.

use anyhow::{Context, Result, bail};
use runs::{Layout, Profile};
use std::path::PathBuf;

/// Arguments of `cargo xtask merge`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Merge every dataset of this profile's output folder (`datasets/<name>/`).
    #[arg(long)]
    profile: Option<String>,
    /// Dataset folders, or profile output folders.
    dirs: Vec<PathBuf>,
}

/// Runs `cargo xtask merge`.
pub(crate) fn run(args: Args) -> Result<()> {
    let mut roots = args.dirs.clone();
    if let Some(name) = &args.profile {
        roots.push(Profile::load(name)?.output_dir());
    }
    if roots.is_empty() {
        bail!("name a profile (--profile NAME) or dataset folders to merge");
    }
    for root in roots {
        let dirs = Layout::new(&root).existing_datasets();
        if dirs.is_empty() {
            bail!("{} holds no dataset to merge", root.display());
        }
        for dir in dirs {
            let m = dataset_io::merge_manifests(&dir)?;
            let profile = Profile::parse(
                &m.header.profile_ron,
                &format!("{} (manifest copy)", dir.display()),
            )
            .with_context(|| format!("reading the profile recorded in {}", dir.display()))?;
            runs::write_histogram(&dir, &profile.sampler.histogram_bins)?;
            println!(
                "{}: merged {} shards, {} pairs into manifest.ron; ratio_histogram.csv written",
                dir.display(),
                m.shards.len(),
                m.num_pairs()
            );
        }
    }
    Ok(())
}
