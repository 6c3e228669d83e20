//! `cargo xtask plan --problem docs/examples/lot_problem.json` (a ROS map plus a non-convex
//! polygon, the map path relative to the problem file) with every planner that needs no
//! trained network: the usual one-line `PlanResult`, a success, waypoints inside the map.

use crate::{ok, root, xtask};

fn plan(args: &[&str]) -> serde_json::Value {
    let mut c = xtask(1);
    c.current_dir(root().join("xtask"));
    c.arg("plan").arg("--problem").arg(root().join("docs/examples/lot_problem.json")).args(args);
    let text = ok(c);
    let line = text.lines().find(|l| l.starts_with('{')).unwrap_or_else(|| panic!("{text}"));
    serde_json::from_str(line).unwrap()
}

#[test]
fn every_planner_plans_on_the_example_map() {
    for args in [
        &["--planner", "rrt", "--iterations", "200000", "--seed", "3"][..],
        &["--planner", "rrtstar", "--time-limit", "1", "--seed", "3"][..],
        &["--planner", "c2g", "--cost", "rs", "--search", "20000"][..],
        &["--planner", "c2g", "--cost", "euclid", "--search", "20000"][..],
    ] {
        let r = plan(args);
        assert_eq!(r["problem"], "lot", "{args:?}: {r}");
        assert_eq!(r["success"], true, "{args:?}: {r}");
        for w in r["waypoints"].as_array().unwrap() {
            let (x, y) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
            assert!((0.0..=20.0).contains(&x) && (0.0..=12.0).contains(&y), "{args:?}: {w}");
        }
    }
}
