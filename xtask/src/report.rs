//! `cargo xtask report`: draws every figure and writes the Markdown report of a profile's
//! evaluation to `datasets/<profile>/report/` (`runs::write_report`; the eval crate draws and
//! writes).

use anyhow::Result;
use runs::Profile;
use std::path::PathBuf;

/// Arguments of `cargo xtask report`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    root: Option<PathBuf>,
}

/// Runs `cargo xtask report`.
pub(crate) fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.unwrap_or_else(|| src.profile.output_dir());
    let stages = runs::stage_timings(&root);
    let spinner = crate::console::spinner(quiet, "report: drawing figures");
    let path = runs::write_report(&src, &root, &stages)?;
    spinner.finish_and_clear();
    println!("report: {}", path.display());
    Ok(())
}
