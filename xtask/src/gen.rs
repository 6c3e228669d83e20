//! `cargo xtask gen`: generates a profile's adaptive and uniform datasets (training and
//! held-out), in parallel over workspaces, resumably, optionally as one slice of N.

use crate::profile::{Profile, ProfileSource, Stream};
use anyhow::{Context, Result, bail};
use dataset_io::{
    Dataset, DatasetKind, DatasetWriter, Manifest, ManifestHeader, ShardData, Slice, Split,
    WorkspaceEntry, sha256_hex,
};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rs_curves::Pose;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;
use tree_sampler::{GenStats, Histogram, SampleKind, Triplet};

/// Arguments of `cargo xtask gen`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    pub profile: String,
    /// Generate only slice K of N (0-based K), e.g. one job of a Slurm array; join the
    /// slices with `cargo xtask merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output folder (default `datasets/<profile>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `cargo xtask gen`.
pub fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let slice = match args.shard.as_deref() {
        Some(s) => Slice::parse(s)?,
        None => Slice::WHOLE,
    };
    let threads = match args.threads {
        Some(0) => bail!("--threads 0: need at least one thread"),
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let out = args.out.unwrap_or_else(|| src.profile.output_dir());
    if !quiet {
        eprintln!(
            "gen: profile {} from {}, writing to {}",
            src.profile.name,
            src.origin,
            out.display()
        );
    }
    let summary = generate(&src, &Options { slice, threads, out, quiet })?;
    println!("{summary}");
    Ok(())
}

/// How to run one generation.
#[derive(Debug, Clone)]
pub struct Options {
    /// Which slice of the shards.
    pub slice: Slice,
    /// Worker threads.
    pub threads: usize,
    /// The profile's output folder.
    pub out: PathBuf,
    /// No progress bar.
    pub quiet: bool,
}

/// The folder of one dataset inside a profile's output folder.
#[must_use]
pub fn dataset_dir(out: &Path, split: Split, kind: DatasetKind) -> PathBuf {
    match split {
        Split::Train => out.join(kind.as_str()),
        Split::Validation => out.join("validation").join(kind.as_str()),
    }
}

/// Every dataset folder of a profile's output folder that exists, or `root` itself when it
/// is a dataset folder.
#[must_use]
pub fn dataset_dirs(root: &Path) -> Vec<PathBuf> {
    let is_dataset = |d: &Path| {
        std::fs::read_dir(d).is_ok_and(|mut it| {
            it.any(|e| {
                e.is_ok_and(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    n == "manifest.ron"
                        || n.starts_with("manifest.part-")
                        || n.starts_with("inprogress.manifest")
                })
            })
        })
    };
    if is_dataset(root) {
        return vec![root.to_path_buf()];
    }
    let mut out = Vec::new();
    for split in [Split::Train, Split::Validation] {
        for kind in [DatasetKind::Adaptive, DatasetKind::Uniform] {
            let d = dataset_dir(root, split, kind);
            if is_dataset(&d) {
                out.push(d);
            }
        }
    }
    out
}

/// Names of the sample kinds by code, as tree-sampler defines them.
fn sample_kind_names() -> Vec<String> {
    (0..=u8::MAX).map_while(SampleKind::from_code).map(|k| format!("{k:?}")).collect()
}

/// SHA-256 of the profile sections that determine the data (seed, ρ, workspaces, dataset,
/// sampler), so that editing a profile's other sections keeps generated data valid.
pub fn data_fingerprint(p: &Profile) -> Result<String> {
    let key = (p.seed, p.rho, &p.workspaces, &p.dataset, &p.sampler);
    let text = ron::to_string(&key).context("serialising the profile's data sections")?;
    Ok(sha256_hex(text.as_bytes()))
}

/// The manifest header of one dataset of a profile.
fn header(src: &ProfileSource, split: Split, kind: DatasetKind) -> Result<ManifestHeader> {
    let p = &src.profile;
    let range = match split {
        Split::Train => p.train_workspaces(),
        Split::Validation => p.validation_workspaces(),
    };
    let version = env!("CARGO_PKG_VERSION").to_owned();
    Ok(ManifestHeader {
        profile: p.name.clone(),
        profile_ron: src.text.clone(),
        profile_sha256: sha256_hex(src.text.as_bytes()),
        data_sha256: data_fingerprint(p)?,
        kind,
        split,
        first_workspace: range.start,
        num_workspaces: range.len() as u32,
        workspaces_per_shard: p.dataset.shard_size,
        points_per_cloud: p.dataset.points_per_cloud,
        sample_kinds: sample_kind_names(),
        versions: ["dataset-io", "rs-curves", "tree-sampler", "world", "xtask"]
            .into_iter()
            .map(|c| (c.to_owned(), version.clone()))
            .collect(),
    })
}

/// Attempts per workspace: a workspace whose generator or sampler fails is redrawn from the
/// next derived seed, deterministically.
const ATTEMPTS: u32 = 4;

/// One workspace's outcome.
struct WorkspaceOutcome {
    entry: WorkspaceEntry,
    adaptive: Vec<Triplet>,
    uniform: Vec<Triplet>,
    stats: GenStats,
    attempt: u32,
}

/// Generates workspace `index` of the profile: the workspace, its point cloud and both
/// triplet sets, all from seeds derived from (profile seed, index, attempt).
fn generate_workspace(p: &Profile, index: u32) -> Result<WorkspaceOutcome> {
    let mut last_error = None;
    for attempt in 0..ATTEMPTS {
        let seed = |s: Stream| p.seed_for(s, index, attempt);
        let outcome = (|| -> Result<WorkspaceOutcome> {
            let workspace = p.workspaces.generate(seed(Stream::Workspace))?;
            let mut rng = ChaCha8Rng::seed_from_u64(seed(Stream::Cloud));
            let points = workspace.point_cloud(p.dataset.points_per_cloud as usize, &mut rng);
            let samples = tree_sampler::generate_samples(
                &p.sampler,
                &workspace,
                p.rho,
                seed(Stream::Sampler),
            )?;
            Ok(WorkspaceOutcome {
                entry: WorkspaceEntry { index, workspace, rho: p.rho, points },
                adaptive: samples.adaptive,
                uniform: samples.uniform,
                stats: samples.stats,
                attempt,
            })
        })();
        match outcome {
            Ok(o) => return Ok(o),
            Err(e) => last_error = Some(e),
        }
    }
    let e = last_error.unwrap_or_else(|| anyhow::anyhow!("no attempt made"));
    Err(e.context(format!("workspace {index}: every one of {ATTEMPTS} attempts failed")))
}

/// A triplet as a dataset row.
fn row(t: &Triplet) -> [f64; 6] {
    [t.s.x, t.s.y, t.s.theta, t.t.x, t.t.y, t.t.theta]
}

/// A dataset row as a triplet (for histograms and checks).
pub fn triplet(pair: &[f64; 6], cost: f64, kind: u8) -> Result<Triplet, String> {
    let kind = SampleKind::from_code(kind).ok_or_else(|| format!("unknown sample kind {kind}"))?;
    let [x0, y0, t0, x1, y1, t1] = *pair;
    Ok(Triplet {
        s: Pose { x: x0, y: y0, theta: t0 },
        t: Pose { x: x1, y: y1, theta: t1 },
        cost,
        kind,
    })
}

/// Builds the shard of one dataset kind from its workspaces' outcomes (in index order).
fn shard_data(outcomes: &[WorkspaceOutcome], kind: DatasetKind) -> ShardData {
    let mut d = ShardData::default();
    for o in outcomes {
        d.workspaces.push(o.entry.clone());
        let triplets = match kind {
            DatasetKind::Adaptive => &o.adaptive,
            DatasetKind::Uniform => &o.uniform,
        };
        for t in triplets {
            d.pairs.push(row(t));
            d.costs.push(t.cost);
            d.workspace_index.push(o.entry.index);
            d.kind.push(t.kind.code());
        }
    }
    d
}

/// The two writers (adaptive, uniform) of one split.
struct SplitWriters {
    writers: [DatasetWriter; 2],
}

/// One shard still to generate.
struct Job {
    split: usize,
    shard: u32,
    workspaces: Range<u32>,
}

/// Running totals over generated workspaces.
#[derive(Default)]
struct Totals {
    workspaces: usize,
    adaptive: u64,
    uniform: u64,
    vertices: u64,
    coverage_sum: f64,
    coverage_min: f64,
    retried: usize,
    cross_shortfall: u64,
    shortcut: u64,
    rerooted: u64,
}

/// What a generation did.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Profile name.
    pub profile: String,
    /// Slice generated.
    pub slice: Slice,
    /// Threads used.
    pub threads: usize,
    /// Workspaces generated now.
    pub generated: usize,
    /// Workspaces skipped because their shards were already complete.
    pub skipped: usize,
    /// Triplets generated now, adaptive and uniform.
    pub triplets: [u64; 2],
    /// Wall time of the generation, seconds.
    pub seconds: f64,
    /// Mean vertices per workspace over the generated ones.
    pub mean_vertices: f64,
    /// Mean and lowest tree coverage.
    pub coverage: [f64; 2],
    /// Workspaces that needed more than one attempt.
    pub retried: usize,
    /// Cross-vertex pairs wanted but not found, replaced by same-branch pairs.
    pub cross_shortfall: u64,
    /// Same-branch costs lowered to the RS length (`sampler.shortcut`).
    pub shortcut: u64,
    /// Trees grown again from another root (`sampler.reroot_below`).
    pub rerooted: u64,
    /// Each dataset folder with its manifest (final or slice) and, for whole datasets, its
    /// ratio histogram.
    pub datasets: Vec<(PathBuf, Manifest, Option<Histogram>)>,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let total = self.triplets[0] + self.triplets[1];
        let secs = self.seconds.max(1e-9);
        writeln!(
            f,
            "gen {} slice {}/{}: {} workspaces generated, {} already complete, in {:.1} s on {} threads",
            self.profile,
            self.slice.index,
            self.slice.count,
            self.generated,
            self.skipped,
            self.seconds,
            self.threads
        )?;
        if self.generated > 0 {
            writeln!(
                f,
                "  {} triplets ({} adaptive + {} uniform): {:.0} triplets/s, {:.2} workspaces/min",
                total,
                self.triplets[0],
                self.triplets[1],
                total as f64 / secs,
                self.generated as f64 * 60.0 / secs
            )?;
            writeln!(
                f,
                "  trees: {:.0} vertices per workspace, coverage mean {:.3} min {:.3}, {} re-rooted; \
                 {} workspaces redrawn; cross-vertex shortfall {}; same-branch costs shortcut to RS {}",
                self.mean_vertices,
                self.coverage[0],
                self.coverage[1],
                self.rerooted,
                self.retried,
                self.cross_shortfall,
                self.shortcut
            )?;
        }
        for (dir, m, _) in &self.datasets {
            writeln!(
                f,
                "  {}: {} shards, {} pairs ({})",
                dir.display(),
                m.shards.len(),
                m.num_pairs(),
                m.slice.manifest_name()
            )?;
        }
        let hist = |k: DatasetKind| {
            self.datasets
                .iter()
                .find(|(_, m, h)| {
                    m.header.kind == k && m.header.split == Split::Train && h.is_some()
                })
                .and_then(|(_, _, h)| h.clone())
        };
        if let (Some(a), Some(u)) = (hist(DatasetKind::Adaptive), hist(DatasetKind::Uniform)) {
            write!(f, "{}", histogram_table(&a, &u))?;
        }
        Ok(())
    }
}

/// The two training histograms side by side, as fractions.
#[must_use]
pub fn histogram_table(adaptive: &Histogram, uniform: &Histogram) -> String {
    let frac = |c: u64, h: &Histogram| c as f64 / h.total().max(1) as f64;
    let mut s = String::from("  ratio cost/euclidean   adaptive   uniform\n");
    let mut line = |label: String, a: u64, u: u64| {
        s.push_str(&format!(
            "  {label:<20} {:>9.4} {:>9.4}\n",
            frac(a, adaptive),
            frac(u, uniform)
        ));
    };
    line(
        format!("< {}", adaptive.edges.first().copied().unwrap_or(0.0)),
        adaptive.below,
        uniform.below,
    );
    for (i, w) in adaptive.edges.windows(2).enumerate() {
        if let ([lo, hi], Some(a), Some(u)) = (w, adaptive.counts.get(i), uniform.counts.get(i)) {
            line(format!("[{lo:.2}, {hi:.2})"), *a, *u);
        }
    }
    line(
        format!(">= {}", adaptive.edges.last().copied().unwrap_or(0.0)),
        adaptive.above,
        uniform.above,
    );
    s.push_str(&format!(
        "  peak/mean            {:>9.2} {:>9.2}\n",
        adaptive.peak_to_mean(),
        uniform.peak_to_mean()
    ));
    s
}

/// Generates the profile's datasets (or one slice of them) into `opts.out`.
pub fn generate(src: &ProfileSource, opts: &Options) -> Result<Summary> {
    let p = &src.profile;
    let mut splits = Vec::new();
    for split in [Split::Train, Split::Validation] {
        let h = header(src, split, DatasetKind::Adaptive)?;
        if h.num_workspaces == 0 {
            continue;
        }
        let open = |kind| {
            let dir = dataset_dir(&opts.out, split, kind);
            DatasetWriter::resume(&dir, header(src, split, kind)?, opts.slice)
                .with_context(|| format!("opening {}", dir.display()))
        };
        splits.push(SplitWriters {
            writers: [open(DatasetKind::Adaptive)?, open(DatasetKind::Uniform)?],
        });
    }

    let mut jobs = Vec::new();
    let mut skipped = 0;
    for (si, sw) in splits.iter().enumerate() {
        let [a, u] = &sw.writers;
        for shard in a.shards() {
            let workspaces = a.shard_workspaces(shard)?;
            if a.is_complete(shard)? && u.is_complete(shard)? {
                skipped += workspaces.len();
            } else {
                jobs.push(Job { split: si, shard, workspaces });
            }
        }
    }
    let items: Vec<(usize, u32)> = jobs
        .iter()
        .enumerate()
        .flat_map(|(j, job)| job.workspaces.clone().map(move |i| (j, i)))
        .collect();

    let bar = if opts.quiet { ProgressBar::hidden() } else { ProgressBar::new(items.len() as u64) };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} workspaces, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let buffers: Vec<Mutex<Vec<Option<WorkspaceOutcome>>>> =
        jobs.iter().map(|j| Mutex::new((0..j.workspaces.len()).map(|_| None).collect())).collect();
    let writers: Vec<Mutex<&mut SplitWriters>> = splits.iter_mut().map(Mutex::new).collect();
    let totals = Mutex::new(Totals { coverage_min: f64::INFINITY, ..Totals::default() });

    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.threads).build()?;
    let start = Instant::now();
    pool.install(|| {
        items.par_iter().try_for_each(|&(j, index)| -> Result<()> {
            let o = generate_workspace(p, index)?;
            let job = jobs.get(j).context("job index")?;
            {
                let mut t = totals.lock().map_err(|_| anyhow::anyhow!("a worker panicked"))?;
                t.workspaces += 1;
                t.adaptive += o.adaptive.len() as u64;
                t.uniform += o.uniform.len() as u64;
                t.vertices += o.stats.vertices as u64;
                t.coverage_sum += o.stats.mean_coverage;
                t.coverage_min = t.coverage_min.min(o.stats.min_coverage);
                t.retried += usize::from(o.attempt > 0);
                t.cross_shortfall += o.stats.cross_shortfall as u64;
                t.shortcut += o.stats.sampler.costs_shortcut;
                t.rerooted += o.stats.rerooted as u64;
            }
            let full = {
                let mut buf = buffers
                    .get(j)
                    .context("buffer")?
                    .lock()
                    .map_err(|_| anyhow::anyhow!("a worker panicked"))?;
                let slot = buf.get_mut((index - job.workspaces.start) as usize).context("slot")?;
                *slot = Some(o);
                if buf.iter().all(Option::is_some) { Some(std::mem::take(&mut *buf)) } else { None }
            };
            if let Some(done) = full {
                let outcomes: Vec<WorkspaceOutcome> = done.into_iter().flatten().collect();
                let mut w = writers
                    .get(job.split)
                    .context("writer")?
                    .lock()
                    .map_err(|_| anyhow::anyhow!("a worker panicked"))?;
                for (kind, writer) in [DatasetKind::Adaptive, DatasetKind::Uniform]
                    .into_iter()
                    .zip(w.writers.iter_mut())
                {
                    writer.write_shard(job.shard, &shard_data(&outcomes, kind)).with_context(
                        || format!("writing shard {} of {}", job.shard, writer.dir().display()),
                    )?;
                }
            }
            bar.inc(1);
            Ok(())
        })
    })?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    drop(writers);
    let totals = totals.into_inner().map_err(|_| anyhow::anyhow!("a worker panicked"))?;

    let mut datasets = Vec::new();
    for sw in splits {
        for w in sw.writers {
            let dir = w.dir().to_path_buf();
            let manifest = w.finish().with_context(|| format!("finishing {}", dir.display()))?;
            let hist = if opts.slice.is_whole() { Some(write_histogram(&dir, p)?) } else { None };
            datasets.push((dir, manifest, hist));
        }
    }
    let n = totals.workspaces.max(1) as f64;
    Ok(Summary {
        profile: p.name.clone(),
        slice: opts.slice,
        threads: opts.threads,
        generated: totals.workspaces,
        skipped,
        triplets: [totals.adaptive, totals.uniform],
        seconds,
        mean_vertices: totals.vertices as f64 / n,
        coverage: [
            totals.coverage_sum / n,
            if totals.workspaces > 0 { totals.coverage_min } else { 0.0 },
        ],
        retried: totals.retried,
        cross_shortfall: totals.cross_shortfall,
        shortcut: totals.shortcut,
        rerooted: totals.rerooted,
        datasets,
    })
}

/// Reads a complete dataset back and writes its ratio histogram (`ratio_histogram.csv`,
/// tree-sampler's `lo,hi,count` format, bins from the profile) next to its manifest.
pub fn write_histogram(dir: &Path, p: &Profile) -> Result<Histogram> {
    let ds = Dataset::open(dir)?;
    let bins = &p.sampler.histogram_bins;
    let mut total = Histogram::new(bins);
    for k in 0..ds.num_shards() {
        let s = ds.read_shard(k)?;
        let mut triplets = Vec::with_capacity(s.len());
        for ((pair, &cost), &kind) in s.pairs.iter().zip(&s.costs).zip(&s.kind) {
            triplets.push(
                triplet(pair, cost, kind).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?,
            );
        }
        let h = tree_sampler::ratio_histogram(&triplets, bins);
        total.below += h.below;
        total.above += h.above;
        for (a, b) in total.counts.iter_mut().zip(&h.counts) {
            *a += b;
        }
    }
    let path = dir.join("ratio_histogram.csv");
    std::fs::write(&path, total.to_csv()).with_context(|| format!("writing {}", path.display()))?;
    Ok(total)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use dataset_io::TripletCheck;
    use std::collections::BTreeMap;

    /// A fresh folder, removed at the end of the test.
    struct Tmp(PathBuf);

    impl Drop for Tmp {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn tmp(name: &str) -> Tmp {
        let dir = std::env::temp_dir().join(format!("xtask-gen-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Tmp(dir)
    }

    /// Every file under `root`, by relative path, with its bytes.
    fn files(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
        let mut out = BTreeMap::new();
        let mut stack = vec![root.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.insert(
                        p.strip_prefix(root).unwrap().to_path_buf(),
                        std::fs::read(&p).unwrap(),
                    );
                }
            }
        }
        out
    }

    fn run_tiny(out: &Path, threads: usize, slice: Slice) -> Summary {
        let src = Profile::load_source("tiny").unwrap();
        generate(&src, &Options { slice, threads, out: out.to_path_buf(), quiet: true }).unwrap()
    }

    #[test]
    fn one_and_two_threads_write_the_same_bytes() {
        let (a, b) = (tmp("threads-1"), tmp("threads-2"));
        let sa = run_tiny(&a.0, 1, Slice::WHOLE);
        run_tiny(&b.0, 2, Slice::WHOLE);
        let (fa, fb) = (files(&a.0), files(&b.0));
        assert!(
            fa.keys().any(|k| k.ends_with("validation/uniform/shard-00000.safetensors")),
            "{:?}",
            fa.keys()
        );
        // Per training dataset a manifest, a histogram and two shards; per held-out one, one shard.
        assert_eq!(fa.len(), 2 * 4 + 2 * 3, "{:?}", fa.keys());
        assert_eq!(fa, fb);
        assert_eq!(sa.generated, 4);
        // A rerun finds every shard complete and changes nothing.
        let again = run_tiny(&a.0, 2, Slice::WHOLE);
        assert_eq!((again.generated, again.skipped), (0, 4));
        assert_eq!(files(&a.0), fb);
    }

    #[test]
    fn editing_a_section_that_does_not_shape_the_data_keeps_it() {
        let dir = tmp("edit");
        run_tiny(&dir.0, 2, Slice::WHOLE);
        let mut src = Profile::load_source("tiny").unwrap();
        src.text.push_str("// A later edit, e.g. of the training section.\n");
        let opts = Options { slice: Slice::WHOLE, threads: 2, out: dir.0.clone(), quiet: true };
        let s = generate(&src, &opts).unwrap();
        assert_eq!((s.generated, s.skipped), (0, 4));
        let m = dataset_io::Dataset::open(dir.0.join("adaptive")).unwrap();
        assert_eq!(m.manifest().header.profile_ron, src.text);
        // A change of the sampler is new data: the folder is refused, nothing is touched.
        src.profile.sampler.pairs += 1;
        let err = generate(&src, &opts).unwrap_err();
        assert!(format!("{err:#}").contains("data_sha256"), "{err:#}");
    }

    #[test]
    fn slices_merge_into_the_whole_run() {
        let (whole, sliced) = (tmp("whole"), tmp("sliced"));
        run_tiny(&whole.0, 2, Slice::WHOLE);
        for k in 0..2 {
            run_tiny(&sliced.0, 1, Slice::new(k, 2).unwrap());
        }
        for dir in dataset_dirs(&sliced.0) {
            dataset_io::merge_manifests(&dir).unwrap();
            let src = Profile::load("tiny").unwrap();
            write_histogram(&dir, &src).unwrap();
        }
        let fw = files(&whole.0);
        let fs: BTreeMap<_, _> = files(&sliced.0)
            .into_iter()
            .filter(|(k, _)| !k.to_string_lossy().contains("manifest.part-"))
            .collect();
        assert_eq!(fw, fs);
    }

    #[test]
    fn verify_accepts_the_data_and_names_a_damaged_shard() {
        let dir = tmp("verify");
        run_tiny(&dir.0, 2, Slice::WHOLE);
        for d in dataset_dirs(&dir.0) {
            let r = dataset_io::verify(&d, &crate::verify::TreeInvariants).unwrap();
            assert!(r.pairs > 0);
        }
        let shard = dir.0.join("uniform/shard-00001.safetensors");
        let mut bytes = std::fs::read(&shard).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 0x40;
        std::fs::write(&shard, bytes).unwrap();
        let err =
            dataset_io::verify(dir.0.join("uniform"), &crate::verify::TreeInvariants).unwrap_err();
        assert!(err.to_string().contains("shard-00001.safetensors"), "{err}");
        // gen notices the damage and regenerates exactly that shard.
        let s = run_tiny(&dir.0, 1, Slice::WHOLE);
        assert_eq!((s.generated, s.skipped), (1, 3));
        dataset_io::verify(dir.0.join("uniform"), &crate::verify::TreeInvariants).unwrap();
    }

    #[test]
    fn a_stored_triplet_that_breaks_an_invariant_is_reported() {
        let src = Profile::load("tiny").unwrap();
        let o = generate_workspace(&src, 0).unwrap();
        let prepared = crate::verify::TreeInvariants.prepare(&o.entry).unwrap();
        let t = o.adaptive[0];
        let good = row(&t);
        crate::verify::TreeInvariants.check(&prepared, &good, t.cost, t.kind.code()).unwrap();
        let err = crate::verify::TreeInvariants
            .check(&prepared, &good, t.cost * 0.5 - 0.01, t.kind.code())
            .unwrap_err();
        assert!(err.contains("below"), "{err}");
        let err = crate::verify::TreeInvariants.check(&prepared, &good, t.cost, 9).unwrap_err();
        assert!(err.contains("kind"), "{err}");
    }
}
