//! Fuzzes the JSON (and RON) problem parser of `world`, then the collision checker built from
//! whatever it accepts.
//!
//! Asserted: no panic; an accepted problem validates, survives a JSON round trip unchanged,
//! and gives a checker whose pose, arc and Reeds-Shepp path queries answer without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rs_curves::ReedsShepp;
use world::{CollisionChecker, Problem};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(p) = Problem::from_json_str(text) {
        check(&p);
    }
    if let Ok(p) = Problem::from_ron_str(text) {
        check(&p);
    }
});

fn check(p: &Problem) {
    if let Err(e) = p.validate() {
        panic!("parsed problem does not validate: {e}");
    }
    let json = p.to_json_pretty();
    match Problem::from_json_str(&json) {
        Ok(q) => assert_eq!(&q, p, "JSON round trip changed the problem:\n{json}"),
        Err(e) => panic!("own JSON rejected: {e}\n{json}"),
    }
    let Ok(checker) = CollisionChecker::new(&p.workspace, p.rho) else { return };
    let _ = checker.pose_free(&p.start);
    let _ = checker.pose_free(&p.goal);
    let _ = checker.arc_free(&p.start, 1.0 / p.rho, p.rho);
    let _ = checker.arc_free(&p.goal, 0.0, -p.rho);
    if let Ok(rs) = ReedsShepp::new(p.rho)
        && let Ok(path) = rs.shortest_path(&p.start, &p.goal)
    {
        let _ = checker.path_free(&p.start, &path);
    }
}
