//! `cargo xtask verify`: checks datasets on disk with dataset-io's `verify` and
//! tree-sampler's triplet invariants; exits non-zero with the first problem.

use anyhow::{Result, bail};
use dataset_io::{TripletCheck, WorkspaceEntry};
use rs_curves::ReedsShepp;
use std::path::PathBuf;
use std::time::Instant;
use world::CollisionChecker;

/// Arguments of `cargo xtask verify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folders, or a profile's output folder (`datasets/<name>`: all its datasets).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Check only counts, checksums, schema and values, not the Reeds-Shepp and collision
    /// invariants.
    #[arg(long)]
    pub no_invariants: bool,
}

/// tree-sampler's invariants on every stored triplet: finite, cost at least the obstacle-free
/// Reeds-Shepp length, both poses collision-free, known sample kind.
pub struct TreeInvariants;

impl TripletCheck for TreeInvariants {
    type Prepared = (ReedsShepp, CollisionChecker);

    fn prepare(&self, entry: &WorkspaceEntry) -> Result<Self::Prepared, String> {
        let rs = ReedsShepp::new(entry.rho).map_err(|e| e.to_string())?;
        let checker =
            CollisionChecker::new(&entry.workspace, entry.rho).map_err(|e| e.to_string())?;
        Ok((rs, checker))
    }

    fn check(
        &self,
        (rs, checker): &Self::Prepared,
        pair: &[f64; 6],
        cost: f64,
        kind: u8,
    ) -> Result<(), String> {
        let t = crate::generate::triplet(pair, cost, kind)?;
        tree_sampler::check_triplet(rs, checker, &t).map_err(|e| e.to_string())
    }
}

/// Runs `cargo xtask verify`.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    let mut found = 0;
    for root in &args.dirs {
        let dirs = crate::generate::dataset_dirs(root);
        if dirs.is_empty() {
            bail!(
                "{} holds no dataset (no manifest.ron, and no adaptive/ or uniform/ folder with one)",
                root.display()
            );
        }
        for dir in dirs {
            found += 1;
            let start = Instant::now();
            let bar = if quiet {
                indicatif::ProgressBar::hidden()
            } else {
                indicatif::ProgressBar::new(0)
            };
            let mut progress = |done: usize, total: usize| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            };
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
