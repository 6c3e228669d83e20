//! `cargo xtask`: the c2g command line. One module per subcommand (none imports another's;
//! `console` draws the bars); the run itself is the `runs` crate, algorithms live in the
//! library crates, and this binary only parses arguments, shows progress and prints.
#![warn(unreachable_pub)]

// `gen` is a reserved word in edition 2024; the file keeps the subcommand's name.
mod c2g;
mod console;
mod fuzz;
#[path = "gen.rs"]
mod generate;
mod merge;
mod plan;
mod rs;
mod train;
mod verify;
// The module is not named `eval`, which would shadow the eval crate.
mod bench;
#[path = "eval.rs"]
mod evaluation;
mod pipeline;
mod report;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "cargo xtask", about = "c2g: learned cost-to-go planning for Reeds-Shepp cars")]
struct Cli {
    /// Print only errors and the final result.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Reeds-Shepp lengths and paths for a CSV of pose pairs, or an in-process timing.
    Rs(rs::Args),
    /// Generate a profile's datasets (adaptive and uniform, training and held out).
    Gen(generate::Args),
    /// Check datasets: counts, checksums, schema, values and the triplet invariants.
    Verify(verify::Args),
    /// Join the slice manifests of `gen --shard K/N` runs.
    Merge(merge::Args),
    /// Solve one problem file with a planner and print its JSON result (or seed medians).
    Plan(plan::Args),
    /// Run the libFuzzer targets in `fuzz/` for a bounded time and report executions and findings.
    Fuzz(fuzz::Args),
    /// Train a profile's network on its adaptive or uniform dataset.
    Train(train::Args),
    /// A trained model's predicted cost-to-go for a CSV of pose pairs in a problem's workspace.
    C2g(c2g::Args),
    /// Run the paper's experiments (suites × planners) and write `datasets/<profile>/eval/`.
    Eval(evaluation::Args),
    /// Draw the figures and write the Markdown report to `datasets/<profile>/report/`.
    Report(report::Args),
    /// The whole run: gen → train → eval → report, each stage skipped when up to date.
    Pipeline(pipeline::Args),
    /// In-process timings of the hot paths as one table (`cargo bench` for criterion's).
    Bench(bench::Args),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    init_tracing(cli.quiet);
    match cli.cmd {
        Cmd::Rs(args) => rs::run(args),
        Cmd::Gen(args) => generate::run(args, cli.quiet),
        Cmd::Verify(args) => verify::run(args, cli.quiet),
        Cmd::Merge(args) => merge::run(args),
        Cmd::Plan(args) => plan::run(args),
        Cmd::Fuzz(args) => fuzz::run(args),
        Cmd::Train(args) => train::run(args, cli.quiet),
        Cmd::C2g(args) => c2g::run(args),
        Cmd::Eval(args) => evaluation::run(args, cli.quiet),
        Cmd::Report(args) => report::run(args, cli.quiet),
        Cmd::Pipeline(args) => pipeline::run(args, cli.quiet),
        Cmd::Bench(args) => bench::run(args),
    }
}

fn init_tracing(quiet: bool) {
    let default = if quiet { "error" } else { "info" };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).init();
}

/// The repository root, found from this crate's manifest directory.
fn project_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}
