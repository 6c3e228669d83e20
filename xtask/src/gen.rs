//! `cargo xtask gen`: generates a profile's adaptive and uniform datasets (training and
//! held-out) with the runs crate's engine, in parallel, resumably, optionally as one slice
//! of N.

use anyhow::{Result, bail};
use dataset_io::Slice;
use runs::{GenOptions, Profile};
use std::path::PathBuf;

/// Arguments of `cargo xtask gen`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// Generate only slice K of N (0-based K), e.g. one job of a Slurm array; join the
    /// slices with `cargo xtask merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder (default `datasets/<profile>/`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `cargo xtask gen`.
pub(crate) fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let slice = match args.shard.as_deref() {
        Some(s) => Slice::parse(s)?,
        None => Slice::WHOLE,
    };
    let threads = match args.threads {
        Some(0) => bail!("--threads 0: need at least one thread"),
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let out = args.out.unwrap_or_else(|| src.profile.output_dir());
    if !quiet {
        eprintln!(
            "gen: profile {} from {}, writing to {}",
            src.profile.name,
            src.origin,
            out.display()
        );
    }
    let bar = crate::console::gen_bar(quiet);
    let summary = runs::generate(&src, &GenOptions { slice, threads, out }, &|done, total| {
        crate::console::set(&bar, done, total);
    })?;
    bar.finish_and_clear();
    println!("{summary}");
    Ok(())
}
