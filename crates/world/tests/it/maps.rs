//! ROS `map_server` maps: a YAML + PGM pair written as `map_saver` writes it, each mode and
//! `negate`, against cells computed by hand; the workspace `map` key; bad map files.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rs_curves::Pose;
use world::{
    CollisionChecker, Footprint, GridMap, MapMode, Obstacle, OccupancyGrid, Problem, UnknownCells,
    Workspace, WorldError,
};

/// A fresh folder under the target directory's tmp (removed first if a previous run left it).
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("world-maps-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The pixels of a 4 × 3 image, top row first, chosen to sit on both sides of both
/// thresholds: 205 is map_saver's unknown (occupancy 50/255 = 0.196078, just above 0.196),
/// 90 gives 0.647 (just below 0.65).
const PIXELS: [[u8; 4]; 3] = [[0, 254, 205, 100], [128, 255, 50, 200], [10, 90, 230, 160]];

/// A binary PGM exactly as ROS 1's map_saver writes one (header, comment, maxval 255).
fn write_pgm(path: &Path, rows: &[[u8; 4]]) {
    let mut bytes =
        format!("P5\n# CREATOR: map_saver.cpp 0.050 m/pix\n{} {}\n255\n", 4, rows.len())
            .into_bytes();
    for r in rows {
        bytes.extend_from_slice(r);
    }
    std::fs::write(path, bytes).unwrap();
}

/// map_saver's YAML, with the given `negate` and an optional `mode` line.
fn write_yaml(path: &Path, image: &str, negate: u8, mode: Option<&str>) {
    let mut text = format!(
        "image: {image}\nresolution: 0.050000\norigin: [-1.000000, -2.000000, 0.000000]\nnegate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    );
    if let Some(m) = mode {
        text.push_str(&format!("mode: {m}\n"));
    }
    text.push('\n');
    std::fs::write(path, text).unwrap();
}

/// The grid's cells as rows, bottom row first.
fn rows(g: &OccupancyGrid) -> Vec<Vec<i8>> {
    g.cells().chunks(g.width()).map(<[i8]>::to_vec).collect()
}

#[test]
fn map_saver_pgm_loads_with_ros_occupancy_in_every_mode() {
    let dir = scratch("modes");
    write_pgm(&dir.join("map.pgm"), &PIXELS);
    // Hand-computed: occupancy = 1 - v/255 (v/255 with negate); > 0.65 occupied (100),
    // < 0.196 free (0), else unknown (-1) in trinary, round-half-even((occ - 0.196) /
    // (0.65 - 0.196) * 100) in scale; raw is the grey value itself when it is 0..=100.
    // Rows bottom first: the image's last row is the map's row 0.
    type Case<'a> = (u8, Option<&'a str>, MapMode, [[i8; 4]; 3]);
    let cases: [Case<'_>; 5] = [
        (0, None, MapMode::Trinary, [[100, -1, 0, -1], [-1, 0, 100, -1], [100, 0, -1, -1]]),
        (
            1,
            Some("trinary"),
            MapMode::Trinary,
            [[0, -1, 100, -1], [-1, 100, -1, 100], [0, 100, 100, -1]],
        ),
        (0, Some("scale"), MapMode::Scale, [[100, 99, 0, 39], [67, 0, 100, 4], [100, 0, 0, 91]]),
        (
            1,
            Some("scale"),
            MapMode::Scale,
            [[0, 35, 100, 95], [67, 100, 0, 100], [0, 100, 100, 43]],
        ),
        (0, Some("raw"), MapMode::Raw, [[10, 90, -1, -1], [-1, -1, 50, -1], [0, -1, -1, 100]]),
    ];
    for (negate, mode, want_mode, want) in cases {
        let yaml = dir.join(format!("map-{negate}-{}.yaml", mode.unwrap_or("none")));
        write_yaml(&yaml, "map.pgm", negate, mode);
        let (grid, meta) = OccupancyGrid::load_ros(&yaml).unwrap();
        assert_eq!(meta.mode, want_mode);
        assert_eq!(meta.negate, negate == 1);
        assert_eq!((grid.width(), grid.height()), (4, 3));
        assert_eq!(grid.origin(), [-1.0, -2.0]);
        let want: Vec<Vec<i8>> = want.iter().map(|r| r.to_vec()).collect();
        assert_eq!(rows(&grid), want, "negate {negate} mode {mode:?}");
        let e = grid.extent();
        assert_eq!([e.xmin, e.xmax, e.ymin, e.ymax], [-1.0, -1.0 + 4.0 * 0.05, -2.0, -2.0 + 0.15]);
    }
}

#[test]
fn unknown_cells_block_by_default_and_free_on_request() {
    let dir = scratch("unknown");
    write_pgm(&dir.join("map.pgm"), &PIXELS);
    write_yaml(&dir.join("map.yaml"), "map.pgm", 0, None);
    let (grid, _) = OccupancyGrid::load_ros(dir.join("map.yaml")).unwrap();
    let blocked = |m: &GridMap| -> Vec<bool> {
        (0..3).flat_map(|y| (0..4).map(move |x| (x, y))).map(|(x, y)| m.blocked(x, y)).collect()
    };
    let occ = GridMap::from_grid(grid.clone(), UnknownCells::Occupied);
    let free = GridMap::from_grid(grid.clone(), UnknownCells::Free);
    let cells = grid.cells();
    for (i, (&v, (a, b))) in
        cells.iter().zip(blocked(&occ).into_iter().zip(blocked(&free))).enumerate()
    {
        assert_eq!(a, v != 0, "cell {i} = {v}, unknown occupied");
        assert_eq!(b, v == 100, "cell {i} = {v}, unknown free");
    }
}

#[test]
fn png_with_alpha_follows_map_server() {
    let dir = scratch("png");
    // 2 × 1 RGBA: a black opaque pixel and a black half-transparent one.
    let img = image::RgbaImage::from_raw(2, 1, vec![0, 0, 0, 255, 0, 0, 0, 128]).unwrap();
    img.save(dir.join("map.png")).unwrap();
    // Trinary averages alpha in: (0 + 0 + 0 + 128) / 4 → occupancy 1 - 32/255 → occupied.
    write_yaml(&dir.join("t.yaml"), "map.png", 0, None);
    let (g, _) = OccupancyGrid::load_ros(dir.join("t.yaml")).unwrap();
    assert_eq!(g.cells(), &[100, 100]);
    // Scale: a pixel that is not opaque is unknown.
    write_yaml(&dir.join("s.yaml"), "map.png", 0, Some("scale"));
    let (g, _) = OccupancyGrid::load_ros(dir.join("s.yaml")).unwrap();
    assert_eq!(g.cells(), &[100, -1]);
}

#[test]
fn workspace_map_key_is_relative_to_the_problem_file_and_gives_bounds() {
    let dir = scratch("problem");
    std::fs::create_dir_all(dir.join("maps")).unwrap();
    write_pgm(&dir.join("maps/map.pgm"), &PIXELS);
    write_yaml(&dir.join("maps/lot.yaml"), "map.pgm", 0, None);
    let json = r#"{"name": "p", "workspace": {"name": "w", "map": "maps/lot.yaml"},
                   "start": [-0.9, -1.9, 0], "goal": [-0.85, -1.9, 0], "rho": 1}"#;
    std::fs::write(dir.join("p.json"), json).unwrap();
    let p = Problem::load(dir.join("p.json")).unwrap();
    let b = p.workspace.bounds;
    assert_eq!([b.xmin, b.xmax, b.ymin, b.ymax], [-1.0, -0.8, -2.0, -1.85]);
    let map = p.workspace.map().unwrap();
    assert_eq!(map.file(), Some("maps/lot.yaml"));
    assert_eq!(map.unknown(), UnknownCells::Occupied);
    // Written back: the path as given, the bounds explicit; read back from the same folder.
    let text = p.to_json_pretty();
    assert!(text.contains(r#""map": "maps/lot.yaml""#), "{text}");
    let q = Problem::from_json_str_in(&text, &dir).unwrap();
    assert_eq!(q, p);
    // The settings form, with explicit bounds larger than the grid (outside it is free).
    let json = r#"{"name": "p", "workspace": {"name": "w", "bounds": [-2, 1, -3, 1],
                   "map": {"file": "maps/lot.yaml", "unknown": "free"}},
                   "start": [0.5, 0.5, 0], "goal": [0.5, 0.6, 0], "rho": 1}"#;
    let p = Problem::from_json_str_in(json, &dir).unwrap();
    assert_eq!(p.workspace.map().unwrap().unknown(), UnknownCells::Free);
    let text = p.to_json_pretty();
    assert!(text.contains(r#""unknown": "free""#), "{text}");
    assert_eq!(Problem::from_json_str_in(&text, &dir).unwrap(), p);
    // Cell (0, 0) (image bottom-left, pixel 10) is occupied; cell (2, 0) (pixel 230) free.
    let c = CollisionChecker::new(&p.workspace, 1.0).unwrap();
    assert!(!c.pose_free(&Pose::new(-0.975, -1.975, 0.0)));
    assert!(c.pose_free(&Pose::new(-0.875, -1.975, 0.0)));
    // Closed cells: the shared edge of cells (1, 0) (unknown → free here) and (0, 0).
    assert!(!c.pose_free(&Pose::new(-0.95, -1.975, 0.0)));
    assert!(c.pose_free(&Pose::new(-0.95 + 1e-9, -1.975, 0.0)));
    assert!(c.pose_free(&Pose::new(0.5, 0.5, 0.0)));
}

#[test]
fn map_obstacle_in_the_list_and_point_cloud_on_the_boundary() {
    let dir = scratch("cloud");
    // A 10 × 10 free map with one occupied 2 × 3 block at cells x 3..5, y 4..7.
    let mut rows = vec![[254u8; 10]; 10];
    for (img_y, row) in rows.iter_mut().enumerate() {
        let y = 9 - img_y;
        for (x, v) in row.iter_mut().enumerate() {
            if (3..5).contains(&x) && (4..7).contains(&y) {
                *v = 0;
            }
        }
    }
    let mut bytes = b"P5\n10 10\n255\n".to_vec();
    for r in &rows {
        bytes.extend_from_slice(r);
    }
    std::fs::write(dir.join("m.pgm"), bytes).unwrap();
    std::fs::write(
        dir.join("m.yaml"),
        "image: m.pgm\nresolution: 1.0\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let json = r#"{"name": "w", "bounds": [0, 10, 0, 10],
                   "obstacles": [{"type": "circle", "center": [8, 8], "radius": 0.5},
                                 {"type": "map", "file": "m.yaml"}]}"#;
    let ws = Workspace::from_json_str_in(json, &dir).unwrap();
    let Obstacle::Grid(map) = &ws.obstacles[1] else { panic!("not a map: {:?}", ws.obstacles) };
    assert_eq!(map.rectangle_count(), 1);
    assert_eq!(ws.obstacles[1].extent(), [3.0, 5.0, 4.0, 7.0]);
    assert!((ws.obstacles[1].perimeter() - 10.0).abs() < 1e-12);
    assert!(ws.map().is_none(), "a map not at position 0 is a listed obstacle");
    let text = ws.to_json_pretty();
    assert_eq!(Workspace::from_json_str_in(&text, &dir).unwrap(), ws);
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let only_map = Workspace { obstacles: vec![ws.obstacles[1].clone()], ..ws.clone() };
    let cloud = only_map.point_cloud(500, &mut rng);
    for p in cloud {
        let (x, y) = (f64::from(p[0]) * 10.0, f64::from(p[1]) * 10.0);
        let on_x = ((x - 3.0).abs() < 1e-5 || (x - 5.0).abs() < 1e-5) && (4.0..=7.0).contains(&y);
        let on_y = ((y - 4.0).abs() < 1e-5 || (y - 7.0).abs() < 1e-5) && (3.0..=5.0).contains(&x);
        assert!(on_x || on_y, "({x}, {y}) is not on the block's outline");
    }
}

#[test]
fn bad_map_files_name_the_file_and_field() {
    let dir = scratch("bad");
    write_pgm(&dir.join("map.pgm"), &PIXELS);
    std::fs::write(dir.join("junk.pgm"), b"GIF89a not a map").unwrap();
    let base = "image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    // A 1 × 1 BMP: a real image, of a type map files may not use.
    let bmp: [u8; 58] = [
        0x42, 0x4d, 58, 0, 0, 0, 0, 0, 0, 0, 54, 0, 0, 0, 40, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,
        0, 24, 0, 0, 0, 0, 0, 4, 0, 0, 0, 0x13, 0x0b, 0, 0, 0x13, 0x0b, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        0, 255, 255, 255, 0,
    ];
    std::fs::write(dir.join("map.bmp"), bmp).unwrap();
    let cases: [(&str, String, &str); 16] = [
        ("no image", base.replace("image: map.pgm\n", ""), "`image`"),
        ("zero resolution", base.replace("0.05", "0"), "`resolution`"),
        ("nan resolution", base.replace("0.05", ".nan"), "`resolution`"),
        ("infinite resolution", base.replace("0.05", ".inf"), "`resolution`"),
        ("negative resolution", base.replace("0.05", "-0.05"), "`resolution`"),
        ("infinite origin", base.replace("[0, 0, 0]", "[.inf, 0, 0]"), "`origin[0]`"),
        ("nan origin", base.replace("[0, 0, 0]", "[0, .nan, 0]"), "`origin[1]`"),
        ("threshold below 0", base.replace("0.196", "-0.1"), "`free_thresh`"),
        ("unsupported image type", base.replace("map.pgm", "map.bmp"), "`image`"),
        ("short origin", base.replace("[0, 0, 0]", "[0, 0]"), "`origin`"),
        ("rotated", base.replace("[0, 0, 0]", "[0, 0, 0.5]"), "`origin[2]`"),
        ("threshold above 1", base.replace("0.65", "1.5"), "`occupied_thresh`"),
        ("thresholds swapped", base.replace("0.196", "0.7"), "`free_thresh`"),
        ("unknown mode", format!("{base}mode: fancy\n"), "`mode`"),
        ("missing image file", base.replace("map.pgm", "none.pgm"), "none.pgm"),
        ("not an image", base.replace("map.pgm", "junk.pgm"), "`image`"),
    ];
    for (what, text, mention) in cases {
        let yaml = dir.join("bad.yaml");
        std::fs::write(&yaml, text).unwrap();
        let err = OccupancyGrid::load_ros(&yaml).map(|_| ()).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, WorldError::Map { .. } | WorldError::Io { .. }), "{what}: {err:?}");
        assert!(msg.contains(mention), "{what}: `{msg}` does not mention {mention}");
    }
}

/// A header that claims more cells than memory should hold fails with the size, before
/// any pixel is allocated; so does an image of no cells.
#[test]
fn huge_maps_fail_with_their_size() {
    let meta = world::MapYaml::parse(
        "image: x.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        Path::new("x.yaml"),
    )
    .unwrap();
    let huge = b"P5\n100000 100000\n255\n";
    let err = OccupancyGrid::from_image_bytes(huge, &meta, Path::new("huge.pgm")).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, WorldError::MapTooLarge { width: 100_000, height: 100_000, .. }),
        "{err:?}"
    );
    assert!(msg.contains("100000 × 100000") && msg.contains("huge.pgm"), "{msg}");
    let err = OccupancyGrid::from_image_bytes(b"P5\n0 7\n255\n", &meta, Path::new("empty.pgm"))
        .unwrap_err();
    assert!(
        matches!(err, WorldError::MapTooLarge { width: 0, height: 7, .. })
            || err.to_string().contains("image"),
        "{err:?}"
    );
    // The in-memory constructor refuses the same sizes without allocating them.
    assert!(OccupancyGrid::new(1 << 14, 1 << 14, 0.05, [0.0, 0.0], Vec::new()).is_err());
}

#[test]
fn in_memory_grid_checks_like_its_cells() {
    // 3 × 2 cells of 1 m: only (1, 0) occupied.
    let grid = OccupancyGrid::new(3, 2, 1.0, [0.0, 0.0], vec![0, 100, 0, 0, 0, 0]).unwrap();
    let map = GridMap::from_grid(grid, UnknownCells::Occupied);
    let ws = Workspace {
        name: "g".into(),
        bounds: world::Bounds::new(0.0, 3.0, 0.0, 2.0).unwrap(),
        obstacles: vec![Obstacle::Grid(Arc::new(map))],
        robot: Footprint::Disc { radius: 0.2 },
    };
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    assert!(!c.pose_free(&Pose::new(1.5, 0.5, 0.0)));
    assert!(!c.pose_free(&Pose::new(0.8, 0.5, 0.0)));
    assert!(c.pose_free(&Pose::new(0.79, 0.5, 0.0)));
    assert!(c.pose_free(&Pose::new(1.5, 1.21, 0.0)));
    // Driving along y = 1.5 is free; along y = 0.5 it hits the cell.
    assert!(c.arc_free(&Pose::new(0.3, 1.5, 0.0), 0.0, 2.4));
    assert!(!c.arc_free(&Pose::new(0.3, 0.5, 0.0), 0.0, 2.4));
}
