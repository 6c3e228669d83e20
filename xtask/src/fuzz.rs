//! `cargo xtask fuzz`: builds the libFuzzer targets in `fuzz/` with coverage instrumentation
//! on the stable toolchain, runs each for a bounded time on every core, and reports
//! executions and findings (crashes, timeouts, out-of-memory inputs) per target.
//!
//! It needs no cargo-fuzz: it passes the same instrumentation flags cargo-fuzz passes
//! (`-Cpasses=sancov-module` and the `sanitizer-coverage` LLVM options, all stable) and
//! drives the libFuzzer binaries itself. libfuzzer-sys compiles libFuzzer from its bundled
//! C++ sources, so a C++ compiler must be installed (`build-essential` on Debian). With
//! `--sanitizer address` the targets are also built with AddressSanitizer, a nightly-only
//! flag that the stable compiler accepts under `RUSTC_BOOTSTRAP=1` (set for that build only).

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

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

/// The fuzz crate's folder, its target folder, and the host triple.
struct Layout {
    fuzz: PathBuf,
    target_dir: PathBuf,
    triple: String,
}

impl Layout {
    fn find() -> Result<Layout> {
        let root = crate::project_root();
        let fuzz = root.join("fuzz");
        if !fuzz.join("Cargo.toml").exists() {
            bail!("{} is missing: the fuzz crate lives there", fuzz.join("Cargo.toml").display());
        }
        // A folder of its own: the instrumented build must not invalidate the normal one.
        let base =
            std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
        let target_dir = base.join("fuzz");
        Ok(Layout { fuzz, target_dir, triple: host_triple()? })
    }

    fn binary(&self, name: &str) -> PathBuf {
        self.target_dir.join(&self.triple).join("release").join(name)
    }
}

/// The host triple, from `rustc -vV`.
fn host_triple() -> Result<String> {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out =
        Command::new(&rustc).arg("-vV").output().with_context(|| format!("running {rustc} -vV"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| l.strip_prefix("host: "))
        .map(str::to_owned)
        .with_context(|| format!("no `host:` line in `{rustc} -vV`"))
}

/// Names of the targets: the files of `fuzz/fuzz_targets/`.
fn all_targets(fuzz: &Path) -> Result<Vec<String>> {
    let dir = fuzz.join("fuzz_targets");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .with_context(|| format!("listing {}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    Ok(names)
}

/// The largest input libFuzzer should try for a target: the RS target reads 63 bytes, the
/// edit-script targets about 16 operations, the parsers whole documents.
fn max_len(target: &str) -> usize {
    match target {
        "rs_curves" => 64,
        "dataset_shard" | "model_files" => 256,
        _ => 4096,
    }
}

/// The RUSTFLAGS cargo-fuzz would pass, for the stable toolchain.
fn rustflags(sanitizer: &str) -> Result<String> {
    let mut f = vec![
        "-Cpasses=sancov-module",
        "-Cllvm-args=-sanitizer-coverage-level=4",
        "-Cllvm-args=-sanitizer-coverage-inline-8bit-counters",
        "-Cllvm-args=-sanitizer-coverage-pc-table",
        "-Cllvm-args=-sanitizer-coverage-trace-compares",
        "-Cllvm-args=-sanitizer-coverage-stack-depth",
        "--cfg",
        "fuzzing",
        "-Cdebug-assertions",
        "-Coverflow-checks",
        "-Cforce-frame-pointers=yes",
    ];
    match sanitizer {
        "none" => {}
        "address" => f.push("-Zsanitizer=address"),
        other => bail!("--sanitizer {other}: use `none` or `address`"),
    }
    Ok(f.join(" "))
}

/// Builds the chosen targets.
fn build(layout: &Layout, targets: &[String], sanitizer: &str) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.arg("build")
        .arg("--release")
        .arg("--locked")
        .arg("--manifest-path")
        .arg(layout.fuzz.join("Cargo.toml"))
        // With an explicit target, RUSTFLAGS reach only the target code, not build scripts.
        .arg("--target")
        .arg(&layout.triple)
        .env("CARGO_TARGET_DIR", &layout.target_dir)
        .env("RUSTFLAGS", rustflags(sanitizer)?)
        .env_remove("CARGO_ENCODED_RUSTFLAGS");
    for t in targets {
        cmd.arg("--bin").arg(t);
    }
    if sanitizer != "none" {
        cmd.env("RUSTC_BOOTSTRAP", "1");
    }
    tracing::info!("building {} fuzz targets into {}", targets.len(), layout.target_dir.display());
    let status =
        cmd.status().with_context(|| format!("running {cargo} build for the fuzz crate"))?;
    if !status.success() {
        bail!(
            "building the fuzz targets failed ({status}): see the compiler output above \
             (libfuzzer-sys also needs a C++ compiler: apt-get install build-essential)"
        );
    }
    Ok(())
}

/// What one target's run found.
#[derive(Debug, Default)]
pub(crate) struct TargetReport {
    /// Target name.
    name: String,
    /// Inputs executed, over every process.
    executions: u64,
    /// Wall seconds fuzzed.
    seconds: f64,
    /// Inputs in the corpus afterwards.
    corpus: usize,
    /// Artifact files written by this run (crashes, timeouts, out-of-memory inputs).
    findings: Vec<PathBuf>,
    /// The first lines that explain each finding (the panic message).
    messages: Vec<String>,
}

/// One running libFuzzer process.
struct Worker {
    child: Child,
    log: PathBuf,
    seed: u64,
    restarts: usize,
}

/// Everything that stays the same across one target's processes.
struct Launch<'a> {
    bin: &'a Path,
    name: &'a str,
    corpus: &'a Path,
    seeds: &'a [PathBuf],
    artifacts: &'a Path,
    tmp: &'a Path,
}

impl Launch<'_> {
    /// Starts one libFuzzer process for `seconds` with random seed `seed`, logging to `log`.
    fn spawn(&self, seconds: u64, seed: u64, log: &Path) -> Result<Child> {
        let log_file =
            std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
        let mut cmd = Command::new(self.bin);
        cmd.arg(self.corpus);
        for s in self.seeds {
            cmd.arg(s);
        }
        cmd.arg(format!("-max_total_time={}", seconds.max(1)))
            .arg(format!("-seed={seed}"))
            .arg(format!("-max_len={}", max_len(self.name)))
            .arg(format!("-artifact_prefix={}/", self.artifacts.display()))
            .arg("-print_final_stats=1")
            .arg("-timeout=10")
            .arg("-rss_limit_mb=2048")
            .env("TMPDIR", self.tmp)
            .env("RUST_BACKTRACE", "0")
            .stdin(Stdio::null())
            .stdout(log_file.try_clone()?)
            .stderr(log_file);
        cmd.spawn().with_context(|| format!("starting {}", self.bin.display()))
    }
}

/// Executions reported by one libFuzzer log (`stat::number_of_executed_units`).
fn executions(log: &str) -> u64 {
    log.lines()
        .filter_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
        .filter_map(|v| v.trim().parse::<u64>().ok())
        .sum()
}

/// The lines of a log that say what went wrong.
fn finding_lines(log: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut lines = log.lines();
    while let Some(l) = lines.next() {
        if l.contains("panicked at") {
            // The panic message is on the next line.
            let msg = lines.next().unwrap_or_default();
            let at = l.find("panicked at").map_or(l, |i| &l[i..]);
            let line = format!("{at} {}", msg.chars().take(400).collect::<String>());
            if !out.contains(&line) {
                out.push(line);
            }
        } else if l.contains("ERROR: libFuzzer") && !l.contains("deadly signal")
            || l.contains("ERROR: AddressSanitizer")
        {
            out.push(l.chars().take(400).collect());
        }
    }
    out
}

fn list_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|it| it.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// Fuzzes one target for `seconds` with `jobs` processes; a process that finds something is
/// restarted (up to `max_findings` times) with the time left.
fn fuzz_target(
    layout: &Layout,
    name: &str,
    seconds: u64,
    jobs: usize,
    max_findings: usize,
) -> Result<TargetReport> {
    let bin = layout.binary(name);
    let corpus = layout.fuzz.join("corpus").join(name);
    let artifacts = layout.fuzz.join("artifacts").join(name);
    let logs = layout.target_dir.join("logs").join(name);
    let tmp = layout.target_dir.join("tmp").join(name);
    for d in [&corpus, &artifacts, &logs, &tmp] {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let mut seeds = Vec::new();
    let committed = layout.fuzz.join("seeds").join(name);
    if committed.is_dir() {
        seeds.push(committed);
    }
    if name == "profile_ron" {
        seeds.push(crate::project_root().join("datasets"));
    }
    if name == "map_yaml" {
        // The example maps (their YAML files; the rest of the folder is JSON and images).
        seeds.push(crate::project_root().join("docs/examples"));
    }
    if name == "problem_json" {
        // The reference problems, kept once in the world crate.
        seeds.push(crate::project_root().join("crates/world/data"));
    }
    let before: std::collections::BTreeSet<PathBuf> = list_files(&artifacts).into_iter().collect();

    let start = Instant::now();
    let deadline = start + Duration::from_secs(seconds);
    let mut report = TargetReport { name: name.to_owned(), ..TargetReport::default() };
    let launch = Launch {
        bin: &bin,
        name,
        corpus: &corpus,
        seeds: &seeds,
        artifacts: &artifacts,
        tmp: &tmp,
    };
    let mut workers = Vec::new();
    for i in 0..jobs {
        let log = logs.join(format!("job-{i}-0.log"));
        let seed = 1 + i as u64;
        let child = launch.spawn(seconds, seed, &log)?;
        workers.push(Worker { child, log, seed, restarts: 0 });
    }
    let mut findings = 0;
    while !workers.is_empty() {
        std::thread::sleep(Duration::from_millis(200));
        let mut still = Vec::new();
        for mut w in workers {
            let over = Instant::now() > deadline + Duration::from_secs(60);
            if over {
                let _ = w.child.kill();
            }
            match w.child.try_wait()? {
                None => still.push(w),
                Some(status) => {
                    let text = std::fs::read_to_string(&w.log).unwrap_or_default();
                    report.executions += executions(&text);
                    let found = !status.success() && !over;
                    if found {
                        findings += 1;
                        report.messages.extend(finding_lines(&text));
                    }
                    let left = deadline.saturating_duration_since(Instant::now()).as_secs();
                    if found
                        && left > 1
                        && w.restarts < max_findings
                        && findings <= max_findings * jobs
                    {
                        let restarts = w.restarts + 1;
                        let seed = w.seed + 1000 * restarts as u64;
                        let log = logs.join(format!("job-{}-{restarts}.log", w.seed - 1));
                        let child = launch.spawn(left, seed, &log)?;
                        still.push(Worker { child, log, seed: w.seed, restarts });
                    }
                }
            }
        }
        workers = still;
    }
    report.seconds = start.elapsed().as_secs_f64();
    report.corpus = list_files(&corpus).len();
    report.findings = list_files(&artifacts).into_iter().filter(|p| !before.contains(p)).collect();
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(report)
}

/// Runs `cargo xtask fuzz`.
pub(crate) fn run(args: Args) -> Result<()> {
    let layout = Layout::find()?;
    let all = all_targets(&layout.fuzz)?;
    let targets = if args.target.is_empty() { all.clone() } else { args.target.clone() };
    for t in &targets {
        if !all.contains(t) {
            bail!("no fuzz target `{t}` (targets: {})", all.join(", "));
        }
    }
    build(&layout, &targets, &args.sanitizer)?;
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
    let mut reports = Vec::new();
    for t in &targets {
        tracing::info!("fuzzing {t} for {} s on {jobs} processes", args.seconds);
        let r = fuzz_target(&layout, t, args.seconds, jobs, args.max_findings)?;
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
