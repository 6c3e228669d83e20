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

/// `datasets/parking_map.ron`: a site read from the example ROS map
/// (`docs/examples/parking_lot_site.json`, its bays and entrance in the same file). `gen`
/// writes a dataset whose workspaces carry the map's cells inline, workspace 0 is the
/// generator's draw, and `plan` takes the car from the entrance into one of its empty bays
/// on that stored workspace.
#[test]
fn the_map_site_profile_generates_and_plans() {
    let t = crate::TempDir::new("parking-map");
    let profile = root().join("datasets/parking_map.ron");
    let mut c = xtask(1);
    c.arg("gen").arg("--profile").arg(&profile).arg("--out").arg(t.path());
    ok(c);
    let ds = dataset_io::Dataset::open(t.path().join("adaptive")).unwrap();
    let shard = ds.read_shard(0).unwrap();
    let entry = &shard.workspaces[0];
    let ws = &entry.workspace;
    // The map's blocked cells merge into 36 rectangles, stored as boxes; then parked cars.
    assert!(ws.map().is_none(), "the stored workspace names a map");
    let boxes = ws.obstacles.iter().filter(|o| matches!(o, world::Obstacle::Aabb { .. })).count();
    assert_eq!(boxes, 36, "{:?}", ws.obstacles);
    assert!(!shard.pairs.is_empty() && entry.points.len() == 128);
    let p = runs::Profile::load(profile.to_str().unwrap()).unwrap();
    let draw = p.workspaces.generate_site(p.seed_for(runs::Stream::Workspace, 0, 0)).unwrap();
    assert_eq!(&draw.workspace, ws, "workspace 0 is not the generator's first draw");
    let site = p.workspaces.site.as_ref().unwrap();
    let bay = site.bays()[*draw.empty_bays.first().expect("an empty bay")];
    let problem = world::Problem {
        name: "map_site".into(),
        workspace: ws.clone(),
        start: site.entrance().unwrap(),
        goal: bay.pose(&p.workspaces.robot, false),
        rho: p.rho,
    };
    let path = t.path().join("map_site.json");
    std::fs::write(&path, problem.to_json_pretty()).unwrap();
    for args in [
        &["--planner", "rrt", "--iterations", "300000", "--seed", "1"][..],
        &["--planner", "c2g", "--cost", "rs", "--search", "20000"][..],
    ] {
        let mut c = xtask(1);
        c.arg("plan").arg("--problem").arg(&path).args(args);
        let text = ok(c);
        let line = text.lines().find(|l| l.starts_with('{')).unwrap_or_else(|| panic!("{text}"));
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(r["problem"], "map_site", "{args:?}: {r}");
        assert_eq!(r["success"], true, "{args:?}: {r}");
    }
}
