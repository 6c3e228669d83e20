//! `cargo xtask rs`: Reeds-Shepp lengths and paths for a CSV of pose pairs, or a timing.

use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Dubins, Pose, ReedsShepp};

/// Arguments of `cargo xtask rs`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("mode").required(true).args(["csv", "bench"])))]
pub(crate) struct Args {
    /// CSV of `x0,y0,th0,x1,y1,th1,rho` rows (a header line and extra columns are allowed);
    /// writes those columns plus `length` and `path` to stdout.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Time N random pairs in a ±10ρ box in process and print ns per pair.
    #[arg(long, value_name = "N")]
    bench: Option<usize>,
    /// Seed of the random pairs of `--bench`.
    #[arg(long, default_value_t = 2021)]
    seed: u64,
    /// Turning radius of `--bench`.
    #[arg(long, default_value_t = 1.0)]
    rho: f64,
}

/// Runs `cargo xtask rs`.
pub(crate) fn run(args: Args) -> anyhow::Result<()> {
    match (args.csv, args.bench) {
        (Some(path), _) => csv(&path),
        (None, Some(n)) => bench(n, args.seed, args.rho),
        (None, None) => bail!("give --csv FILE or --bench N"),
    }
}

const COLUMNS: [&str; 7] = ["x0", "y0", "th0", "x1", "y1", "th1", "rho"];

/// Solves every row of `path` and writes the CSV to stdout.
fn csv(path: &PathBuf) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    if closed(writeln!(out, "{},length,path", COLUMNS.join(",")))? {
        return Ok(());
    }
    let mut line_buf = String::new();
    let mut rows = 0usize;
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        // A first line whose first field is not a number is a header.
        if i == 0 && fields.first().is_some_and(|f| f.parse::<f64>().is_err()) {
            continue;
        }
        let v = crate::console::numbers(path, lineno, &fields, &COLUMNS)?;
        let at = |e: rs_curves::RsError| anyhow::anyhow!("{}:{lineno}: {e}", path.display());
        let rs = ReedsShepp::new(v[6]).map_err(at)?;
        let a = Pose { x: v[0], y: v[1], theta: v[2] };
        let b = Pose { x: v[3], y: v[4], theta: v[5] };
        let p = rs.shortest_path(&a, &b).map_err(at)?;
        line_buf.clear();
        write!(line_buf, "{},{},{}", fields[..7].join(","), p.length(), p)?;
        if closed(writeln!(out, "{line_buf}"))? {
            return Ok(());
        }
        rows += 1;
    }
    if closed(out.flush())? {
        return Ok(());
    }
    tracing::info!(rows, "solved");
    Ok(())
}

/// Whether a write failed because the reader went away (`| head`): then stop quietly.
fn closed(r: std::io::Result<()>) -> anyhow::Result<bool> {
    match r {
        Ok(()) => Ok(false),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(true),
        Err(e) => Err(e.into()),
    }
}

/// Times `n` seeded random pairs: length only, full path, and Dubins.
fn bench(n: usize, seed: u64, rho: f64) -> anyhow::Result<()> {
    if n == 0 {
        bail!("--bench N needs N > 0");
    }
    let rs = ReedsShepp::new(rho)?;
    let dubins = Dubins::new(rho)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pose = |rng: &mut ChaCha8Rng| {
        Pose::new(
            rng.random_range(-10.0..10.0) * rho,
            rng.random_range(-10.0..10.0) * rho,
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        )
    };
    let pairs: Vec<(Pose, Pose)> = (0..n).map(|_| (pose(&mut rng), pose(&mut rng))).collect();
    // Each measurement runs over all pairs at least once and for at least 0.3 s. Wall time
    // and this thread's CPU time (from /proc, where available) are both reported: on a
    // shared machine the CPU time is the steadier of the two.
    let time = |f: &mut dyn FnMut(&Pose, &Pose) -> anyhow::Result<f64>| -> anyhow::Result<(f64, Option<f64>)> {
        let mut sink = 0.0;
        for (a, b) in pairs.iter().take(1000) {
            sink += f(a, b)?; // Warm-up.
        }
        let cpu0 = thread_cpu_ns();
        let start = Instant::now();
        let mut done = 0usize;
        while done == 0 || start.elapsed().as_secs_f64() < 0.3 {
            for (a, b) in &pairs {
                sink += f(std::hint::black_box(a), std::hint::black_box(b))?;
            }
            done += pairs.len();
        }
        let wall = start.elapsed().as_secs_f64() * 1e9 / done as f64;
        let cpu = match (cpu0, thread_cpu_ns()) {
            (Some(c0), Some(c1)) => Some((c1 - c0) as f64 / done as f64),
            _ => None,
        };
        std::hint::black_box(sink);
        Ok((wall, cpu))
    };
    let fmt = |(wall, cpu): (f64, Option<f64>)| match cpu {
        Some(c) => format!("{wall:8.1} ns/pair wall, {c:8.1} ns/pair cpu"),
        None => format!("{wall:8.1} ns/pair wall"),
    };
    let dist = time(&mut |a, b| Ok(rs.distance(a, b)?))?;
    let path = time(&mut |a, b| Ok(rs.shortest_path(a, b)?.length()))?;
    let dub = time(&mut |a, b| Ok(dubins.distance(a, b)?))?;
    let dub_path = time(&mut |a, b| Ok(dubins.shortest_path(a, b)?.length()))?;
    // One checked pass: the two queries must agree on every pair.
    let mut total = 0.0;
    for (a, b) in &pairs {
        let d = rs.distance(a, b)?;
        let p = rs.shortest_path(a, b)?;
        if (d - p.length()).abs() > 1e-12 * (rho + d) {
            bail!("length-only {d} and full path {} disagree for {a:?} -> {b:?}", p.length());
        }
        total += d;
    }
    let mut report = String::new();
    writeln!(report, "pairs: {n} random in a ±10ρ box, rho = {rho}, seed = {seed}, one thread")?;
    writeln!(report, "reeds-shepp length only: {}", fmt(dist))?;
    writeln!(report, "reeds-shepp full path:   {}", fmt(path))?;
    writeln!(report, "dubins length only:      {}", fmt(dub))?;
    writeln!(report, "dubins full path:        {}", fmt(dub_path))?;
    writeln!(report, "mean reeds-shepp length: {:.9} (a checksum of the pairs)", total / n as f64)?;
    closed(std::io::stdout().lock().write_all(report.as_bytes()))?;
    Ok(())
}

/// CPU time of the calling thread in nanoseconds, from `/proc/thread-self/schedstat`.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}
