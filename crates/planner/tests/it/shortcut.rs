//! The shortcut pass over planned trajectories: never longer, still collision-free and
//! contiguous, the same start and end, its gain accounted for, and off at 0.

use planner::{HybridAStar, HybridAStarConfig, Planner, PlannerConfig, RsCost};
use world::CollisionChecker;

use super::search::{Costly, five_obstacles};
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

#[test]
fn cutting_long_arcs_lets_a_shortcut_leave_them_part_way() {
    // A search led by a cost above the RS distance (as a network's often is) reaches for
    // the finish early, and its trajectories end in long Reeds-Shepp curves. Waypoints
    // only where arcs meet miss the shortcuts that leave such a curve part way; cut into
    // 0.5 ρ parts, the chain finds them. Every trajectory stays valid, with its steps and
    // finish.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut cost = Costly::shaped(p.rho, |_, c| 1.25 * c);
    let search =
        PlannerConfig { search_expansions: 5000, search_first: true, ..Default::default() };
    let junctions = PlannerConfig { shortcut_spacing_rho: 0.0, ..search.clone() };
    let mut at_junctions = Planner::new(junctions, p.rho).unwrap();
    let mut cut = Planner::new(search, p.rho).unwrap();
    let (mut total_junctions, mut total_cut, mut shorter, mut whole) = (0.0, 0.0, 0, 0);
    for (name, s, g) in five_obstacles() {
        let (Ok(a), Ok(b)) =
            (at_junctions.plan(&checker, &mut cost, &s, &g), cut.plan(&checker, &mut cost, &s, &g))
        else {
            continue;
        };
        check_trajectory(&b, &checker, &s, &g);
        assert!(b.end().distance(&a.end()) < 1e-9, "{name}");
        assert_eq!((b.steps, b.finish.clone()), (a.steps, a.finish.clone()), "{name}");
        assert!((a.length() + a.shortcut_gain - b.length() - b.shortcut_gain).abs() < 1e-9);
        // An arc that was cut (longer than 0.5 ρ) and kept whole comes back with its own
        // bits, not as the sum of its parts.
        for arc in &b.arcs {
            let same = a.arcs.iter().find(|o| {
                o.length.abs() > 0.5 * p.rho && o.start == arc.start && o.curvature == arc.curvature
            });
            if let Some(o) = same.filter(|o| (o.length - arc.length).abs() < 1e-9) {
                assert_eq!(o, arc, "{name}");
                whole += 1;
            }
        }
        total_junctions += a.length();
        total_cut += b.length();
        if b.length() < a.length() - 1e-6 {
            shorter += 1;
        }
    }
    assert!(shorter >= 3, "{shorter} shortened");
    assert!(whole > 0);
    assert!(total_cut < total_junctions * 0.995, "{total_cut} against {total_junctions}");

    // Out of range: a clear error naming the field, in both planners.
    for bad in [0.01, -0.5, f64::NAN, 101.0] {
        let c = PlannerConfig { shortcut_spacing_rho: bad, ..PlannerConfig::default() };
        let e = Planner::new(c, p.rho).unwrap_err();
        assert!(e.to_string().contains("shortcut_spacing_rho"), "{e}");
        let c = HybridAStarConfig { shortcut_spacing_rho: bad, ..HybridAStarConfig::default() };
        let e = HybridAStar::new(c, p.rho).unwrap_err();
        assert!(e.to_string().contains("shortcut_spacing_rho"), "{e}");
    }
}
