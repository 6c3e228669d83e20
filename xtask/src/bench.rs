//! `cargo xtask bench`: in-process timings of the hot paths (RS lengths, collision checks,
//! RRT*, the generated c2g function and a c2g trajectory with each trained model) as one
//! Markdown table; `cargo bench` runs the crates' criterion benches for the full statistics.

use anyhow::{Context, Result};
use std::path::PathBuf;

use ::eval::{BenchConfig, CostModel};
use runs::{Layout, Profile};

/// Arguments of `cargo xtask bench`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Profile name or path: its bounds, ρ and trained models are timed.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// Random pairs per geometry timing.
    #[arg(long, default_value_t = 20_000)]
    pairs: usize,
    /// Repetitions per timing (the median is printed).
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// RRT* budget on boxes5, seconds.
    #[arg(long, default_value_t = 1.0)]
    rrt_star_s: f64,
    /// Also write the table to this file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    root: Option<PathBuf>,
}

/// Runs `cargo xtask bench`.
pub(crate) fn run(args: Args) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.clone().unwrap_or_else(|| src.profile.output_dir());
    let loaded = runs::load_models(&Layout::new(&root).models())?;
    let models: Vec<(String, &dyn CostModel)> =
        loaded.iter().map(|(m, hof)| (m.label.clone(), hof.as_ref() as &dyn CostModel)).collect();
    let cfg = BenchConfig {
        pairs: args.pairs,
        repeats: args.repeats,
        rrt_star_s: args.rrt_star_s,
        ..BenchConfig::default()
    };
    let rows = ::eval::run_benches(&cfg, &runs::suite_context(&src.profile), &models)?;
    let machine = ::eval::MachineInfo::detect();
    let table = format!(
        "In-process timings, profile `{}`, {} ({} logical cores), one thread, medians of {}:\n\n{}",
        src.profile.name,
        machine.cpu,
        machine.cores,
        cfg.repeats,
        ::eval::bench_table(&rows)
    );
    println!("{table}");
    if let Some(out) = &args.out {
        std::fs::write(out, &table).with_context(|| format!("writing {}", out.display()))?;
    }
    Ok(())
}
