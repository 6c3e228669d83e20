//! Fuzzes the ROS `map_server` YAML reader of `world` (`MapYaml::parse`), the file a
//! workspace's `"map"` key names.
//!
//! Asserted: no panic; an accepted YAML names an image and has a finite positive resolution,
//! a finite origin without yaw, and thresholds with 0 ≤ free < occupied ≤ 1 — the checks
//! whose failures are `WorldError::Map` errors naming the field.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use world::MapYaml;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let meta = match MapYaml::parse(text, Path::new("fuzz.yaml")) {
        Ok(m) => m,
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("fuzz.yaml"), "the error does not name the file: {msg}");
            return;
        }
    };
    assert!(!meta.image.is_empty());
    assert!(meta.resolution.is_finite() && meta.resolution > 0.0, "{meta:?}");
    assert!(meta.origin.iter().all(|v| v.is_finite()) && meta.origin[2] == 0.0, "{meta:?}");
    assert!(
        (0.0..=1.0).contains(&meta.free_thresh)
            && (0.0..=1.0).contains(&meta.occupied_thresh)
            && meta.free_thresh < meta.occupied_thresh,
        "{meta:?}"
    );
});
