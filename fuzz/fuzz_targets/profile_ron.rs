//! Fuzzes the run-profile parser (`xtask/src/profile.rs`, compiled in here by path so that
//! the fuzzed code is exactly the xtask's).
//!
//! Asserted: no panic; an accepted profile validates again after a RON round trip and keeps
//! its training and held-out workspace ranges apart.
#![no_main]

#[allow(dead_code, unused_imports)]
#[path = "../../xtask/src/profile.rs"]
mod profile;

use libfuzzer_sys::fuzz_target;
use profile::Profile;

/// The repository root, as the xtask finds it (the profile module asks for it).
#[allow(dead_code)]
fn project_root() -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(std::path::PathBuf::from).unwrap_or(dir)
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(p) = Profile::parse(text, "fuzz input") else { return };
    if let Err(e) = p.validate() {
        panic!("parsed profile does not validate: {e:#}");
    }
    let train = p.train_workspaces();
    let held = p.validation_workspaces();
    assert!(train.end <= held.start, "training {train:?} overlaps held-out {held:?}");
    let cfg = ron::ser::PrettyConfig::new();
    match ron::ser::to_string_pretty(&p, cfg) {
        Ok(again) => match Profile::parse(&again, "round trip") {
            Ok(q) => assert_eq!(q, p, "RON round trip changed the profile:\n{again}"),
            Err(e) => panic!("own RON rejected: {e:#}\n{again}"),
        },
        Err(e) => panic!("accepted profile does not serialise: {e}"),
    }
});
