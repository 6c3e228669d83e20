//! The shortcut pass over planned trajectories: never longer, still collision-free and
//! contiguous, the same start and end, its gain accounted for, and off at 0.

use planner::{HybridAStar, HybridAStarConfig, Planner, PlannerConfig, RsCost};
use world::CollisionChecker;

use super::search::five_obstacles;
use super::{BOXES5, check_trajectory, problem};

#[test]
fn shortcuts_shorten_detours_and_keep_trajectories_valid() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    let off = PlannerConfig { shortcut_checks: 0, ..PlannerConfig::default() };
    let mut plain = Planner::new(off, p.rho).unwrap();
    let mut shortened = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let (mut planned, mut shorter, mut total_gain) = (0, 0, 0.0);
    for (name, s, g) in five_obstacles() {
        let (Ok(a), Ok(b)) =
            (plain.plan(&checker, &mut cost, &s, &g), shortened.plan(&checker, &mut cost, &s, &g))
        else {
            continue;
        };
        planned += 1;
        check_trajectory(&b, &checker, &s, &g);
        assert_eq!(a.shortcut_gain, 0.0, "{name}");
        assert!(b.length() <= a.length() + 1e-9, "{name}: {} > {}", b.length(), a.length());
        assert!((a.length() - b.length() - b.shortcut_gain).abs() < 1e-9, "{name}");
        assert!(b.end().distance(&a.end()) < 1e-9, "{name}");
        assert_eq!((b.steps, b.finish.clone()), (a.steps, a.finish.clone()), "{name}");
        if b.shortcut_gain > 1e-6 {
            shorter += 1;
            total_gain += b.shortcut_gain / a.length();
        }
    }
    // The RS oracle's greedy descent zig-zags past the boxes on most of these problems.
    assert!(planned >= 10, "{planned} planned");
    assert!(shorter * 2 >= planned, "{shorter} of {planned} shortened");
    assert!(total_gain / f64::from(shorter) > 0.01, "mean gain {total_gain}");

    // Hybrid A* runs the same pass, and 0 switches it off there too.
    let mut on = HybridAStar::new(HybridAStarConfig::default(), p.rho).unwrap();
    let off = HybridAStarConfig { shortcut_checks: 0, ..HybridAStarConfig::default() };
    let mut off = HybridAStar::new(off, p.rho).unwrap();
    let (a, b) = (off.plan_problem(&p).unwrap(), on.plan_problem(&p).unwrap());
    check_trajectory(&b, &checker, &p.start, &p.goal);
    assert!(b.length() <= a.length() + 1e-9 && a.shortcut_gain == 0.0);
    assert!((a.length() - b.length() - b.shortcut_gain).abs() < 1e-9);

    // Out of range: a clear error naming the field.
    let bad = PlannerConfig { shortcut_checks: 1025, ..PlannerConfig::default() };
    let e = Planner::new(bad, p.rho).unwrap_err();
    assert!(e.to_string().contains("shortcut_checks"), "{e}");
    let bad = HybridAStarConfig { shortcut_checks: 1025, ..HybridAStarConfig::default() };
    assert!(HybridAStar::new(bad, p.rho).unwrap_err().to_string().contains("shortcut_checks"));
}
