//! The driver of the c2g libFuzzer targets; the crate documentation is its README below.
#![doc = include_str!("../README.md")]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// What can go wrong while finding, building or running the fuzz targets.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FuzzError {
    /// The fuzz crate's manifest is not where the project keeps it.
    #[error("{} is missing: the fuzz crate lives there", manifest.display())]
    MissingCrate {
        /// The expected `fuzz/Cargo.toml`.
        manifest: PathBuf,
    },
    /// A file or folder could not be read, created or listed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done (`listing`, `creating`, `reading`).
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A program could not be started or waited for.
    #[error("running {program}: {source}")]
    Command {
        /// The program and what it was asked (`rustc -vV`, `cargo build`, a target binary).
        program: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// `rustc -vV` printed no `host:` line.
    #[error("no `host:` line in `{rustc} -vV`")]
    NoHostTriple {
        /// The compiler asked.
        rustc: String,
    },
    /// Cargo could not build the targets.
    #[error(
        "building the fuzz targets failed ({status}): see the compiler output above \
         (libfuzzer-sys also needs a C++ compiler: apt-get install build-essential)"
    )]
    BuildFailed {
        /// Cargo's exit status.
        status: String,
    },
    /// A requested target is not a file of `fuzz/fuzz_targets/`.
    #[error("no fuzz target `{name}` (targets: {})", targets.join(", "))]
    UnknownTarget {
        /// The name asked for.
        name: String,
        /// The targets there are.
        targets: Vec<String>,
    },
}

/// The sanitizer the targets are built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sanitizer {
    /// Coverage instrumentation only (the workspace forbids `unsafe`).
    None,
    /// AddressSanitizer as well (a nightly-only flag, built under `RUSTC_BOOTSTRAP=1`).
    Address,
}

/// The fuzz crate's folder, its target folder and the host triple.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// The project root (seed inputs are read from its `datasets/`, `docs/examples/` and
    /// `crates/world/data/`).
    pub root: PathBuf,
    /// `<root>/fuzz`: the fuzz crate, its `fuzz_targets/`, `seeds/`, `corpus/` and
    /// `artifacts/`.
    pub fuzz: PathBuf,
    /// Where the instrumented build goes: `fuzz/` under `CARGO_TARGET_DIR` or
    /// `<root>/target`; logs and temporary files of the runs go there too.
    pub target_dir: PathBuf,
    /// The host triple the targets are built for.
    pub triple: String,
}

impl Layout {
    /// The layout of the project at `root`, with the host triple from `rustc -vV` (`RUSTC`
    /// when set) and the target folder under `CARGO_TARGET_DIR` when set.
    pub fn find(root: &Path) -> Result<Layout, FuzzError> {
        let fuzz = root.join("fuzz");
        let manifest = fuzz.join("Cargo.toml");
        if !manifest.exists() {
            return Err(FuzzError::MissingCrate { manifest });
        }
        // A folder of its own: the instrumented build must not invalidate the normal one.
        let base =
            std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
        let target_dir = base.join("fuzz");
        Ok(Layout { root: root.to_path_buf(), fuzz, target_dir, triple: host_triple()? })
    }

    /// The built binary of target `name`.
    #[must_use]
    pub fn binary(&self, name: &str) -> PathBuf {
        self.target_dir.join(&self.triple).join("release").join(name)
    }

    /// Names of the targets: the `.rs` files of `fuzz/fuzz_targets/`, sorted.
    pub fn targets(&self) -> Result<Vec<String>, FuzzError> {
        let dir = self.fuzz.join("fuzz_targets");
        let entries = std::fs::read_dir(&dir).map_err(|source| FuzzError::Io {
            action: "listing",
            path: dir.clone(),
            source,
        })?;
        let mut names: Vec<String> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "rs"))
            .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect();
        names.sort();
        Ok(names)
    }

    /// The targets to run: `requested`, each checked to exist, or every target when it is
    /// empty.
    pub fn select(&self, requested: &[String]) -> Result<Vec<String>, FuzzError> {
        let all = self.targets()?;
        if let Some(name) = requested.iter().find(|t| !all.contains(t)) {
            return Err(FuzzError::UnknownTarget { name: name.clone(), targets: all });
        }
        Ok(if requested.is_empty() { all } else { requested.to_vec() })
    }

    /// Inputs a target starts from besides its corpus: `fuzz/seeds/<name>/` when it exists,
    /// and the project files the parser reads (the profiles for `profile_ron`, the example
    /// maps for `map_yaml`, the reference problems for `problem_json`).
    #[must_use]
    pub fn seeds(&self, name: &str) -> Vec<PathBuf> {
        let mut seeds = Vec::new();
        let committed = self.fuzz.join("seeds").join(name);
        if committed.is_dir() {
            seeds.push(committed);
        }
        match name {
            "profile_ron" => seeds.push(self.root.join("datasets")),
            // The example maps (their YAML files; the rest of the folder is JSON and images).
            "map_yaml" => seeds.push(self.root.join("docs/examples")),
            // The reference problems, kept once in the world crate.
            "problem_json" => seeds.push(self.root.join("crates/world/data")),
            _ => {}
        }
        seeds
    }
}

/// The host triple, from `rustc -vV`.
fn host_triple() -> Result<String, FuzzError> {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(&rustc)
        .arg("-vV")
        .output()
        .map_err(|source| FuzzError::Command { program: format!("{rustc} -vV"), source })?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| l.strip_prefix("host: "))
        .map(str::to_owned)
        .ok_or(FuzzError::NoHostTriple { rustc })
}

/// The largest input libFuzzer should try for a target: the RS target reads 63 bytes, the
/// edit-script targets about 16 operations, the parsers whole documents.
#[must_use]
pub fn max_len(target: &str) -> usize {
    match target {
        "rs_curves" => 64,
        "dataset_shard" | "model_files" => 256,
        _ => 4096,
    }
}

/// The RUSTFLAGS cargo-fuzz would pass, for the stable toolchain.
#[must_use]
pub fn rustflags(sanitizer: Sanitizer) -> String {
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
    if sanitizer == Sanitizer::Address {
        f.push("-Zsanitizer=address");
    }
    f.join(" ")
}

/// Builds `targets` (release, `--locked`, for the host triple so that RUSTFLAGS reach only
/// the target code, not build scripts); cargo's output goes to this process's.
pub fn build(layout: &Layout, targets: &[String], sanitizer: Sanitizer) -> Result<(), FuzzError> {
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
        .env("RUSTFLAGS", rustflags(sanitizer))
        .env_remove("CARGO_ENCODED_RUSTFLAGS");
    for t in targets {
        cmd.arg("--bin").arg(t);
    }
    if sanitizer != Sanitizer::None {
        cmd.env("RUSTC_BOOTSTRAP", "1");
    }
    let program = format!("{cargo} build for the fuzz crate");
    let status = cmd.status().map_err(|source| FuzzError::Command { program, source })?;
    if !status.success() {
        return Err(FuzzError::BuildFailed { status: status.to_string() });
    }
    Ok(())
}

/// How long and how widely [`fuzz_target`] runs a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FuzzConfig {
    /// Seconds to fuzz the target.
    pub seconds: u64,
    /// Fuzzing processes, sharing one corpus (at least 1).
    pub jobs: usize,
    /// Restarts of a process after a finding before the target stops.
    pub max_findings: usize,
}

/// What one target's run found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TargetReport {
    /// Target name.
    pub name: String,
    /// Inputs executed, over every process.
    pub executions: u64,
    /// Wall seconds fuzzed.
    pub seconds: f64,
    /// Inputs in the corpus afterwards.
    pub corpus: usize,
    /// Artifact files written by this run (crashes, timeouts, out-of-memory inputs).
    pub findings: Vec<PathBuf>,
    /// The first lines that explain each finding (the panic message).
    pub messages: Vec<String>,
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
    fn spawn(&self, seconds: u64, seed: u64, log: &Path) -> Result<Child, FuzzError> {
        let io = |action, source| FuzzError::Io { action, path: log.to_path_buf(), source };
        let log_file = std::fs::File::create(log).map_err(|e| io("creating", e))?;
        let stdout = log_file.try_clone().map_err(|e| io("creating", e))?;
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
            .stdout(stdout)
            .stderr(log_file);
        cmd.spawn().map_err(|source| FuzzError::Command {
            program: format!("starting {}", self.bin.display()),
            source,
        })
    }
}

/// Executions reported by one libFuzzer log (`stat::number_of_executed_units`).
#[must_use]
pub fn executions(log: &str) -> u64 {
    log.lines()
        .filter_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
        .filter_map(|v| v.trim().parse::<u64>().ok())
        .sum()
}

/// The lines of a log that say what went wrong: each distinct panic with its message (at
/// most 400 characters), libFuzzer's errors other than the deadly-signal line, and
/// AddressSanitizer's.
#[must_use]
pub fn finding_lines(log: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut lines = log.lines();
    while let Some(l) = lines.next() {
        if let Some(i) = l.find("panicked at") {
            // The panic message is on the next line.
            let msg = lines.next().unwrap_or_default();
            let at = l.get(i..).unwrap_or(l);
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

/// Fuzzes target `name` (built by [`build`]) for `config.seconds` with `config.jobs`
/// processes; a process that finds something is restarted (up to `config.max_findings`
/// times) with the time left, and a process still running a minute past the deadline is
/// killed.
pub fn fuzz_target(
    layout: &Layout,
    name: &str,
    config: &FuzzConfig,
) -> Result<TargetReport, FuzzError> {
    let FuzzConfig { seconds, jobs, max_findings } = *config;
    let bin = layout.binary(name);
    let corpus = layout.fuzz.join("corpus").join(name);
    let artifacts = layout.fuzz.join("artifacts").join(name);
    let logs = layout.target_dir.join("logs").join(name);
    let tmp = layout.target_dir.join("tmp").join(name);
    for d in [&corpus, &artifacts, &logs, &tmp] {
        std::fs::create_dir_all(d).map_err(|source| FuzzError::Io {
            action: "creating",
            path: d.clone(),
            source,
        })?;
    }
    let seeds = layout.seeds(name);
    let before: BTreeSet<PathBuf> = list_files(&artifacts).into_iter().collect();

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
            let status = w.child.try_wait().map_err(|source| FuzzError::Command {
                program: format!("waiting for {}", bin.display()),
                source,
            })?;
            let Some(status) = status else {
                still.push(w);
                continue;
            };
            let text = std::fs::read_to_string(&w.log).unwrap_or_default();
            report.executions += executions(&text);
            let found = !status.success() && !over;
            if found {
                findings += 1;
                report.messages.extend(finding_lines(&text));
            }
            let left = deadline.saturating_duration_since(Instant::now()).as_secs();
            if found && left > 1 && w.restarts < max_findings && findings <= max_findings * jobs {
                let restarts = w.restarts + 1;
                let seed = w.seed + 1000 * restarts as u64;
                let log = logs.join(format!("job-{}-{restarts}.log", w.seed - 1));
                let child = launch.spawn(left, seed, &log)?;
                still.push(Worker { child, log, seed: w.seed, restarts });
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn layout(root: &Path) -> Layout {
        Layout {
            root: root.to_path_buf(),
            fuzz: root.join("fuzz"),
            target_dir: root.join("target/fuzz"),
            triple: "test-triple".into(),
        }
    }

    #[test]
    fn the_project_layout_lists_and_selects_its_targets() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let l = layout(&root);
        let all = l.targets().unwrap();
        for t in ["profile_ron", "map_yaml", "rs_curves"] {
            assert!(all.contains(&t.to_string()), "{all:?}");
        }
        assert_eq!(l.select(&[]).unwrap(), all);
        assert_eq!(l.select(&["map_yaml".into()]).unwrap(), ["map_yaml"]);
        let e = l.select(&["nope".into()]).unwrap_err();
        assert!(e.to_string().starts_with("no fuzz target `nope` (targets: "), "{e}");
        assert_eq!(l.seeds("profile_ron").last(), Some(&root.join("datasets")));
        assert!(l.binary("x").ends_with("target/fuzz/test-triple/release/x"));
        let missing = tempfile::tempdir().unwrap();
        let e = Layout::find(missing.path()).unwrap_err();
        assert!(matches!(e, FuzzError::MissingCrate { .. }), "{e}");
    }

    #[test]
    fn logs_give_executions_and_distinct_findings() {
        let log = "stat::number_of_executed_units: 10\nstat::number_of_executed_units: x\n\
                   thread 'a' panicked at src/a.rs:1:2:\nboom\n\
                   thread 'b' panicked at src/a.rs:1:2:\nboom\n\
                   ==1== ERROR: libFuzzer: deadly signal\n\
                   ==1== ERROR: libFuzzer: timeout after 10 seconds\n";
        assert_eq!(executions(log), 10);
        assert_eq!(
            finding_lines(log),
            ["panicked at src/a.rs:1:2: boom", "==1== ERROR: libFuzzer: timeout after 10 seconds"]
        );
        assert_eq!((max_len("dataset_shard"), max_len("profile_ron")), (256, 4096));
        assert!(!rustflags(Sanitizer::None).contains("-Zsanitizer"));
    }

    /// A stand-in for a libFuzzer binary: every process reports 21 executions; with `crash`
    /// it writes an artifact where `-artifact_prefix` says, prints a panic and fails.
    #[cfg(unix)]
    fn fake_target(l: &Layout, name: &str, crash: bool) {
        use std::os::unix::fs::PermissionsExt;
        let bin = l.binary(name);
        std::fs::create_dir_all(bin.parent().unwrap()).unwrap();
        let mut script = String::from("#!/bin/sh\necho 'stat::number_of_executed_units: 21'\n");
        if crash {
            script.push_str(
                "for a in \"$@\"; do case \"$a\" in -artifact_prefix=*) p=\"${a#-artifact_prefix=}\";; esac; done\n\
                 touch \"${p}crash-$$\"\necho \"thread 'main' panicked at src/t.rs:3:4:\"\necho 'bad input'\nexit 1\n",
            );
        }
        std::fs::write(&bin, script).unwrap();
        std::fs::set_permissions(&bin, std::fs::Permissions::from_mode(0o755)).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_run_sums_its_processes_and_reports_new_artifacts() {
        let tmp = tempfile::tempdir().unwrap();
        let l = layout(tmp.path());
        fake_target(&l, "clean", false);
        fake_target(&l, "crashy", true);
        let config = FuzzConfig { seconds: 1, jobs: 2, max_findings: 2 };
        let clean = fuzz_target(&l, "clean", &config).unwrap();
        assert_eq!((clean.executions, clean.findings.len()), (42, 0));
        assert!(clean.messages.is_empty());
        let crashy = fuzz_target(&l, "crashy", &config).unwrap();
        // Too little time is left for restarts: one finding per process.
        assert_eq!((crashy.executions, crashy.findings.len()), (42, 2), "{crashy:?}");
        assert_eq!(crashy.messages, ["panicked at src/t.rs:3:4: bad input"; 2]);
        // A second run reports only the artifacts it wrote itself.
        let again = fuzz_target(&l, "crashy", &config).unwrap();
        assert_eq!(again.findings.len(), 2);
        assert!(again.findings.iter().all(|f| !crashy.findings.contains(f)));
    }
}
