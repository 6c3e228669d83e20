//! Fuzzes the map image decoder of `world` (`OccupancyGrid::from_image_bytes`, PGM and PNG
//! as `map_server` reads them), its header above all, then the grid built from what it
//! accepts.
//!
//! The first byte picks the YAML's mode (trinary, scale, raw) and `negate`; the rest is the
//! image file. Asserted: no panic and no allocation abort (a header that claims more than
//! `MAX_MAP_CELLS` cells is `MapTooLarge`); an accepted image gives a grid of `width ×
//! height` cells of ROS values (−1 or 0..=100) whose merged obstacle answers collision
//! queries.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::Arc;
use world::{
    CollisionChecker, GridMap, MAX_MAP_CELLS, MapYaml, Obstacle, OccupancyGrid, UnknownCells,
    Workspace, WorldError,
};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, image)) = data.split_first() else { return };
    let mode = ["trinary", "scale", "raw"][usize::from(pick % 3)];
    let yaml = format!(
        "image: fuzz.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: {}\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: {mode}\n",
        (pick >> 2) & 1
    );
    let Ok(meta) = MapYaml::parse(&yaml, Path::new("fuzz.yaml")) else {
        panic!("the fixed YAML is refused: {yaml}");
    };
    let grid = match OccupancyGrid::from_image_bytes(image, &meta, Path::new("fuzz.pgm")) {
        Ok(g) => g,
        Err(WorldError::MapTooLarge { width, height, max_cells, .. }) => {
            assert!(width == 0 || height == 0 || width * height > max_cells);
            return;
        }
        Err(e) => {
            assert!(e.to_string().contains("fuzz.pgm"), "the error does not name the file: {e}");
            return;
        }
    };
    let (w, h) = (grid.width(), grid.height());
    assert!(w > 0 && h > 0 && (w as u64) * (h as u64) <= MAX_MAP_CELLS);
    assert_eq!(grid.cells().len(), w * h);
    assert!(grid.cells().iter().all(|&v| v == -1 || (0..=100).contains(&v)));
    let unknown = if pick & 0x80 == 0 { UnknownCells::Occupied } else { UnknownCells::Free };
    let map = GridMap::from_grid(grid, unknown);
    let bounds = map.grid().extent();
    let ws = Workspace {
        name: "fuzz".into(),
        bounds,
        obstacles: vec![Obstacle::Grid(Arc::new(map))],
        robot: world::Footprint::Rectangle { length: 0.1, width: 0.05, ref_to_center: 0.02 },
    };
    if let Ok(ck) = CollisionChecker::new(&ws, 0.5) {
        let c = rs_curves::Pose::new(
            0.5 * (bounds.xmin + bounds.xmax),
            0.5 * (bounds.ymin + bounds.ymax),
            0.3,
        );
        let _ = ck.pose_free(&c);
        let _ = ck.arc_free(&c, 2.0, 0.2);
    }
});
