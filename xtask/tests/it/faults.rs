//! Fault injection: `gen` killed with SIGKILL mid-way resumes, keeps every shard it had
//! recorded, and ends byte-identical to an uninterrupted run; damaged datasets (a truncated
//! shard, a flipped byte, a manifest pointing outside its folder) are clear errors that name
//! the file and change nothing on disk.

use crate::{TempDir, assert_same_tree, copy_tree, gen_fixture, ok, output, tree, xtask};
use dataset_io::{Manifest, ManifestHeader};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Dataset folders of a profile's output folder.
const DATASETS: [&str; 4] = ["adaptive", "uniform", "validation/adaptive", "validation/uniform"];

/// Shards recorded in a dataset folder's journal (or final manifest), with their files' bytes.
fn recorded(dir: &Path) -> BTreeMap<u32, Vec<u8>> {
    let mut out = BTreeMap::new();
    for name in ["inprogress.manifest.ron", "manifest.ron"] {
        let Ok(text) = std::fs::read_to_string(dir.join(name)) else { continue };
        let m = Manifest::from_ron(&text, &dir.join(name)).unwrap();
        for e in m.shards {
            out.insert(e.shard, std::fs::read(dir.join(&e.file)).unwrap());
        }
    }
    out
}

/// Parses `N workspaces generated, M already complete` from gen's summary.
fn generated_and_skipped(text: &str) -> (usize, usize) {
    let line = text
        .lines()
        .find(|l| l.contains("workspaces generated"))
        .unwrap_or_else(|| panic!("no summary in:\n{text}"));
    let num = |before: &str| -> usize {
        let head = &line[..line.find(before).unwrap()];
        head.split_whitespace().last().unwrap().trim_start_matches(':').parse().unwrap()
    };
    (num(" workspaces generated"), num(" already complete"))
}

#[test]
fn killed_gen_resumes_and_ends_byte_identical() {
    let f = gen_fixture();
    let out = f.dir.path().join("killed");
    let journal = out.join("adaptive").join("inprogress.manifest.ron");
    let mut c = xtask(1);
    c.args(["gen", "--threads", "1", "--profile"]).arg(&f.profile).arg("--out").arg(&out);
    let mut child = c.spawn().unwrap();
    let pid = child.id();
    // Kill it with SIGKILL as soon as two shards of the first dataset are recorded.
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(&journal)
            .ok()
            .and_then(|t| Manifest::from_ron(&t, &journal).ok())
            .map_or(0, |m| m.shards.len());
        if n >= 2 {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "gen finished before it could be killed");
        assert!(t0.elapsed() < Duration::from_secs(120), "gen made no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    for d in DATASETS {
        assert!(!out.join(d).join("manifest.ron").exists(), "{d} was already complete when killed");
    }
    let kept: BTreeMap<&str, BTreeMap<u32, Vec<u8>>> =
        DATASETS.iter().map(|d| (*d, recorded(&out.join(d)))).collect();
    let in_both = kept["adaptive"].keys().filter(|k| kept["uniform"].contains_key(k)).count()
        + kept["validation/adaptive"]
            .keys()
            .filter(|k| kept["validation/uniform"].contains_key(k))
            .count();
    assert!(in_both >= 1, "nothing recorded in both kinds: {kept:?}");

    let mut again = xtask(1);
    again.args(["gen", "--threads", "1", "--profile"]).arg(&f.profile).arg("--out").arg(&out);
    let text = ok(again);
    let (generated, skipped) = generated_and_skipped(&text);
    // One workspace per shard: every shard recorded in both kinds is kept, so at most the
    // shard in flight (recorded in one kind only, or not at all) is redone.
    assert_eq!(skipped, in_both, "{text}");
    assert_eq!(generated + skipped, 13, "{text}");
    for (d, shards) in &kept {
        let now = recorded(&out.join(d));
        for (k, bytes) in shards {
            assert_eq!(now.get(k), Some(bytes), "{d}: recorded shard {k} changed on resume");
        }
    }
    // Byte-identical to the uninterrupted run, apart from the killed process's own hidden
    // temporary file, if it died inside an atomic write.
    let mut resumed = tree(&out);
    let leftovers: Vec<String> = resumed
        .keys()
        .filter(|k| k.rsplit('/').next().is_some_and(|n| n.starts_with('.')))
        .cloned()
        .collect();
    for k in &leftovers {
        assert!(k.ends_with(&format!(".tmp-{pid}")), "unexpected file {k} after resume");
        resumed.remove(k);
    }
    assert_same_tree(&tree(&f.reference), &resumed, "resumed vs uninterrupted");
    eprintln!(
        "gen killed (SIGKILL) with {in_both} of 13 shards recorded in both kinds; the rerun kept \
         {skipped}, generated {generated}, left {leftovers:?}; byte-identical to the uninterrupted run"
    );
}

/// A copy of the reference dataset, damaged by `damage`; returns the folder and the file
/// tree after the damage.
fn damaged(
    label: &str,
    damage: impl FnOnce(&Path),
) -> (TempDir, PathBuf, BTreeMap<String, Vec<u8>>) {
    let f = gen_fixture();
    let tmp = TempDir::new(label);
    let out = tmp.path().join("data");
    copy_tree(&f.reference, &out);
    damage(&out);
    let before = tree(&out);
    (tmp, out, before)
}

/// Runs `verify` on `out`, expects a failure whose message holds every needle, and checks
/// that nothing on disk changed.
fn verify_fails(out: &Path, before: &BTreeMap<String, Vec<u8>>, needles: &[&str]) {
    let mut c = xtask(1);
    c.arg("verify").arg(out);
    let o = output(c);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "verify accepted a damaged dataset");
    for n in needles {
        assert!(err.contains(n), "verify's error lacks {n:?}:\n{err}");
    }
    assert_same_tree(before, &tree(out), "verify changed the damaged dataset");
}

fn shard(out: &Path, k: u32) -> PathBuf {
    out.join("adaptive").join(ManifestHeader::shard_file_name(k))
}

#[test]
fn truncated_shard_is_named_and_gen_repairs_it() {
    let (_tmp, out, before) = damaged("truncated", |out| {
        let p = shard(out, 1);
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    });
    verify_fails(&out, &before, &[&shard(&out, 1).display().to_string(), "truncated"]);
    // A rerun of gen redoes exactly that shard and restores the dataset byte for byte.
    let f = gen_fixture();
    let mut c = xtask(1);
    c.args(["gen", "--threads", "1", "--profile"]).arg(&f.profile).arg("--out").arg(&out);
    let text = ok(c);
    assert_eq!(generated_and_skipped(&text), (1, 12), "{text}");
    assert_same_tree(&tree(&f.reference), &tree(&out), "repaired vs reference");
}

#[test]
fn flipped_byte_is_named() {
    let (_tmp, out, before) = damaged("flipped", |out| {
        let p = shard(out, 2);
        let mut bytes = std::fs::read(&p).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x10;
        std::fs::write(&p, bytes).unwrap();
    });
    verify_fails(&out, &before, &[&shard(&out, 2).display().to_string(), "corrupt", "sha256"]);
}

#[test]
fn damaged_header_with_matching_checksum_is_named() {
    // The manifest is updated to match the damaged bytes, so the size and checksum pass and
    // the safetensors decoder itself has to refuse the file.
    let (_tmp, out, before) = damaged("header", |out| {
        let p = shard(out, 0);
        let mut bytes = std::fs::read(&p).unwrap();
        // Bytes 8.. hold the JSON header; break its opening brace.
        bytes[8] = b'[';
        std::fs::write(&p, &bytes).unwrap();
        let mpath = out.join("adaptive").join("manifest.ron");
        let mut m = Manifest::read(&mpath).unwrap();
        m.shards[0].sha256 = dataset_io::sha256_hex(&bytes);
        std::fs::write(&mpath, m.to_ron().unwrap()).unwrap();
    });
    verify_fails(&out, &before, &[&shard(&out, 0).display().to_string(), "corrupt"]);
}

#[test]
fn manifest_pointing_outside_its_folder_is_named() {
    let (_tmp, out, before) = damaged("outside", |out| {
        let mpath = out.join("adaptive").join("manifest.ron");
        // A real file outside the folder, so that following the path would have "worked".
        std::fs::copy(shard(out, 0), out.join("outside.safetensors")).unwrap();
        let text = std::fs::read_to_string(&mpath).unwrap();
        let name = ManifestHeader::shard_file_name(0);
        assert!(text.contains(&name));
        std::fs::write(&mpath, text.replacen(&name, "../outside.safetensors", 1)).unwrap();
    });
    let manifest = out.join("adaptive").join("manifest.ron");
    verify_fails(&out, &before, &[&manifest.display().to_string(), "outside its folder"]);
}

#[test]
fn gen_into_another_profiles_folder_overwrites_nothing() {
    let (tmp, out, before) = damaged("other-profile", |_| {});
    let mut edits = crate::GEN_EDITS.to_vec();
    edits.push(("seed: 7", "seed: 8"));
    let other = crate::profile(tmp.path(), "faults", &edits);
    let mut c = xtask(1);
    c.args(["gen", "--threads", "1", "--profile"]).arg(&other).arg("--out").arg(&out);
    let o = output(c);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "gen wrote into a folder of another profile");
    assert!(err.contains("manifest.ron") && err.contains("different dataset"), "{err}");
    assert_same_tree(&before, &tree(&out), "gen changed another profile's dataset");
}

/// The step of a checkpoint file, read from the counters RON in its safetensors header.
fn checkpoint_step(path: &Path) -> Option<u64> {
    let bytes = std::fs::read(path).ok()?;
    let n = u64::from_le_bytes(bytes.get(..8)?.try_into().ok()?) as usize;
    let header: serde_json::Value = serde_json::from_slice(bytes.get(8..8 + n)?).ok()?;
    let state = header
        .get("__metadata__")?
        .as_object()?
        .values()
        .find_map(|v| v.as_str().filter(|s| s.contains("step")))?;
    let at = state.find("step:")? + "step:".len();
    state[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
}

#[test]
fn killed_train_resumes_from_its_checkpoint_and_ends_byte_identical() {
    let tmp = TempDir::new("train-kill");
    let (whole, killed) = (crate::train_fixture(), tmp.path().join("killed"));
    let ckpt = killed.join(hof_net::CHECKPOINT_FILE);
    let mut child = crate::train_cmd(&killed, 1, false).spawn().unwrap();
    let t0 = Instant::now();
    // Kill it with SIGKILL once a checkpoint past the first is on disk.
    let at_kill = loop {
        if let Some(s) = checkpoint_step(&ckpt).filter(|&s| s >= 20) {
            break s;
        }
        assert!(child.try_wait().unwrap().is_none(), "train finished before it could be killed");
        assert!(t0.elapsed() < Duration::from_secs(120), "train wrote no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    };
    child.kill().unwrap();
    child.wait().unwrap();
    let on_disk = checkpoint_step(&ckpt).unwrap();
    assert!(
        on_disk >= at_kill && on_disk < crate::TRAIN_STEPS,
        "checkpoint at step {on_disk} after the kill"
    );
    assert!(!killed.join(hof_net::REPORT_FILE).exists(), "train had finished when killed");

    let text = ok(crate::train_cmd(&killed, 1, true));
    let report: hof_net::TrainReport =
        ron::from_str(&std::fs::read_to_string(killed.join(hof_net::REPORT_FILE)).unwrap())
            .unwrap();
    // The rerun started from the last checkpoint written before the kill: at most the steps
    // since it (one checkpoint interval) were lost.
    assert_eq!(report.start_step, on_disk, "{text}");
    // It ends where the uninterrupted run ended (the step cap, or early stopping).
    let whole_report: hof_net::TrainReport =
        ron::from_str(&std::fs::read_to_string(whole.join(hof_net::REPORT_FILE)).unwrap()).unwrap();
    assert_eq!((report.steps, report.stop), (whole_report.steps, whole_report.stop), "{text}");
    let mut resumed = crate::model_bytes(&killed);
    resumed.retain(|k, _| !k.rsplit('/').next().is_some_and(|n| n.starts_with('.')));
    assert_same_tree(&crate::model_bytes(whole), &resumed, "resumed vs uninterrupted training");
    eprintln!(
        "train killed (SIGKILL) with its checkpoint at step {on_disk} of {}; the rerun resumed \
         there and ended byte-identical",
        crate::TRAIN_STEPS
    );
}
