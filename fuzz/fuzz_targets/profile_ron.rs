//! Fuzzes the run-profile parser (`runs::Profile`, the one the xtask uses).
//!
//! Asserted: no panic; an accepted profile validates again after a RON round trip and keeps
//! its training and held-out workspace ranges apart.
#![no_main]

use libfuzzer_sys::fuzz_target;
use runs::Profile;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(p) = Profile::parse(text, "fuzz input") else { return };
    if let Err(e) = p.validate() {
        panic!("parsed profile does not validate: {}", runs::error_chain(&e));
    }
    let train = p.train_workspaces();
    let held = p.validation_workspaces();
    assert!(train.end <= held.start, "training {train:?} overlaps held-out {held:?}");
    let cfg = ron::ser::PrettyConfig::new();
    match ron::ser::to_string_pretty(&p, cfg) {
        Ok(again) => match Profile::parse(&again, "round trip") {
            Ok(q) => assert_eq!(q, p, "RON round trip changed the profile:\n{again}"),
            Err(e) => panic!("own RON rejected: {}\n{again}", runs::error_chain(&e)),
        },
        Err(e) => panic!("accepted profile does not serialise: {e}"),
    }
});
