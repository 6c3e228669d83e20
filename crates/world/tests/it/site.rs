//! Sites: the parking profile's site file, parked cars in bays, random boxes on top, and
//! the errors of bad site settings.

use parry2d_f64::query;
use std::path::PathBuf;
use world::{CollisionChecker, GeneratorConfig, Obstacle, SiteConfig, WorldError};

fn datasets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets")
}

/// The generator of `datasets/parking.ron`'s `workspaces` section, with `extra` RON fields.
fn parking(extra: &str) -> GeneratorConfig {
    let text = format!(
        "(name: \"parking\", bounds: (0.0, 40.0, 0.0, 30.0),
          robot: (type: \"rectangle\", length: 4.5, width: 1.8, ref_to_center: 1.25), {extra}
          site: Some((file: \"parking_site.json\",
            bays: [(first: (9.35, 2.8), step: (2.7, 0.0), count: 9, size: (2.7, 5.0), heading: -1.5707963267948966),
                   (first: (9.35, 14.8), step: (2.7, 0.0), count: 9, size: (2.7, 5.0), heading: 1.5707963267948966),
                   (first: (9.35, 20.2), step: (2.7, 0.0), count: 9, size: (2.7, 5.0), heading: -1.5707963267948966)],
            parked: (0.2, 0.8), car: (4.4, 1.8), entrance: Some((2.5, 8.8, 0.0)))))"
    );
    let mut g: GeneratorConfig = ron::from_str(&text).unwrap();
    g.load_site(&datasets()).unwrap();
    g
}

#[test]
fn cars_park_in_bays_and_leave_the_empty_bays_free() {
    let g = parking("");
    g.validate().unwrap();
    let site = g.site.as_ref().unwrap();
    let base = site.base().unwrap().obstacles.len();
    let bays = site.bays();
    assert_eq!(bays.len(), 27);
    let mut parked_total = 0;
    for seed in 0..12 {
        let d = g.generate_site(seed).unwrap();
        assert_eq!(d, g.generate_site(seed).unwrap(), "seed {seed} is not deterministic");
        assert_eq!(g.generate(seed).unwrap(), d.workspace);
        let parked = d.workspace.obstacles.len() - base;
        assert_eq!(parked + d.empty_bays.len(), bays.len(), "seed {seed}");
        parked_total += parked;
        for o in &d.workspace.obstacles[base..] {
            assert!(matches!(o, Obstacle::Box { size, .. } if *size == [4.4, 1.8]), "{o:?}");
        }
        let ck = CollisionChecker::new(&d.workspace, 5.0).unwrap();
        let entrance = site.entrance().unwrap();
        assert!(ck.pose_free(&entrance), "seed {seed}: the entrance is blocked");
        for &i in &d.empty_bays {
            for reversed in [false, true] {
                let p = bays[i].pose(&g.robot, reversed);
                assert!(ck.pose_free(&p), "seed {seed}: empty bay {i} (reversed {reversed}) {p:?}");
            }
        }
        // An occupied bay is not free.
        for (i, bay) in bays.iter().enumerate() {
            if !d.empty_bays.contains(&i) {
                assert!(!ck.pose_free(&bay.pose(&g.robot, false)), "seed {seed}: bay {i}");
            }
        }
    }
    // 20 to 80 % of 27 bays over 12 draws: neither empty nor full on average.
    assert!((12 * 4..=12 * 23).contains(&parked_total), "{parked_total}");
}

#[test]
fn random_boxes_keep_their_gap_from_the_site_and_the_cars() {
    let g = parking(
        "count: (2, 3), size: (0.4, 0.8), gap: 0.5, mix: (boxes: 1.0, rotated_boxes: 1.0, discs: 0.0, polygons: 0.0),",
    );
    let base = g.site.as_ref().unwrap().base().unwrap().obstacles.len();
    for seed in 0..6 {
        let d = g.generate_site(seed).unwrap();
        let cars = 27 - d.empty_bays.len();
        let obs = &d.workspace.obstacles;
        let extra = &obs[base + cars..];
        assert!((2..=3).contains(&extra.len()), "seed {seed}: {} extra", extra.len());
        for (k, e) in extra.iter().enumerate() {
            let a = e.to_parry().unwrap();
            for o in &obs[..base + cars + k] {
                let b = o.to_parry().unwrap();
                let dist = query::distance(&a.0, a.1.as_ref(), &b.0, b.1.as_ref()).unwrap();
                assert!(
                    dist.distance >= 0.5 - 1e-9,
                    "seed {seed}: {e:?} is {} from {o:?}",
                    dist.distance
                );
            }
        }
    }
}

/// Edits the parking generator and checks the error's text.
fn check_err(edit: impl FnOnce(&mut GeneratorConfig), needle: &str) {
    let mut g = parking("");
    edit(&mut g);
    let e = g.validate().and_then(|()| g.generate_site(0).map(|_| ())).unwrap_err();
    assert!(e.to_string().contains(needle), "{needle:?} not in {e}");
}

#[test]
fn bad_sites_are_clear_errors() {
    fn site(g: &mut GeneratorConfig) -> &mut SiteConfig {
        g.site.as_mut().unwrap()
    }
    check_err(|g| site(g).parked = [0.9, 0.2], "`site.parked`");
    check_err(|g| site(g).parked = [0.2, 1.5], "`site.parked[1]` = 1.5");
    check_err(|g| site(g).car = [0.0, 1.8], "`site.car[0]` = 0");
    check_err(|g| site(g).jitter = [0.1, f64::NAN, 0.0], "`site.jitter[1]` = NaN");
    check_err(|g| site(g).bays[1].first = [45.0, 14.8], "bay 9's centre [45.0, 14.8]");
    check_err(|g| site(g).bays[2].count = 0, "`site.bays[2].count`");
    check_err(|g| site(g).bays[0].size = [2.7, -5.0], "`site.bays[0].size[1]` = -5");
    check_err(|g| site(g).entrance = Some([50.0, 8.8, 0.0]), "`site.entrance`");
    check_err(|g| g.bounds.xmax = 30.0, "the site's bounds are [0.0, 40.0, 0.0, 30.0]");
    check_err(|g| *site(g) = SiteConfig::new("parking_site.json"), "not loaded");
    // No site at all: generate_site says so.
    let g = GeneratorConfig::open();
    assert!(matches!(g.generate_site(0), Err(WorldError::MissingField { .. })));
    // A missing base file names the path; a base that names a map is refused.
    let mut g = parking("");
    let e = g.site.as_mut().unwrap();
    e.file = "no_such_site.json".into();
    let err = g.load_site(&datasets()).unwrap_err();
    assert!(err.to_string().contains("no_such_site.json"), "{err}");
    let dir = std::env::temp_dir().join(format!("c2g-site-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lot = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/lot.yaml");
    std::fs::write(
        dir.join("mapped.json"),
        format!("{{\"name\": \"m\", \"map\": {:?}}}", lot.display().to_string()),
    )
    .unwrap();
    g.site.as_mut().unwrap().file = "mapped.json".into();
    let err = g.load_site(&dir).unwrap_err();
    assert!(err.to_string().contains("names a map"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_site_round_trips_and_no_site_is_not_serialised() {
    let g = parking("");
    let text = ron::to_string(&g).unwrap();
    assert!(text.contains("site:") && text.contains("parking_site.json"), "{text}");
    let mut back: GeneratorConfig = ron::from_str(&text).unwrap();
    back.load_site(&datasets()).unwrap();
    assert_eq!(back, g);
    assert_eq!(back.generate(3).unwrap(), g.generate(3).unwrap());
    assert!(!ron::to_string(&GeneratorConfig::cluttered()).unwrap().contains("site"));
    assert!(GeneratorConfig::open().is_obstacle_free() && !g.is_obstacle_free());
}
