//! The generation of a profile's adaptive and uniform datasets (training and held out): in
//! parallel over workspaces, resumable shard by shard, optionally one slice of N. Every
//! workspace is drawn from seeds derived from (profile seed, index, attempt), so the bytes do
//! not depend on the thread count.

use dataset_io::{
    DatasetKind, DatasetWriter, Manifest, ManifestHeader, ShardData, Slice, Split, WorkspaceEntry,
    sha256_hex,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;
use tree_sampler::{GenStats, Histogram, SampleKind, Triplet};

use crate::error::{Result, ResultExt, RunError};
use crate::layout::Layout;
use crate::profile::{Profile, ProfileSource, Stream};
use crate::rows::{histogram_table, triplet_row, write_histogram};

/// How to run one generation.
#[derive(Debug, Clone)]
pub struct GenOptions {
    /// Which slice of the shards.
    pub slice: Slice,
    /// Worker threads (at least 1).
    pub threads: usize,
    /// The profile's output folder.
    pub out: PathBuf,
}

/// Names of the sample kinds by code, as tree-sampler defines them.
fn sample_kind_names() -> Vec<String> {
    (0..=u8::MAX).map_while(SampleKind::from_code).map(|k| format!("{k:?}")).collect()
}

/// SHA-256 of the profile sections that determine the data (seed, ρ, workspaces, dataset,
/// sampler), so that editing a profile's other sections keeps generated data valid. A site's
/// bays and entrance enter as the values in force (the profile's or its base file's). A
/// site adds the SHA-256 of its base workspace as loaded (its JSON, a map stored inline),
/// so that an edited base file, a new map image, or another setting for its unknown cells
/// makes new data: the profile names the base by its path only.
///
/// # Errors
/// [`RunError::Serialise`] if a section does not serialise.
pub fn data_fingerprint(p: &Profile) -> Result<String> {
    let key = (p.seed, p.rho, &p.workspaces, &p.dataset, &p.sampler);
    let base = p
        .workspaces
        .site
        .as_ref()
        .and_then(|s| s.base())
        .map(|b| sha256_hex(b.to_json_pretty().as_bytes()));
    let text = match base {
        None => ron::to_string(&key),
        Some(base) => ron::to_string(&(key, base)),
    }
    .map_err(|source| RunError::Serialise {
        what: "the profile's data sections".into(),
        source: Box::new(source),
    })?;
    Ok(sha256_hex(text.as_bytes()))
}

/// The manifest header of one dataset of a profile.
fn header(src: &ProfileSource, split: Split, kind: DatasetKind) -> Result<ManifestHeader> {
    let p = &src.profile;
    let range = match split {
        Split::Train => p.train_workspaces(),
        Split::Validation => p.validation_workspaces(),
    };
    // Every workspace crate has the workspace's version; the names are the crates whose
    // code shaped the data (the engine itself was the xtask's when the format was set).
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
pub(crate) struct WorkspaceOutcome {
    pub(crate) entry: WorkspaceEntry,
    pub(crate) adaptive: Vec<Triplet>,
    uniform: Vec<Triplet>,
    stats: GenStats,
    attempt: u32,
}

/// Generates workspace `index` of the profile: the workspace, its point cloud and both
/// triplet sets, all from seeds derived from (profile seed, index, attempt).
pub(crate) fn generate_workspace(p: &Profile, index: u32) -> Result<WorkspaceOutcome> {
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
    let source = Box::new(last_error.unwrap_or(RunError::Poisoned));
    Err(RunError::WorkspaceFailed { index, attempts: ATTEMPTS, source })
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
            d.pairs.push(triplet_row(t));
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
    branch_shortcuts: u64,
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
    /// Vertices moved to a higher ancestor (`sampler.branch_shortcut_levels`).
    pub branch_shortcuts: u64,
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
            if self.branch_shortcuts > 0 {
                writeln!(
                    f,
                    "  branch shortcut: {} vertices moved to a higher ancestor",
                    self.branch_shortcuts
                )?;
            }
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

/// Generates the profile's datasets (or one slice of them) into `opts.out`; `progress` is
/// called with (workspaces done, workspaces to do) after each workspace, from the workers.
///
/// # Errors
/// [`RunError::InvalidOption`] for zero threads; the writers' errors (a folder of other
/// data is refused, nothing in it touched); a workspace whose every attempt failed.
pub fn generate(
    src: &ProfileSource,
    opts: &GenOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Summary> {
    let p = &src.profile;
    if opts.threads == 0 {
        return Err(RunError::InvalidOption {
            option: "--threads",
            value: "0".into(),
            reason: "need at least one thread",
        });
    }
    let layout = Layout::new(&opts.out);
    let mut splits = Vec::new();
    for split in [Split::Train, Split::Validation] {
        let h = header(src, split, DatasetKind::Adaptive)?;
        if h.num_workspaces == 0 {
            continue;
        }
        let open = |kind| {
            let dir = layout.dataset(split, kind);
            DatasetWriter::resume(&dir, header(src, split, kind)?, opts.slice)
                .ctx(|| format!("opening {}", dir.display()))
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

    let done = std::sync::atomic::AtomicUsize::new(0);
    progress(0, items.len());
    let buffers: Vec<Mutex<Vec<Option<WorkspaceOutcome>>>> =
        jobs.iter().map(|j| Mutex::new((0..j.workspaces.len()).map(|_| None).collect())).collect();
    let writers: Vec<Mutex<&mut SplitWriters>> = splits.iter_mut().map(Mutex::new).collect();
    let totals = Mutex::new(Totals { coverage_min: f64::INFINITY, ..Totals::default() });

    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.threads).build()?;
    let start = Instant::now();
    pool.install(|| {
        items.par_iter().try_for_each(|&(j, index)| -> Result<()> {
            let o = generate_workspace(p, index)?;
            let job = jobs.get(j).ok_or(RunError::Poisoned)?;
            {
                let mut t = totals.lock().map_err(|_| RunError::Poisoned)?;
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
                t.branch_shortcuts += o.stats.branch_shortcuts;
            }
            let full = {
                let mut buf = buffers
                    .get(j)
                    .ok_or(RunError::Poisoned)?
                    .lock()
                    .map_err(|_| RunError::Poisoned)?;
                let slot = buf
                    .get_mut((index - job.workspaces.start) as usize)
                    .ok_or(RunError::Poisoned)?;
                *slot = Some(o);
                if buf.iter().all(Option::is_some) { Some(std::mem::take(&mut *buf)) } else { None }
            };
            if let Some(done) = full {
                let outcomes: Vec<WorkspaceOutcome> = done.into_iter().flatten().collect();
                let mut w = writers
                    .get(job.split)
                    .ok_or(RunError::Poisoned)?
                    .lock()
                    .map_err(|_| RunError::Poisoned)?;
                for (kind, writer) in [DatasetKind::Adaptive, DatasetKind::Uniform]
                    .into_iter()
                    .zip(w.writers.iter_mut())
                {
                    writer.write_shard(job.shard, &shard_data(&outcomes, kind)).ctx(|| {
                        format!("writing shard {} of {}", job.shard, writer.dir().display())
                    })?;
                }
            }
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, items.len());
            Ok(())
        })
    })?;
    let seconds = start.elapsed().as_secs_f64();
    drop(writers);
    let totals = totals.into_inner().map_err(|_| RunError::Poisoned)?;

    let mut datasets = Vec::new();
    for sw in splits {
        for w in sw.writers {
            let dir = w.dir().to_path_buf();
            let manifest = w.finish().ctx(|| format!("finishing {}", dir.display()))?;
            let hist = if opts.slice.is_whole() {
                Some(write_histogram(&dir, &p.sampler.histogram_bins)?)
            } else {
                None
            };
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
        branch_shortcuts: totals.branch_shortcuts,
        datasets,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::rows::TreeInvariants;
    use dataset_io::TripletCheck;
    use std::collections::BTreeMap;
    use std::path::Path;

    /// A fresh folder, removed at the end of the test.
    struct Tmp(PathBuf);

    impl Drop for Tmp {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn tmp(name: &str) -> Tmp {
        let dir = std::env::temp_dir().join(format!("runs-gen-{}-{name}", std::process::id()));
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
        generate(&src, &GenOptions { slice, threads, out: out.to_path_buf() }, &|_, _| {}).unwrap()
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
        let opts = GenOptions { slice: Slice::WHOLE, threads: 2, out: dir.0.clone() };
        let s = generate(&src, &opts, &|_, _| {}).unwrap();
        assert_eq!((s.generated, s.skipped), (0, 4));
        let m = dataset_io::Dataset::open(dir.0.join("adaptive")).unwrap();
        assert_eq!(m.manifest().header.profile_ron, src.text);
        // A change of the sampler is new data: the folder is refused, nothing is touched.
        src.profile.sampler.pairs += 1;
        let err = crate::error_chain(&generate(&src, &opts, &|_, _| {}).unwrap_err());
        assert!(err.contains("data_sha256"), "{err}");
    }

    /// A profile in `dir` on the site file `site.json` there (the example yard map
    /// `docs/examples/lot.yaml`, written with `map` as its map value).
    fn lot_site_profile(dir: &Path, map: &str) -> Profile {
        site_profile(dir, &format!("{{\"name\": \"lot\", \"map\": {map}}}"))
    }

    /// `tiny` on a 20 m × 12 m site whose base file `site.json` in `dir` holds `site`.
    fn site_profile(dir: &Path, site: &str) -> Profile {
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(dir.join("site.json"), site).unwrap();
        let tiny =
            std::fs::read_to_string(crate::project_root().join("datasets/tiny.ron")).unwrap();
        let text = tiny.replacen("name: \"tiny\"", "name: \"lot\"", 1).replacen(
            "bounds: (0.0, 6.0, 0.0, 6.0),",
            "bounds: (0.0, 20.0, 0.0, 12.0), site: Some((file: \"site.json\")),",
            1,
        );
        let path = dir.join("lot.ron");
        std::fs::write(&path, text).unwrap();
        Profile::load(path.to_str().unwrap()).unwrap()
    }

    #[test]
    fn a_mapped_sites_cells_are_in_its_fingerprint() {
        let dir = tmp("mapped");
        let lot = crate::project_root().join("docs/examples/lot.yaml");
        let lot = format!("{:?}", lot.display().to_string());
        let occupied = lot_site_profile(&dir.0, &lot);
        let free = lot_site_profile(&dir.0, &format!("{{\"file\": {lot}, \"unknown\": \"free\"}}"));
        // The same profile text, but the map's unknown corner is free in one of them.
        assert_eq!(occupied.workspaces, free.workspaces);
        assert_ne!(data_fingerprint(&occupied).unwrap(), data_fingerprint(&free).unwrap());
        assert_eq!(
            data_fingerprint(&occupied).unwrap(),
            data_fingerprint(&occupied.clone()).unwrap()
        );
    }

    #[test]
    fn an_edited_site_file_is_in_its_fingerprint() {
        let dir = tmp("edited-site");
        let site = |x: f64| {
            let box_ = format!("{{\"type\": \"box\", \"min\": [{x}, 4.0], \"max\": [9.0, 6.0]}}");
            format!("{{\"name\": \"lot\", \"bounds\": [0, 20, 0, 12], \"obstacles\": [{box_}]}}")
        };
        let load = |x: f64| site_profile(&dir.0, &site(x));
        let (a, b) = (load(7.0), load(7.5));
        // The same profile text; only the base file's box moved.
        assert_eq!(a.workspaces, b.workspaces);
        assert_ne!(data_fingerprint(&a).unwrap(), data_fingerprint(&b).unwrap());
        assert_eq!(data_fingerprint(&a).unwrap(), data_fingerprint(&load(7.0)).unwrap());
    }

    #[test]
    fn slices_merge_into_the_whole_run() {
        let (whole, sliced) = (tmp("whole"), tmp("sliced"));
        run_tiny(&whole.0, 2, Slice::WHOLE);
        for k in 0..2 {
            run_tiny(&sliced.0, 1, Slice::new(k, 2).unwrap());
        }
        for dir in Layout::new(&sliced.0).existing_datasets() {
            dataset_io::merge_manifests(&dir).unwrap();
            let src = Profile::load("tiny").unwrap();
            write_histogram(&dir, &src.sampler.histogram_bins).unwrap();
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
        for d in Layout::new(&dir.0).existing_datasets() {
            let r = dataset_io::verify(&d, &TreeInvariants).unwrap();
            assert!(r.pairs > 0);
        }
        let shard = dir.0.join("uniform/shard-00001.safetensors");
        let mut bytes = std::fs::read(&shard).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 0x40;
        std::fs::write(&shard, bytes).unwrap();
        let err = dataset_io::verify(dir.0.join("uniform"), &TreeInvariants).unwrap_err();
        assert!(err.to_string().contains("shard-00001.safetensors"), "{err}");
        // gen notices the damage and regenerates exactly that shard.
        let s = run_tiny(&dir.0, 1, Slice::WHOLE);
        assert_eq!((s.generated, s.skipped), (1, 3));
        dataset_io::verify(dir.0.join("uniform"), &TreeInvariants).unwrap();
    }

    #[test]
    fn a_stored_triplet_that_breaks_an_invariant_is_reported() {
        let src = Profile::load("tiny").unwrap();
        let o = generate_workspace(&src, 0).unwrap();
        let prepared = TreeInvariants.prepare(&o.entry).unwrap();
        let t = o.adaptive[0];
        let good = triplet_row(&t);
        TreeInvariants.check(&prepared, &good, t.cost, t.kind.code()).unwrap();
        let err =
            TreeInvariants.check(&prepared, &good, t.cost * 0.5 - 0.01, t.kind.code()).unwrap_err();
        assert!(matches!(err, RunError::Tree(_)), "{err}");
        assert!(err.to_string().contains("below"), "{err}");
        let err = TreeInvariants.check(&prepared, &good, t.cost, 9).unwrap_err();
        assert!(matches!(err, RunError::UnknownSampleKind { code: 9 }), "{err}");
    }
}
