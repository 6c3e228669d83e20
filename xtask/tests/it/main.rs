//! The xtask's integration tests: fault injection (killed runs, damaged files), determinism
//! across thread counts, and planner input robustness. The fault and determinism tests run
//! the real `xtask` binary on small profiles in temporary folders.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod determinism;
mod faults;
mod maps;
mod model;
mod planner;
mod regressions;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// A folder under the system's temporary folder, removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(label: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("c2g-it-{label}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The xtask binary with `-q`, its thread count fixed by `threads` (both `--threads`-less
/// rayon pools and the explicit ones follow `RAYON_NUM_THREADS`).
pub fn xtask(threads: usize) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.arg("-q").env("RAYON_NUM_THREADS", threads.to_string()).env_remove("RUST_LOG");
    c
}

/// Runs a command and returns its output, whatever its status.
pub fn output(mut c: Command) -> Output {
    c.output().unwrap()
}

/// Runs a command and panics with its output unless it succeeds.
pub fn ok(c: Command) -> String {
    let out = output(c);
    let text =
        format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "command failed ({}):\n{text}", out.status);
    text
}

/// Writes the `tiny` profile renamed to `name` with `edits` (text replacements) into `dir`
/// and returns its path.
pub fn profile(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("datasets/tiny.ron")).unwrap();
    text = text.replacen("name: \"tiny\"", &format!("name: \"{name}\""), 1);
    for (from, to) in edits {
        assert!(text.contains(from), "tiny.ron has no {from:?}");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Every file under `dir` by relative path, with its bytes.
pub fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        let mut entries: Vec<_> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Asserts that two folders hold the same files with the same bytes.
pub fn assert_same_tree(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>, what: &str) {
    let names = |t: &BTreeMap<String, Vec<u8>>| t.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(a), names(b), "{what}: different files");
    for (k, v) in a {
        assert!(b.get(k) == Some(v), "{what}: {k} differs");
    }
}

/// Copies a folder recursively.
pub fn copy_tree(from: &Path, to: &Path) {
    for (rel, bytes) in tree(from) {
        let p = to.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

/// The generation profile the fault and determinism tests share: `tiny` with one workspace
/// per shard (so that a killed run has several shards to keep and one in flight).
pub struct GenFixture {
    pub dir: TempDir,
    pub profile: PathBuf,
    /// An uninterrupted run on one thread.
    pub reference: PathBuf,
}

pub const GEN_EDITS: &[(&str, &str)] =
    &[("num_workspaces: 3", "num_workspaces: 12"), ("shard_size: 2", "shard_size: 1")];

/// Generates the shared reference dataset once.
pub fn gen_fixture() -> &'static GenFixture {
    static F: OnceLock<GenFixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = TempDir::new("gen");
        let profile = profile(dir.path(), "faults", GEN_EDITS);
        let reference = dir.path().join("reference");
        let mut c = xtask(1);
        c.args(["gen", "--threads", "1", "--profile"]).arg(&profile).arg("--out").arg(&reference);
        ok(c);
        GenFixture { dir, profile, reference }
    })
}

/// Training steps of the train fixture: long enough (about a second, a checkpoint every 10
/// steps) for a test to kill the run between two checkpoints.
pub const TRAIN_STEPS: u64 = 600;

/// A model folder's files that must be identical between runs: everything but the report
/// (wall-clock times, the step a run started from) and the loss curve's timing columns.
pub fn model_bytes(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut t = tree(dir);
    t.remove(hof_net::REPORT_FILE);
    if let Some(csv) = t.get_mut(hof_net::LOSS_CSV) {
        let text = String::from_utf8(std::mem::take(csv)).unwrap();
        let kept: Vec<String> =
            text.lines().map(|l| l.split(',').take(5).collect::<Vec<_>>().join(",")).collect();
        *csv = kept.join("\n").into_bytes();
    }
    t
}

/// `xtask train` of the fixture's profile on its reference dataset into `out`.
pub fn train_cmd(out: &Path, threads: usize, resume: bool) -> Command {
    let f = gen_fixture();
    let mut c = xtask(threads);
    c.args([
        "train",
        "--threads",
        &threads.to_string(),
        "--steps",
        &TRAIN_STEPS.to_string(),
        "--profile",
    ])
    .arg(&f.profile)
    .arg("--root")
    .arg(&f.reference)
    .arg("--out")
    .arg(out);
    if resume {
        c.arg("--resume");
    }
    c
}

/// An uninterrupted one-thread training run on the reference dataset, made once.
pub fn train_fixture() -> &'static Path {
    static T: OnceLock<PathBuf> = OnceLock::new();
    T.get_or_init(|| {
        let out = gen_fixture().dir.path().join("trained");
        ok(train_cmd(&out, 1, false));
        out
    })
}
