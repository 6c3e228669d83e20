//! `cargo xtask verify`: checks datasets on disk with dataset-io's `verify` and
//! tree-sampler's triplet invariants (`runs::TreeInvariants`); exits non-zero with the first
//! problem.

use anyhow::{Result, bail};
use runs::{Layout, TreeInvariants};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `cargo xtask verify`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Dataset folders, or a profile's output folder (`datasets/<name>`: all its datasets).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Check only counts, checksums, schema and values, not the Reeds-Shepp and collision
    /// invariants.
    #[arg(long)]
    no_invariants: bool,
}

/// Runs `cargo xtask verify`.
pub(crate) fn run(args: Args, quiet: bool) -> Result<()> {
    let mut found = 0;
    for root in &args.dirs {
        let dirs = Layout::new(root).existing_datasets();
        if dirs.is_empty() {
            bail!(
                "{} holds no dataset (no manifest.ron, and no adaptive/ or uniform/ folder with one)",
                root.display()
            );
        }
        for dir in dirs {
            found += 1;
            let start = Instant::now();
            let bar = crate::console::bar(quiet, "{wide_bar} {pos}/{len}");
            let mut progress = |done: usize, total: usize| crate::console::set(&bar, done, total);
            let report = if args.no_invariants {
                dataset_io::verify_with_progress(&dir, &dataset_io::NoCheck, &mut progress)
            } else {
                dataset_io::verify_with_progress(&dir, &TreeInvariants, &mut progress)
            };
            bar.finish_and_clear();
            let report = report?;
            let checks = if args.no_invariants { "" } else { "; triplet invariants hold" };
            println!("{report}{checks} ({:.1} s)", start.elapsed().as_secs_f64());
        }
    }
    if found == 0 {
        bail!("no dataset found");
    }
    Ok(())
}
