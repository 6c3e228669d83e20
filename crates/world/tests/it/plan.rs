//! Planning on the example map `docs/examples/lot_problem.json` (a ROS map plus a non-convex
//! polygon): RRT finds a path, and every edge of it passes the exact checker.

use tree_sampler::{Budget, Rrt, RrtConfig};
use world::{CollisionChecker, Problem};

fn lot() -> Problem {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/examples/lot_problem.json");
    Problem::load(path).unwrap()
}

#[test]
fn example_map_problem_loads_with_its_map_and_polygon() {
    let p = lot();
    let map = p.workspace.map().expect("the example names a map");
    assert_eq!(map.file(), Some("lot.yaml"));
    assert_eq!((map.grid().width(), map.grid().height()), (200, 120));
    let b = p.workspace.bounds;
    assert!((b.xmax - 20.0).abs() < 1e-9 && (b.ymax - 12.0).abs() < 1e-9, "{b:?}");
    assert_eq!(p.workspace.obstacles.len(), 2);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    assert!(checker.pose_free(&p.start) && checker.pose_free(&p.goal));
}

#[test]
fn rrt_plans_on_the_example_map() {
    let p = lot();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let cfg = RrtConfig { budget: Budget::iterations(200_000), ..RrtConfig::default() };
    let rrt = Rrt::new(cfg, &checker).unwrap();
    let outcome = rrt.plan(&p.start, &p.goal, 7).unwrap();
    let sol = outcome.solution.expect("RRT reaches the goal on the example map");
    assert!(sol.length() > 13.0, "{}", sol.length());
    for (pose, edge) in sol.poses.iter().zip(&sol.edges) {
        assert!(checker.path_free(pose, edge), "edge {edge} from {pose:?} collides");
    }
}

/// The parking lot drawn by `examples/parking_lot.rs` (40 m × 30 m at 10 cm, a 4.5 m × 1.8 m
/// car, ρ = 5 m): both problems load, their poses are free, and RRT parks the car.
#[test]
fn rrt_parks_in_the_example_parking_lot() {
    for name in ["parking_entrance_to_bay", "parking_bay_to_bay"] {
        let path = format!("{}/../../docs/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let p = Problem::load(&path).unwrap();
        let b = p.workspace.bounds;
        assert!((b.xmax - 40.0).abs() < 1e-9 && (b.ymax - 30.0).abs() < 1e-9, "{b:?}");
        let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
        assert!(checker.pose_free(&p.start), "{name}: start");
        assert!(checker.pose_free(&p.goal), "{name}: goal");
        let cfg = RrtConfig { budget: Budget::iterations(300_000), ..RrtConfig::default() };
        let outcome = Rrt::new(cfg, &checker).unwrap().plan(&p.start, &p.goal, 1).unwrap();
        let sol = outcome
            .solution
            .unwrap_or_else(|| panic!("{name}: no path in {} iterations", outcome.iterations));
        eprintln!("{name}: {:.2} m after {} iterations", sol.length(), outcome.iterations);
        for (pose, edge) in sol.poses.iter().zip(&sol.edges) {
            assert!(checker.path_free(pose, edge), "{name}: edge {edge} from {pose:?} collides");
        }
    }
}
