//! Side by side with OMPL: this crate's Reeds-Shepp `distance` (one call per pair), its
//! batched `distances` (one call for all pairs) and OMPL 1.5's
//! `ReedsSheppStateSpace::distance` (a C++ loop over the pairs) on the same seeded pairs, in
//! one process, on one thread.
//!
//! `cargo bench -p rs-curves --features ompl --bench vs_ompl` (needs OMPL 1.5: Debian's
//! `libompl-dev`). The pairs are uniform in a 20 × 20 box (±10ρ) with uniform headings, ρ = 1.
//! The three are timed in alternating rounds, so that load on a shared machine hits them
//! alike; each round runs every pair at least once and for at least 0.2 s. Reported: the
//! median over the rounds of this thread's CPU time per pair (from
//! `/proc/thread-self/schedstat`; wall time where that is missing), and the median of the
//! per-round ratios OMPL / single and OMPL / batched. OMPL's loop over the pairs
//! runs in C++ (`ompl/shim.cpp`), so no call crosses the language boundary per pair.
//!
//! Environment: `C2G_VS_OMPL_PAIRS` (default 4096), `C2G_VS_OMPL_ROUNDS` (default 9),
//! `C2G_VS_OMPL_SEED` (default 2021).
// The only unsafe code is the call into the C++ shim.
#![allow(unsafe_code, missing_docs, clippy::unwrap_used)]

use std::error::Error;
use std::ffi::c_void;
use std::hint::black_box;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};

unsafe extern "C" {
    fn c2g_ompl_rs_new(rho: f64) -> *mut c_void;
    fn c2g_ompl_rs_free(space: *mut c_void);
    fn c2g_ompl_rs_distances(space: *const c_void, poses: *const f64, n: usize, out: *mut f64);
}

/// An OMPL Reeds-Shepp state space, freed on drop.
struct Ompl(*mut c_void);

impl Ompl {
    fn new(rho: f64) -> Result<Ompl, Box<dyn Error>> {
        // SAFETY: the shim takes a plain double and returns an owned pointer or null.
        let p = unsafe { c2g_ompl_rs_new(rho) };
        if p.is_null() {
            Err("OMPL's ReedsSheppStateSpace could not be made".into())
        } else {
            Ok(Ompl(p))
        }
    }

    /// OMPL's distance of each pair of `poses` (six numbers a pair) into `out`.
    fn distances(&self, poses: &[f64], out: &mut [f64]) {
        let n = out.len().min(poses.len() / 6);
        // SAFETY: `self.0` is a live space from `c2g_ompl_rs_new`; `poses` holds at least
        // `6 n` doubles and `out` at least `n`; the shim reads and writes only those.
        unsafe { c2g_ompl_rs_distances(self.0, poses.as_ptr(), n, out.as_mut_ptr()) }
    }
}

impl Drop for Ompl {
    fn drop(&mut self) {
        // SAFETY: `self.0` came from `c2g_ompl_rs_new` and is freed once, here.
        unsafe { c2g_ompl_rs_free(self.0) }
    }
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// CPU time of the calling thread in nanoseconds.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Runs `pass` (one pass over `n` pairs) until at least 0.2 s have gone; returns the CPU (or
/// wall) time per pair and the wall time per pair, in ns.
fn time(n: usize, pass: &mut dyn FnMut()) -> (f64, f64) {
    let cpu0 = thread_cpu_ns();
    let start = Instant::now();
    let mut done = 0usize;
    while done == 0 || start.elapsed().as_secs_f64() < 0.2 {
        pass();
        done += n;
    }
    let wall = start.elapsed().as_secs_f64() * 1e9 / done as f64;
    let cpu = match (cpu0, thread_cpu_ns()) {
        (Some(c0), Some(c1)) => (c1 - c0) as f64 / done as f64,
        _ => wall,
    };
    (cpu, wall)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn Error>> {
    let n: usize = env_or("C2G_VS_OMPL_PAIRS", 4096).max(1);
    let rounds: usize = env_or("C2G_VS_OMPL_ROUNDS", 9).max(1);
    let seed: u64 = env_or("C2G_VS_OMPL_SEED", 2021);
    let rho = 1.0;
    let rs = ReedsShepp::new(rho)?;
    let ompl = Ompl::new(rho)?;

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pose = || {
        Pose::new(
            rng.random_range(-10.0..10.0) * rho,
            rng.random_range(-10.0..10.0) * rho,
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        )
    };
    let pairs: Vec<(Pose, Pose)> = (0..n).map(|_| (pose(), pose())).collect();
    let flat: Vec<f64> =
        pairs.iter().flat_map(|(a, b)| [a.x, a.y, a.theta, b.x, b.y, b.theta]).collect();

    // Agreement first: OMPL's path is a real path, so its length is never below the optimum;
    // it may be above it (OMPL rejects some exact words for rounding errors).
    let mut ours = vec![0.0; n];
    let mut theirs = vec![0.0; n];
    for (d, (a, b)) in ours.iter_mut().zip(&pairs) {
        *d = rs.distance(a, b)?;
    }
    ompl.distances(&flat, &mut theirs);
    let mut batched = vec![0.0; n];
    rs.distances(&pairs, &mut batched)?;
    let identical = ours.iter().zip(&batched).filter(|(o, b)| o.to_bits() == b.to_bits()).count();
    let tol = |d: f64| 1e-9 * (1.0 + d);
    let equal = ours.iter().zip(&theirs).filter(|(o, t)| (*o - *t).abs() <= tol(**o)).count();
    let ompl_longer = ours.iter().zip(&theirs).filter(|(o, t)| **t > **o + tol(**o)).count();
    let ompl_shorter = ours.iter().zip(&theirs).filter(|(o, t)| **t < **o - tol(**o)).count();

    let mut out = vec![0.0; n];
    let mut ours_pass = || {
        for ((a, b), d) in pairs.iter().zip(out.iter_mut()) {
            *d = rs.distance(black_box(a), black_box(b)).unwrap_or(f64::NAN);
        }
        black_box(&mut out);
    };
    let mut out_batch = vec![0.0; n];
    let mut batch_pass = || {
        rs.distances(black_box(&pairs), &mut out_batch).unwrap();
        black_box(&mut out_batch);
    };
    let mut out_ompl = vec![0.0; n];
    let mut ompl_pass = || {
        ompl.distances(black_box(&flat), &mut out_ompl);
        black_box(&mut out_ompl);
    };
    // Warm-up, then alternating rounds.
    ours_pass();
    batch_pass();
    ompl_pass();
    let (mut t_ours, mut t_batch, mut t_ompl) = (Vec::new(), Vec::new(), Vec::new());
    let (mut w_ours, mut w_batch, mut w_ompl) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ratio, mut ratio_batch) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (c1, w1) = time(n, &mut ours_pass);
        let (c3, w3) = time(n, &mut batch_pass);
        let (c2, w2) = time(n, &mut ompl_pass);
        t_ours.push(c1);
        t_batch.push(c3);
        t_ompl.push(c2);
        w_ours.push(w1);
        w_batch.push(w3);
        w_ompl.push(w2);
        ratio.push(c2 / c1);
        ratio_batch.push(c2 / c3);
    }
    let range =
        |r: &[f64]| r.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    let (lo, hi) = range(&ratio);
    let (blo, bhi) = range(&ratio_batch);
    println!("reeds-shepp distance, side by side with OMPL, one thread, one process");
    println!("batched distances bit-identical to distance: {identical} of {n}");
    println!(
        "pairs: {n} uniform in a 20 x 20 box (±10ρ), uniform headings, rho = {rho}, seed = {seed}"
    );
    println!(
        "agreement (|Δ| ≤ 1e-9 (1 + d)): {equal} of {n}; OMPL longer on {ompl_longer}, shorter on {ompl_shorter}"
    );
    let cpu = if thread_cpu_ns().is_some() { "thread CPU" } else { "wall (no thread CPU clock)" };
    println!("medians over {rounds} alternating rounds, {cpu} time per pair:");
    println!(
        "  rs-curves ReedsShepp::distance:      {:9.1} ns/pair (wall {:9.1})",
        median(&mut t_ours),
        median(&mut w_ours)
    );
    println!(
        "  rs-curves ReedsShepp::distances:     {:9.1} ns/pair (wall {:9.1}) (batched, one call)",
        median(&mut t_batch),
        median(&mut w_batch)
    );
    println!(
        "  OMPL ReedsSheppStateSpace::distance: {:9.1} ns/pair (wall {:9.1})",
        median(&mut t_ompl),
        median(&mut w_ompl)
    );
    println!(
        "  ratio OMPL / rs-curves distance:  {:.1}x (median of per-round ratios; range {lo:.1}x to {hi:.1}x)",
        median(&mut ratio)
    );
    println!(
        "  ratio OMPL / rs-curves distances: {:.1}x (median of per-round ratios; range {blo:.1}x to {bhi:.1}x)",
        median(&mut ratio_batch)
    );
    Ok(())
}
