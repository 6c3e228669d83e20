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
    assert!(sol.length > 13.0, "{}", sol.length);
    for (pose, edge) in sol.poses.iter().zip(&sol.edges) {
        assert!(checker.path_free(pose, edge), "edge {edge} from {pose:?} collides");
    }
}
