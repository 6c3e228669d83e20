//! Scratch.
#![allow(clippy::unwrap_used, missing_docs)]
use rs_curves::*;
use world::{CollisionChecker, Workspace};
fn main() {
    let ws: Workspace = serde_json::from_str(r#"{"name": "free10", "bounds": [0, 10, 0, 10], "obstacles": [], "robot": {"type": "point"}}"#).unwrap();
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    println!(
        "straight into wall: {}",
        c.arc_free(&Pose::new(0.5, 5.0, std::f64::consts::PI), 0.0, 1.0)
    );
    let rs = ReedsShepp::new(1.0).unwrap();
    let a = Pose::new(0.3, 5.0, std::f64::consts::PI);
    let b = Pose::new(0.3, 7.0, 0.0);
    let p = rs.shortest_path(&a, &b).unwrap();
    println!("{p} free {}", c.path_free(&a, &p));
    let mut minx: f64 = 10.0;
    for s in p.sample(&a, 0.01) {
        minx = minx.min(s.pose.x);
    }
    println!("min x {minx}");
}
