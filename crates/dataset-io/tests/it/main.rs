//! Integration tests of dataset-io: round trips, atomic and resumable writes, corruption
//! and escape detection, slices and merge, batches and verify, on synthetic shards.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use dataset_io::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// A fresh, empty folder for one test, removed when the test ends.
struct Tmp(PathBuf);

impl std::ops::Deref for Tmp {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Tmp {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Tmp {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn tmp(name: &str) -> Tmp {
    let dir = std::env::temp_dir().join(format!("dataset-io-it-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    Tmp(dir)
}

fn header(num_workspaces: u32, per_shard: u32) -> ManifestHeader {
    let profile_ron = "(name: \"synthetic\", seed: 7)".to_owned();
    ManifestHeader {
        profile: "synthetic".into(),
        profile_sha256: sha256_hex(profile_ron.as_bytes()),
        data_sha256: sha256_hex(b"seed 7, 16 points"),
        profile_ron,
        kind: DatasetKind::Adaptive,
        split: Split::Train,
        first_workspace: 0,
        num_workspaces,
        workspaces_per_shard: per_shard,
        points_per_cloud: 16,
        sample_kinds: vec!["SameBranch".into(), "CrossVertex".into()],
        versions: BTreeMap::from([("dataset-io".into(), "test".into())]),
    }
}

fn workspace(index: u32) -> world::Workspace {
    let json = format!(
        r#"{{"name": "ws{index}", "bounds": [0, 10, 0, 8],
             "obstacles": [{{"type": "box", "min": [4, 3], "max": [{}, 5]}}],
             "robot": {{"type": "point"}}}}"#,
        5 + index % 3
    );
    serde_json::from_str(&json).unwrap()
}

/// Deterministic synthetic content for shard `k`: a few pairs per workspace with cost at
/// least the straight-line distance.
fn synth(h: &ManifestHeader, k: u32) -> ShardData {
    let mut rng = ChaCha8Rng::seed_from_u64(u64::from(k) * 1000 + 3);
    let mut d = ShardData::default();
    for index in h.shard_workspaces(k).unwrap() {
        d.workspaces.push(WorkspaceEntry {
            index,
            workspace: workspace(index),
            rho: 1.0,
            points: (0..h.points_per_cloud)
                .map(|_| [rng.random::<f32>(), rng.random::<f32>()])
                .collect(),
        });
        for _ in 0..(5 + index % 4) {
            let p: [f64; 6] = std::array::from_fn(|_| rng.random_range(0.0..8.0));
            let euclid = ((p[3] - p[0]).powi(2) + (p[4] - p[1]).powi(2)).sqrt();
            d.pairs.push(p);
            d.costs.push(euclid * rng.random_range(1.0..2.0));
            d.workspace_index.push(index);
            d.kind.push(rng.random_range(0..2));
        }
    }
    d
}

/// Writes a whole dataset and returns its folder.
fn write_all(dir: &Path, h: &ManifestHeader) -> Manifest {
    let mut w = DatasetWriter::create(dir, h.clone(), Slice::WHOLE).unwrap();
    for k in w.pending().unwrap() {
        w.write_shard(k, &synth(h, k)).unwrap();
    }
    w.finish().unwrap()
}

fn shard_file(dir: &Path, k: u32) -> PathBuf {
    dir.join(ManifestHeader::shard_file_name(k))
}

#[test]
fn round_trip_by_shard_and_by_workspace() {
    let dir = tmp("round-trip");
    let h = header(7, 3);
    let m = write_all(&dir, &h);
    assert_eq!(m.shards.len(), 3);
    let ds = Dataset::open(&dir).unwrap();
    assert_eq!(ds.num_shards(), 3);
    assert_eq!(ds.workspaces(), (0..7).collect::<Vec<_>>());
    for k in 0..3 {
        assert_eq!(ds.read_shard(k).unwrap(), synth(&h, k as u32), "shard {k}");
    }
    let w = ds.read_workspace(4).unwrap();
    let s = synth(&h, 1);
    assert_eq!(w.entry, s.workspaces[1]);
    let rows: Vec<usize> = (0..s.len()).filter(|&i| s.workspace_index[i] == 4).collect();
    assert_eq!(w.pairs, rows.iter().map(|&i| s.pairs[i]).collect::<Vec<_>>());
    assert_eq!(w.costs, rows.iter().map(|&i| s.costs[i]).collect::<Vec<_>>());
    assert!(matches!(ds.read_workspace(7), Err(DatasetError::NoSuchWorkspace { index: 7, .. })));
    assert_eq!(ds.num_pairs(), (0..3).map(|k| synth(&h, k).len() as u64).sum::<u64>());
}

#[test]
fn rewrites_are_byte_identical() {
    let (a, b) = (tmp("identical-a"), tmp("identical-b"));
    let h = header(5, 2);
    write_all(&a, &h);
    write_all(&b, &h);
    for name in [
        "manifest.ron",
        "shard-00000.safetensors",
        "shard-00001.safetensors",
        "shard-00002.safetensors",
    ] {
        assert_eq!(fs::read(a.join(name)).unwrap(), fs::read(b.join(name)).unwrap(), "{name}");
    }
    // Writing a complete shard again with the same data changes nothing.
    let before = fs::read(shard_file(&a, 1)).unwrap();
    let mut w = DatasetWriter::resume(&a, h.clone(), Slice::WHOLE).unwrap();
    assert!(w.pending().unwrap().is_empty());
    w.write_shard(1, &synth(&h, 1)).unwrap();
    assert_eq!(fs::read(shard_file(&a, 1)).unwrap(), before);
    w.finish().unwrap();
    assert_eq!(
        fs::read(a.join("manifest.ron")).unwrap(),
        fs::read(b.join("manifest.ron")).unwrap()
    );
}

#[test]
fn a_complete_shard_is_never_replaced_by_different_data() {
    let dir = tmp("conflict");
    let h = header(4, 2);
    write_all(&dir, &h);
    let before = fs::read(shard_file(&dir, 0)).unwrap();
    let mut other = synth(&h, 0);
    other.costs[0] += 1.0;
    let mut w = DatasetWriter::resume(&dir, h, Slice::WHOLE).unwrap();
    let err = w.write_shard(0, &other).unwrap_err();
    assert!(matches!(err, DatasetError::ShardConflict { .. }), "{err}");
    assert_eq!(fs::read(shard_file(&dir, 0)).unwrap(), before);
    verify(&dir, &NoCheck).unwrap();
}

#[test]
fn truncated_shard_is_an_error_naming_the_file() {
    let dir = tmp("truncated");
    let h = header(4, 2);
    write_all(&dir, &h);
    let path = shard_file(&dir, 1);
    let bytes = fs::read(&path).unwrap();
    fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    let ds = Dataset::open(&dir).unwrap();
    for err in [ds.read_shard(1).unwrap_err(), verify(&dir, &NoCheck).unwrap_err()] {
        assert!(
            matches!(&err, DatasetError::TruncatedShard { path: p, .. } if *p == path),
            "{err}"
        );
        assert!(err.to_string().contains("shard-00001.safetensors"), "{err}");
    }
    // The other shard still reads.
    ds.read_shard(0).unwrap();
}

#[test]
fn flipped_bytes_are_detected_anywhere_in_a_shard() {
    let dir = tmp("flipped");
    let h = header(2, 2);
    write_all(&dir, &h);
    let path = shard_file(&dir, 0);
    let good = fs::read(&path).unwrap();
    // Header length, JSON header, first and last data byte.
    for at in [0, 20, good.len() / 2, good.len() - 1] {
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        fs::write(&path, &bad).unwrap();
        let err = verify(&dir, &NoCheck).unwrap_err();
        assert!(
            matches!(&err, DatasetError::ChecksumMismatch { path: p, .. } if *p == path),
            "byte {at}: {err}"
        );
    }
    fs::write(&path, &good).unwrap();
    verify(&dir, &NoCheck).unwrap();
}

#[test]
fn a_shard_that_matches_its_checksum_but_breaks_the_schema_is_corrupt() {
    let dir = tmp("schema");
    let h = header(2, 2);
    write_all(&dir, &h);
    let path = shard_file(&dir, 0);
    let mut bytes = fs::read(&path).unwrap();
    // Rename the `costs` tensor in the JSON header, keeping its length.
    let at = bytes.windows(7).position(|w| w == b"\"costs\"").unwrap();
    bytes[at + 1] = b'k';
    fs::write(&path, &bytes).unwrap();
    // Record the new checksum, as a careless tool would.
    let mpath = dir.join("manifest.ron");
    let text = fs::read_to_string(&mpath).unwrap();
    let old = Manifest::from_ron(&text, &mpath).unwrap().shards[0].sha256.clone();
    fs::write(&mpath, text.replace(&old, &sha256_hex(&bytes))).unwrap();
    let err = verify(&dir, &NoCheck).unwrap_err();
    assert!(matches!(&err, DatasetError::CorruptShard { path: p, .. } if *p == path), "{err}");
}

#[test]
fn manifest_paths_cannot_escape_the_folder() {
    let h = header(2, 2);
    for (i, evil) in
        ["../shard-00000.safetensors", "/etc/passwd", "sub/shard-00000.safetensors", ".."]
            .into_iter()
            .enumerate()
    {
        let dir = tmp(&format!("escape-{i}"));
        write_all(&dir, &h);
        let mpath = dir.join("manifest.ron");
        let text = fs::read_to_string(&mpath).unwrap();
        fs::write(&mpath, text.replace("\"shard-00000.safetensors\"", &format!("{evil:?}")))
            .unwrap();
        let err = Dataset::open(&dir).unwrap_err();
        assert!(
            matches!(&err, DatasetError::PathEscapesFolder { file, .. } if file == evil),
            "{evil}: {err}"
        );
        assert!(verify(&dir, &NoCheck).is_err());
    }
}

#[cfg(unix)]
#[test]
fn a_symbolic_link_out_of_the_folder_is_an_escape() {
    let dir = tmp("symlink");
    let outside = tmp("symlink-outside");
    let h = header(2, 2);
    write_all(&dir, &h);
    let path = shard_file(&dir, 0);
    fs::rename(&path, outside.join("x.safetensors")).unwrap();
    std::os::unix::fs::symlink(outside.join("x.safetensors"), &path).unwrap();
    let err = Dataset::open(&dir).unwrap_err();
    assert!(matches!(err, DatasetError::PathEscapesFolder { .. }), "{err}");
}

#[test]
fn other_format_versions_are_refused() {
    let dir = tmp("version");
    write_all(&dir, &header(2, 2));
    let mpath = dir.join("manifest.ron");
    let text = fs::read_to_string(&mpath).unwrap();
    fs::write(&mpath, text.replacen("format_version: 1", "format_version: 2", 1)).unwrap();
    let err = Dataset::open(&dir).unwrap_err();
    assert!(matches!(err, DatasetError::WrongFormatVersion { found: 2, expected: 1, .. }), "{err}");
}

#[test]
fn unknown_manifest_fields_are_refused() {
    let dir = tmp("unknown-field");
    write_all(&dir, &header(2, 2));
    let mpath = dir.join("manifest.ron");
    let text = fs::read_to_string(&mpath).unwrap();
    fs::write(&mpath, text.replacen("format_version: 1,", "format_version: 1, colour: 3,", 1))
        .unwrap();
    let err = Dataset::open(&dir).unwrap_err();
    assert!(matches!(err, DatasetError::BadManifest { .. }), "{err}");
}

#[test]
fn resume_skips_complete_shards_and_redoes_the_rest() {
    let dir = tmp("resume");
    let h = header(8, 2);
    let mut w = DatasetWriter::create(&dir, h.clone(), Slice::WHOLE).unwrap();
    for k in [0, 1, 2] {
        w.write_shard(k, &synth(&h, k)).unwrap();
    }
    // The run stops here: no finish, only the journal.
    drop(w);
    assert!(!dir.join("manifest.ron").exists());
    assert!(matches!(Dataset::open(&dir), Err(DatasetError::NoManifest { .. })));
    // Shard 1 is damaged, shard 2 is gone.
    let p1 = shard_file(&dir, 1);
    let mut b = fs::read(&p1).unwrap();
    b[100] ^= 1;
    fs::write(&p1, b).unwrap();
    fs::remove_file(shard_file(&dir, 2)).unwrap();
    let untouched = fs::metadata(shard_file(&dir, 0)).unwrap().modified().unwrap();

    let mut w = DatasetWriter::resume(&dir, h.clone(), Slice::WHOLE).unwrap();
    assert!(w.is_complete(0).unwrap());
    assert_eq!(w.pending().unwrap(), vec![1, 2, 3]);
    for k in w.pending().unwrap() {
        w.write_shard(k, &synth(&h, k)).unwrap();
    }
    w.finish().unwrap();
    assert_eq!(fs::metadata(shard_file(&dir, 0)).unwrap().modified().unwrap(), untouched);
    assert!(!dir.join("inprogress.manifest.ron").exists());
    let reference = tmp("resume-reference");
    write_all(&reference, &h);
    assert_eq!(
        fs::read(dir.join("manifest.ron")).unwrap(),
        fs::read(reference.join("manifest.ron")).unwrap()
    );
    verify(&dir, &NoCheck).unwrap();
}

#[test]
fn resume_refuses_a_folder_of_another_dataset() {
    let dir = tmp("mismatch");
    write_all(&dir, &header(4, 2));
    let mut other = header(4, 2);
    other.data_sha256 = sha256_hex(b"another seed");
    let err = DatasetWriter::resume(&dir, other, Slice::WHOLE).unwrap_err();
    assert!(
        matches!(&err, DatasetError::HeaderMismatch { reason, .. } if reason.contains("data_sha256")),
        "{err}"
    );
    let err = DatasetWriter::resume(&dir, header(6, 2), Slice::WHOLE).unwrap_err();
    assert!(
        matches!(&err, DatasetError::HeaderMismatch { reason, .. } if reason.contains("num_workspaces")),
        "{err}"
    );
    let err = DatasetWriter::create(&dir, header(4, 2), Slice::WHOLE).unwrap_err();
    assert!(matches!(err, DatasetError::AlreadyExists { .. }), "{err}");
}

#[test]
fn editing_other_sections_of_the_profile_keeps_the_data() {
    let dir = tmp("profile-edit");
    let h = header(4, 2);
    write_all(&dir, &h);
    let mut edited = h.clone();
    edited.profile_ron.push_str(" // a new training section");
    edited.profile_sha256 = sha256_hex(edited.profile_ron.as_bytes());
    let w = DatasetWriter::resume(&dir, edited.clone(), Slice::WHOLE).unwrap();
    assert!(w.pending().unwrap().is_empty());
    let m = w.finish().unwrap();
    assert_eq!(m.header, edited, "the manifest records the profile text now in force");
    verify(&dir, &NoCheck).unwrap();
}

#[test]
fn bad_shard_data_is_refused_before_anything_is_written() {
    let dir = tmp("bad-data");
    let h = header(4, 2);
    let mut w = DatasetWriter::create(&dir, h.clone(), Slice::WHOLE).unwrap();
    type Damage = fn(&mut ShardData);
    let cases: [(&str, Damage); 7] = [
        ("NaN cost", |d| d.costs[0] = f64::NAN),
        ("negative cost", |d| d.costs[1] = -1.0),
        ("infinite pose", |d| d.pairs[0][2] = f64::INFINITY),
        ("ragged kinds", |d| {
            d.kind.pop();
        }),
        ("foreign workspace index", |d| d.workspace_index[0] = 3),
        ("short cloud", |d| {
            d.workspaces[0].points.pop();
        }),
        ("missing workspace", |d| {
            d.workspaces.pop();
        }),
    ];
    for (what, damage) in cases {
        let mut d = synth(&h, 0);
        damage(&mut d);
        let err = w.write_shard(0, &d).unwrap_err();
        assert!(matches!(err, DatasetError::InvalidShardData { shard: 0, .. }), "{what}: {err}");
    }
    assert!(!shard_file(&dir, 0).exists());
    let err = w.write_shard(2, &synth(&h, 1)).unwrap_err();
    assert!(matches!(err, DatasetError::ShardOutOfRange { shard: 2, .. }), "{err}");
    let err = w.finish().unwrap_err();
    assert!(
        matches!(err, DatasetError::Incomplete { missing: 2, total: 2, first: 0, .. }),
        "{err}"
    );
}

#[test]
fn slices_merge_into_the_whole_dataset() {
    let whole = tmp("merge-whole");
    let sliced = tmp("merge-sliced");
    let h = header(11, 2); // 6 shards
    write_all(&whole, &h);
    let mut covered = Vec::new();
    for index in [2, 0, 1] {
        let slice = Slice::new(index, 3).unwrap();
        let mut w = DatasetWriter::resume(&sliced, h.clone(), slice).unwrap();
        covered.extend(w.shards());
        for k in w.pending().unwrap() {
            w.write_shard(k, &synth(&h, k)).unwrap();
        }
        w.finish().unwrap();
        if index == 0 {
            // Two of three parts: not mergeable yet.
            let err = merge_manifests(&sliced).unwrap_err();
            assert!(
                matches!(&err, DatasetError::Merge { reason, .. } if reason.contains("1/3")),
                "{err}"
            );
        }
    }
    covered.sort_unstable();
    assert_eq!(covered, (0..6).collect::<Vec<_>>());
    assert!(
        matches!(Dataset::open(&sliced), Err(DatasetError::NoManifest { hint, .. }) if hint.contains("merge"))
    );
    merge_manifests(&sliced).unwrap();
    assert_eq!(
        fs::read(sliced.join("manifest.ron")).unwrap(),
        fs::read(whole.join("manifest.ron")).unwrap()
    );
    verify(&sliced, &NoCheck).unwrap();
}

#[test]
fn slice_parsing() {
    assert_eq!(Slice::parse("2/5").unwrap(), Slice { index: 2, count: 5 });
    for bad in ["5/5", "1/0", "x/2", "3", "-1/2"] {
        assert!(matches!(Slice::parse(bad), Err(DatasetError::InvalidConfig { .. })), "{bad}");
    }
    // Slices partition the shards, whatever the counts.
    for total in [0, 1, 5, 17] {
        for count in 1..7 {
            let all: Vec<u32> =
                (0..count).flat_map(|i| Slice::new(i, count).unwrap().shards(total)).collect();
            assert_eq!(all, (0..total).collect::<Vec<_>>(), "{total} shards in {count} slices");
        }
    }
}

#[test]
fn batches_cover_every_pair_once_and_are_reproducible() {
    let dir = tmp("batches");
    let h = header(9, 2);
    write_all(&dir, &h);
    let ds = Dataset::open(&dir).unwrap();
    let cfg = BatchConfig {
        workspaces_per_batch: 3,
        pairs_per_workspace: 2,
        shards_in_memory: 2,
        seed: 11,
    };
    let epoch = |e| ds.batches(&cfg, e).unwrap().collect::<Result<Vec<Batch>>>().unwrap();
    let flat = |bs: &[Batch]| {
        let mut rows = Vec::new();
        for b in bs {
            assert!(b.workspaces.len() <= 3 && !b.is_empty());
            assert_eq!(b.offsets.len(), b.workspaces.len() + 1);
            for (j, w) in b.workspaces.iter().enumerate() {
                assert!(b.offsets[j + 1] - b.offsets[j] <= 2);
                for r in b.offsets[j]..b.offsets[j + 1] {
                    rows.push((w.index, b.pairs[r].map(f64::to_bits), b.costs[r].to_bits()));
                }
            }
        }
        rows
    };
    let first = epoch(0);
    let mut got = flat(&first);
    let again = flat(&epoch(0));
    let other = flat(&epoch(1));
    assert_eq!(got, again, "same seed and epoch, same batches");
    assert_ne!(got, other, "another epoch, another order");
    got.sort_unstable();
    let mut want = Vec::new();
    for k in 0..ds.num_shards() {
        let s = ds.read_shard(k).unwrap();
        for i in 0..s.len() {
            want.push((s.workspace_index[i], s.pairs[i].map(f64::to_bits), s.costs[i].to_bits()));
        }
    }
    want.sort_unstable();
    assert_eq!(got, want, "every pair exactly once per epoch");
    let bad = BatchConfig { pairs_per_workspace: 0, ..cfg };
    assert!(matches!(
        ds.batches(&bad, 0),
        Err(DatasetError::InvalidConfig { field: "pairs_per_workspace", .. })
    ));
}

/// A caller invariant like tree-sampler's: the cost is at least the straight-line distance.
struct AtLeastEuclidean;

/// The invariant [`AtLeastEuclidean`] checks, broken.
#[derive(Debug)]
struct BelowEuclidean {
    cost: f64,
    distance: f64,
}

impl std::fmt::Display for BelowEuclidean {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cost {} < Euclidean distance {}", self.cost, self.distance)
    }
}

impl std::error::Error for BelowEuclidean {}

impl TripletCheck for AtLeastEuclidean {
    type Prepared = f64;
    type Error = BelowEuclidean;

    fn prepare(&self, entry: &WorkspaceEntry) -> Result<f64, BelowEuclidean> {
        Ok(entry.rho)
    }

    fn check(&self, _rho: &f64, p: &[f64; 6], cost: f64, _kind: u8) -> Result<(), BelowEuclidean> {
        let distance = ((p[3] - p[0]).powi(2) + (p[4] - p[1]).powi(2)).sqrt();
        if cost < distance - 1e-9 { Err(BelowEuclidean { cost, distance }) } else { Ok(()) }
    }
}

#[test]
fn verify_reports_counts_and_the_first_broken_invariant() {
    let dir = tmp("verify");
    let h = header(5, 2);
    let mut w = DatasetWriter::create(&dir, h.clone(), Slice::WHOLE).unwrap();
    let mut total = 0;
    for k in w.pending().unwrap() {
        let mut d = synth(&h, k);
        if k == 1 {
            // Row 3 of shard 1 claims a cost below the straight-line distance.
            d.costs[3] = 0.0;
        }
        total += d.len() as u64;
        w.write_shard(k, &d).unwrap();
    }
    w.finish().unwrap();
    let report = verify(&dir, &NoCheck).unwrap();
    assert_eq!((report.shards, report.workspaces, report.pairs), (3, 5, total));
    assert_eq!(report.pairs_by_kind.iter().map(|k| k.2).sum::<u64>(), total);
    assert!(report.to_string().contains("OK"));
    let err = verify(&dir, &AtLeastEuclidean).unwrap_err();
    let s1 = synth(&h, 1);
    match &err {
        DatasetError::CheckFailed { path, location, source } => {
            assert_eq!(*path, shard_file(&dir, 1));
            assert_eq!(*location, format!("workspace {}, row 3", s1.workspace_index[3]));
            let broken = source.downcast_ref::<BelowEuclidean>().expect("the check's own error");
            assert_eq!(broken.cost, 0.0);
        }
        other => panic!("expected CheckFailed, got {other}"),
    }
}

#[test]
fn verify_finds_a_missing_shard() {
    let dir = tmp("missing");
    write_all(&dir, &header(4, 2));
    fs::remove_file(shard_file(&dir, 1)).unwrap();
    let err = verify(&dir, &NoCheck).unwrap_err();
    assert!(
        matches!(&err, DatasetError::MissingShard { path } if *path == shard_file(&dir, 1)),
        "{err}"
    );
}
