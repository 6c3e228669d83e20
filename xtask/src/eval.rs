//! `cargo xtask eval`: runs the paper's experiments (`runs::evaluate_profile`, the eval
//! crate) with a profile's trained models and writes every problem, result and summary to
//! `datasets/<profile>/eval/`.

use anyhow::Result;
use runs::{EvalRun, Layout, Profile};
use std::path::PathBuf;

/// Arguments of `cargo xtask eval`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// Worker threads (default: the profile's `eval.threads`, 0 meaning every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluate without the trained networks (RS, RRT, RRT* and the RS-oracle c2g planner).
    #[arg(long)]
    no_models: bool,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    root: Option<PathBuf>,
}

/// Runs `cargo xtask eval`.
pub(crate) fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.unwrap_or_else(|| src.profile.output_dir());
    let run = EvalRun { root, threads: args.threads, use_models: !args.no_models };
    let bar = crate::console::eval_bar(quiet);
    let out = runs::evaluate_profile(&src, &run, &|done, total| {
        crate::console::set(&bar, done, total);
    })?;
    bar.finish_and_clear();
    println!("{}", runs::one_screen(&out, &Layout::new(&run.root).eval()));
    Ok(())
}
