//! Fuzzes the dataset reader (`dataset_io::Dataset`) on mutated shard files and manifests.
//!
//! A valid one-shard dataset is written once with `DatasetWriter`; each input is an edit
//! script applied to its shard bytes or to its manifest text. Asserted: no panic, ever; a
//! shard changed behind the manifest's back is refused as truncated or corrupt, naming the
//! file; a changed shard whose manifest entry was updated to match is either decoded into
//! data that keeps the dataset's invariants or refused with an error naming the file; a
//! manifest, however mangled, never makes the reader name a file outside its folder.
#![no_main]

use c2g_fuzz::{Bytes, edit};
use dataset_io::{
    Dataset, DatasetError, DatasetKind, DatasetWriter, MANIFEST_FILE, Manifest, ManifestHeader,
    ShardData, Slice, Split, WorkspaceEntry,
};
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The valid dataset every input starts from.
struct Template {
    manifest: Manifest,
    shard: Vec<u8>,
    data: ShardData,
    work: PathBuf,
}

const POINTS: u32 = 16;

fn template() -> &'static Template {
    static T: OnceLock<Template> = OnceLock::new();
    T.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("c2g-fuzz-shard-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let problem =
            world::Problem::from_json_str(world::BOXES5_JSON)
                .expect("the boxes5 seed parses");
        let header = ManifestHeader {
            profile: "fuzz".into(),
            profile_ron: "()".into(),
            profile_sha256: dataset_io::sha256_hex(b"()"),
            data_sha256: dataset_io::sha256_hex(b"data"),
            kind: DatasetKind::Adaptive,
            split: Split::Train,
            first_workspace: 3,
            num_workspaces: 2,
            workspaces_per_shard: 2,
            points_per_cloud: POINTS,
            sample_kinds: vec!["Branch".into(), "Cross".into()],
            versions: [("dataset-io".to_owned(), "0".to_owned())].into_iter().collect(),
        };
        let mut data = ShardData::default();
        for index in [3u32, 4] {
            let points = (0..POINTS).map(|k| [k as f32 / POINTS as f32, 0.5]).collect();
            data.workspaces.push(WorkspaceEntry {
                index,
                workspace: problem.workspace.clone(),
                rho: 1.0,
                points,
            });
            for k in 0..5 {
                let v = f64::from(k);
                data.pairs.push([1.0 + v, 1.0, 0.1 * v, 8.0, 8.0 - v, -0.2 * v]);
                data.costs.push(10.0 + v);
                data.workspace_index.push(index);
                data.kind.push((k % 2) as u8);
            }
        }
        let dir = root.join("template");
        let mut w = DatasetWriter::create(&dir, header, Slice::WHOLE).expect("template writer");
        w.write_shard(0, &data).expect("template shard");
        let manifest = w.finish().expect("template manifest");
        let shard =
            std::fs::read(dir.join(ManifestHeader::shard_file_name(0))).expect("template bytes");
        Template { manifest, shard, data, work: root.join("work") }
    })
}

fn write_dataset(t: &Template, manifest_text: &str, shard: &[u8]) {
    let _ = std::fs::remove_dir_all(&t.work);
    std::fs::create_dir_all(&t.work).expect("work folder");
    std::fs::write(t.work.join(MANIFEST_FILE), manifest_text).expect("write manifest");
    std::fs::write(t.work.join(ManifestHeader::shard_file_name(0)), shard).expect("write shard");
}

fn names_work_file(e: &DatasetError, t: &Template) -> bool {
    e.to_string().contains(&t.work.display().to_string())
}

fuzz_target!(|input: &[u8]| {
    let t = template();
    let mut ops = Bytes::new(input);
    let mode = ops.u8() % 3;
    match mode {
        // The shard changes and its manifest entry is brought up to date: the decoder sees
        // the mutation.
        0 | 1 => {
            let shard = edit(&t.shard, &mut ops);
            let mut m = t.manifest.clone();
            let fix = mode == 0;
            if fix && let Some(e) = m.shards.first_mut() {
                e.bytes = shard.len() as u64;
                e.sha256 = dataset_io::sha256_hex(&shard);
            }
            let text = m.to_ron().expect("manifest serialises");
            write_dataset(t, &text, &shard);
            let ds = Dataset::open(&t.work).expect("a valid manifest opens");
            match ds.read_shard(0) {
                Ok(data) => {
                    if !fix {
                        assert_eq!(
                            shard, t.shard,
                            "a changed shard was read behind the manifest's back"
                        );
                    }
                    if shard == t.shard {
                        assert_eq!(data, t.data, "the unchanged shard decoded differently");
                    }
                    check_read(t, &data);
                }
                Err(e) => {
                    assert!(shard != t.shard, "the unchanged shard was refused: {e}");
                    assert!(names_work_file(&e, t), "error does not name the file: {e}");
                    if !fix {
                        assert!(
                            matches!(
                                e,
                                DatasetError::TruncatedShard { .. }
                                    | DatasetError::ChecksumMismatch { .. }
                            ),
                            "a changed shard behind the manifest's back gave {e:?}"
                        );
                    }
                }
            }
            let _ = ds.read_workspace(4);
        }
        // The manifest text changes.
        _ => {
            let base = t.manifest.to_ron().expect("manifest serialises");
            let text = edit(base.as_bytes(), &mut ops);
            let Ok(text) = String::from_utf8(text) else { return };
            write_dataset(t, &text, &t.shard);
            match Dataset::open(&t.work) {
                Ok(ds) => {
                    for k in 0..ds.num_shards() {
                        if let Ok(p) = ds.shard_path(k) {
                            assert_eq!(
                                p.parent(),
                                Some(t.work.as_path()),
                                "manifest led outside its folder: {p:?}"
                            );
                        }
                        match ds.read_shard(k) {
                            Ok(data) => check_read(t, &data),
                            Err(e) => {
                                assert!(names_work_file(&e, t), "error does not name the file: {e}")
                            }
                        }
                    }
                }
                Err(e) => assert!(names_work_file(&e, t), "error does not name the manifest: {e}"),
            }
        }
    }
});

/// What a shard that `read_shard` accepted must satisfy. `read_shard` checks the schema
/// (shapes, dtypes, workspace range, cloud size), so those always hold; values are range-
/// checked by `verify`, so a shard that `verify` also accepts must keep every value invariant
/// and one it refuses must be refused with an error naming the file.
fn check_read(t: &Template, d: &ShardData) {
    let n = d.pairs.len();
    assert!(
        d.costs.len() == n && d.workspace_index.len() == n && d.kind.len() == n,
        "ragged shard"
    );
    for w in &d.workspaces {
        assert_eq!(w.points.len(), POINTS as usize, "cloud size");
    }
    match dataset_io::verify(&t.work, &dataset_io::NoCheck) {
        Ok(_) => check_values(d),
        Err(e) => assert!(names_work_file(&e, t), "verify's error does not name the file: {e}"),
    }
}

/// The value invariants `verify` guarantees.
fn check_values(d: &ShardData) {
    for (p, c) in d.pairs.iter().zip(&d.costs) {
        assert!(p.iter().all(|v| v.is_finite()), "non-finite pair {p:?}");
        assert!(c.is_finite() && *c >= 0.0, "bad cost {c}");
    }
    for w in &d.workspaces {
        assert!(w.rho.is_finite() && w.rho > 0.0, "rho {}", w.rho);
        assert!(w.points.iter().flatten().all(|v| v.is_finite()), "non-finite cloud point");
    }
}
