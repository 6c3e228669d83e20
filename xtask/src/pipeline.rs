//! `cargo xtask pipeline`: gen (adaptive and uniform) → train → eval → report for one
//! profile (`runs::pipeline`), each stage skipped when its stamp in
//! `datasets/<profile>/.pipeline/` says it is up to date.

use anyhow::Result;
use runs::{PipelineOptions, Profile};
use std::path::PathBuf;

/// Arguments of `cargo xtask pipeline`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// Worker threads for every stage (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Rerun every stage even when its stamp says it is up to date.
    #[arg(long)]
    force: bool,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    root: Option<PathBuf>,
}

/// Runs `cargo xtask pipeline`.
pub(crate) fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.clone().unwrap_or_else(|| src.profile.output_dir());
    let opts = PipelineOptions { root, threads: args.threads, force: args.force };
    let console = crate::console::Console::new(&src, quiet);
    let summary = runs::pipeline(&src, &opts, &console)?;
    println!("{}", summary.text);
    println!("report: {}", summary.report.display());
    Ok(())
}
