//! Sites: the parking profile's site file, parked cars in bays, random boxes on top, and
//! the errors of bad site settings.

use parry2d_f64::query;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use world::{
    CollisionChecker, GeneratorConfig, MAX_SITE_RECTANGLES, Obstacle, Problem, SiteConfig,
    Workspace, WorldError,
};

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
    // A missing base file names the setting and the path.
    let mut g = parking("");
    let e = g.site.as_mut().unwrap();
    e.file = "no_such_site.json".into();
    let err = g.load_site(&datasets()).unwrap_err();
    assert!(err.to_string().contains("`site.file`"), "{err}");
    assert!(err.to_string().contains("no_such_site.json"), "{err}");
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

fn examples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples")
}

/// A generator on the site file `file` in `dir`, with `site` RON fields besides `file`.
fn map_site(dir: &Path, file: &str, site: &str) -> Result<GeneratorConfig, WorldError> {
    let text = format!(
        "(name: \"lot\", bounds: (0.0, 40.0, 0.0, 30.0),
          robot: (type: \"rectangle\", length: 4.5, width: 1.8, ref_to_center: 1.25),
          site: Some((file: {file:?}, parked: (0.0, 0.6), {site})))"
    );
    let mut g: GeneratorConfig = ron::from_str(&text).unwrap();
    g.load_site(dir)?;
    g.validate()?;
    Ok(g)
}

/// A folder under the temporary folder, removed when dropped.
struct Temp(PathBuf);

impl Temp {
    fn new(label: &str) -> Temp {
        let dir = std::env::temp_dir().join(format!("c2g-site-{label}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Temp(dir)
    }

    /// Writes `text` to `name` in the folder.
    fn write(&self, name: &str, text: &str) -> &Temp {
        std::fs::write(self.0.join(name), text).unwrap();
        self
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The example lot map as a problem (`parking_entrance_to_bay.json` names it).
fn mapped_lot() -> Problem {
    Problem::load(examples().join("parking_entrance_to_bay.json")).unwrap()
}

#[test]
fn a_map_site_is_stored_inline_with_its_bays_and_entrance_from_the_file() {
    let g = map_site(&examples(), "parking_lot_site.json", "").unwrap();
    let site = g.site.as_ref().unwrap();
    assert_eq!(site.base_maps(), ["parking_lot.yaml"]);
    // Bays and entrance came from the file.
    assert_eq!(site.bays().len(), 7);
    assert_eq!(site.entrance, Some([2.0, 8.8, 0.0]));
    let base = site.base().unwrap();
    let map = mapped_lot().workspace;
    let grid = map.map().unwrap();
    assert_eq!(base.bounds, map.bounds);
    assert_eq!(base.obstacles.len(), grid.rectangle_count());
    assert!(base.obstacles.iter().all(|o| matches!(o, Obstacle::Aabb { .. })));
    // Every drawn workspace is self-contained: it names no map and reads back the same.
    for seed in 0..4 {
        let d = g.generate_site(seed).unwrap();
        assert_eq!(d, g.generate_site(seed).unwrap());
        assert!(d.workspace.map().is_none());
        let json = d.workspace.to_json_pretty();
        assert!(!json.contains("\"map\""), "seed {seed}");
        assert_eq!(Workspace::from_json_str(&json).unwrap(), d.workspace);
        let ck = CollisionChecker::new(&d.workspace, 5.0).unwrap();
        assert!(ck.pose_free(&site.entrance().unwrap()), "seed {seed}: entrance");
        for &i in &d.empty_bays {
            let p = site.bays()[i].pose(&g.robot, false);
            assert!(ck.pose_free(&p), "seed {seed}: empty bay {i}");
        }
    }
}

#[test]
fn inline_boxes_check_as_the_map_does() {
    let map = mapped_lot().workspace;
    let inline = map.inline_maps(MAX_SITE_RECTANGLES).unwrap();
    let a = CollisionChecker::new(&map, 5.0).unwrap();
    let b = CollisionChecker::new(&inline, 5.0).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut free, mut arcs) = (0, 0);
    for _ in 0..20_000 {
        let p = rs_curves::Pose::new(
            rng.random_range(0.0..40.0),
            rng.random_range(0.0..30.0),
            rng.random_range(-3.2..3.2),
        );
        let f = a.pose_free(&p);
        assert_eq!(f, b.pose_free(&p), "{p:?}");
        free += usize::from(f);
        let k = rng.random_range(-0.2..0.2);
        let len = rng.random_range(-6.0..6.0);
        let af = a.arc_free(&p, k, len);
        assert_eq!(af, b.arc_free(&p, k, len), "{p:?} {k} {len}");
        arcs += usize::from(af);
    }
    // Both kinds of answer occur.
    assert!((2_000..18_000).contains(&free), "{free}");
    assert!(arcs > 500, "{arcs}");
}

#[test]
fn the_profile_overrides_the_files_bays_and_entrance() {
    let row = "bays: [(first: (15.05, 2.8), step: (10.0, 0.0), count: 2, size: (2.5, 5.0), heading: -1.5707963267948966)]";
    let g = map_site(
        &examples(),
        "parking_lot_site.json",
        &format!("{row}, entrance: Some((3.0, 8.8, 0.0))"),
    )
    .unwrap();
    let site = g.site.as_ref().unwrap();
    assert_eq!(site.bays().len(), 2);
    assert_eq!(site.entrance, Some([3.0, 8.8, 0.0]));
    // A site file that gives neither leaves the profile's alone (the parking profile).
    let p = parking("");
    assert_eq!(p.site.as_ref().unwrap().bays().len(), 27);
}

#[test]
fn unknown_cells_follow_the_maps_setting() {
    let t = Temp::new("unknown");
    let lot = examples().join("lot.yaml");
    let lot = lot.display();
    t.write("occupied.json", &format!("{{\"name\": \"a\", \"map\": {:?}}}", lot.to_string()));
    t.write(
        "free.json",
        &format!(
            "{{\"name\": \"b\", \"map\": {{\"file\": {:?}, \"unknown\": \"free\"}}}}",
            lot.to_string()
        ),
    );
    let count = |file: &str| {
        let mut s = SiteConfig::new(file);
        s.load(&t.0).unwrap();
        s.base().unwrap().obstacles.len()
    };
    let p = Problem::load(examples().join("lot_problem.json")).unwrap();
    let occupied = p.workspace.map().unwrap().rectangle_count();
    assert_eq!(count("occupied.json"), occupied);
    assert!(count("free.json") < occupied, "the unmapped corner is free");
}

/// A `w` × `h` checkerboard map at 10 cm in `t` as `board.yaml`.
fn checkerboard(t: &Temp, w: usize, h: usize) {
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    pgm.extend((0..w * h).map(|i| if (i % w + i / w).is_multiple_of(2) { 0u8 } else { 254 }));
    std::fs::write(t.0.join("board.pgm"), pgm).unwrap();
    t.write(
        "board.yaml",
        "image: board.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
}

#[test]
fn bad_map_sites_are_clear_errors() {
    let t = Temp::new("bad");
    let examples = examples().display().to_string();
    let lot = format!("{examples}/parking_lot.yaml");
    let err = |file: &str, site: &str| {
        let e = map_site(&t.0, file, site).unwrap_err().to_string();
        eprintln!("{file}: {e}");
        e
    };
    let bays = |rows: &str| format!("{{\"name\": \"s\", \"map\": {lot:?}, \"bays\": [{rows}]}}");
    // The map's image is missing.
    t.write("gone.yaml", "image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    t.write("no_image.json", "{\"name\": \"s\", \"map\": \"gone.yaml\"}");
    let e = err("no_image.json", "");
    assert!(
        e.contains("`site.file`")
            && e.contains("no_image.json")
            && e.contains("`image`: cannot read")
            && e.contains("gone.pgm"),
        "{e}"
    );
    // A bay outside the bounds, from the file: the field names the file.
    t.write("outside.json", &bays(r#"{"first": [45.0, 2.8], "step": [0, 0], "count": 1, "size": [2.5, 5.0], "heading": 0}"#));
    let e = err("outside.json", "");
    assert!(
        e.contains("site.file(outside.json).bays") && e.contains("outside the base's bounds"),
        "{e}"
    );
    // Every bay of the south row, most of them holding a car drawn into the map.
    t.write("occupied.json", &bays(r#"{"first": [7.55, 2.8], "step": [2.5, 0], "count": 11, "size": [2.5, 5.0], "heading": -1.5707963267948966}"#));
    let e = err("occupied.json", "");
    assert!(
        e.contains("site.file(occupied.json).bays")
            && e.contains("bay 0 ")
            && e.contains("occupied or unknown cell"),
        "{e}"
    );
    // A bad value in a file's bay row.
    t.write("zero.json", &bays(r#"{"first": [15.05, 2.8], "step": [0, 0], "count": 0, "size": [2.5, 5.0], "heading": 0}"#));
    assert!(err("zero.json", "").contains("`site.file(zero.json).bays[0].count`"));
    // The same bays from the profile are named as the profile's.
    t.write("plain.json", &format!("{{\"name\": \"s\", \"map\": {lot:?}}}"));
    let e = err(
        "plain.json",
        "bays: [(first: (7.55, 2.8), step: (2.5, 0.0), count: 11, size: (2.5, 5.0), heading: -1.5707963267948966)]",
    );
    assert!(e.contains("`site.bays`") && e.contains("bay 0 "), "{e}");
    // An entrance on the curb.
    t.write(
        "curb.json",
        &format!("{{\"name\": \"s\", \"map\": {lot:?}, \"entrance\": [0.1, 2.0, 0.0]}}"),
    );
    let e = err("curb.json", "");
    assert!(
        e.contains("site.file(curb.json).entrance") && e.contains("lies on the base's obstacles"),
        "{e}"
    );
    // An unknown key in the site file.
    t.write("typo.json", &format!("{{\"name\": \"s\", \"map\": {lot:?}, \"bay\": []}}"));
    let e = err("typo.json", "");
    assert!(e.contains("`site.file`") && e.contains("bay"), "{e}");
    // A map too fragmented to store inline: the error gives the count.
    checkerboard(&t, 300, 300);
    t.write("board.json", "{\"name\": \"s\", \"map\": \"board.yaml\"}");
    let mut s = SiteConfig::new("board.json");
    let e = s.load(&t.0).unwrap_err();
    assert!(
        matches!(&e, WorldError::SiteFile { source, .. }
        if matches!(**source, WorldError::TooManyRectangles { rectangles: 45_000, max: MAX_SITE_RECTANGLES, .. })),
        "{e}"
    );
    assert!(
        e.to_string().contains("45000 rectangles") && e.to_string().contains("at most 20000"),
        "{e}"
    );
    // The RON form of a site file reads the same as the JSON one.
    t.write("site.ron", &format!("(name: \"s\", map: {lot:?}, bays: [(first: (15.05, 2.8), step: (10.0, 0.0), count: 2, size: (2.5, 5.0), heading: -1.5707963267948966)], entrance: (2.0, 8.8, 0.0))"));
    let g = map_site(&t.0, "site.ron", "").unwrap();
    assert_eq!(g.site.as_ref().unwrap().bays().len(), 2);
    assert_eq!(g.site.as_ref().unwrap().entrance, Some([2.0, 8.8, 0.0]));
}
