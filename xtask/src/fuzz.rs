//! `cargo xtask fuzz`: builds the libFuzzer targets in `fuzz/` with coverage instrumentation
//! on the stable toolchain, runs each for a bounded time on every core, and reports
//! executions and findings (crashes, timeouts, out-of-memory inputs) per target.
//!
//! The building, running and log reading are the `fuzz-driver` crate's (no cargo-fuzz
//! needed; libFuzzer is compiled from libfuzzer-sys's bundled C++ sources, so a C++ compiler
//! must be installed, `build-essential` on Debian); this module parses the arguments and
//! prints the table.

use anyhow::{Result, bail};
use fuzz_driver::{FuzzConfig, Layout, Sanitizer};

/// Arguments of `cargo xtask fuzz`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Fuzz only this target (repeatable; default: every file in `fuzz/fuzz_targets/`).
    #[arg(long)]
    target: Vec<String>,
    /// Seconds to fuzz each target.
    #[arg(long, default_value_t = 60)]
    seconds: u64,
    /// Fuzzing processes per target, sharing one corpus (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    /// `none` (coverage only, the default: the workspace forbids `unsafe`) or `address`.
    #[arg(long, default_value = "none")]
    sanitizer: String,
    /// Restarts of a process after a finding before the target stops.
    #[arg(long, default_value_t = 2)]
    max_findings: usize,
    /// Build the targets and list them, fuzz nothing.
    #[arg(long)]
    build_only: bool,
}

/// Runs `cargo xtask fuzz`.
pub(crate) fn run(args: Args) -> Result<()> {
    let layout = Layout::find(&crate::project_root())?;
    let targets = layout.select(&args.target)?;
    let sanitizer = match args.sanitizer.as_str() {
        "none" => Sanitizer::None,
        "address" => Sanitizer::Address,
        other => bail!("--sanitizer {other}: use `none` or `address`"),
    };
    tracing::info!("building {} fuzz targets into {}", targets.len(), layout.target_dir.display());
    fuzz_driver::build(&layout, &targets, sanitizer)?;
    if args.build_only {
        for t in &targets {
            println!("{t}: {}", layout.binary(t).display());
        }
        return Ok(());
    }
    let jobs = match args.jobs {
        Some(0) => bail!("--jobs 0: need at least one process"),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let config = FuzzConfig { seconds: args.seconds, jobs, max_findings: args.max_findings };
    let mut reports = Vec::new();
    for t in &targets {
        tracing::info!("fuzzing {t} for {} s on {jobs} processes", args.seconds);
        let r = fuzz_driver::fuzz_target(&layout, t, &config)?;
        println!(
            "{:<16} {:>12} executions in {:>6.1} s ({:>8.0}/s), corpus {:>5}, findings {}",
            r.name,
            r.executions,
            r.seconds,
            r.executions as f64 / r.seconds.max(1e-9),
            r.corpus,
            r.findings.len()
        );
        for f in &r.findings {
            println!("    artifact {}", f.display());
        }
        for m in &r.messages {
            println!("    {m}");
        }
        reports.push(r);
    }
    let total: u64 = reports.iter().map(|r| r.executions).sum();
    let found: usize = reports.iter().map(|r| r.findings.len()).sum();
    println!(
        "fuzz: {} targets, {total} executions, {found} findings (sanitizer {})",
        reports.len(),
        args.sanitizer
    );
    if found > 0 {
        bail!(
            "{found} findings: reproduce one with `{} <artifact>`",
            layout.binary("<target>").display()
        );
    }
    Ok(())
}
