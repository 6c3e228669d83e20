//! The best-first search fallback (`PlannerConfig::search_expansions`): where the greedy
//! descent stalls on the five-obstacle map it finds collision-free paths, it is off by
//! default and then changes nothing, its failures are typed, and it is deterministic.

use planner::{
    CostToGo, EuclideanCost, Finish, PlanError, Planner, PlannerConfig, RsCost, Trajectory,
};
use rs_curves::{Pose, ReedsShepp};
use world::CollisionChecker;

use super::{BOXES5, check_trajectory, counting, problem, workspace};

/// The 16 five-obstacle problems of the quick profile's evaluation, on boxes5.
const FIVE_OBSTACLES: &str = include_str!("../data/five_obstacles.json");

pub(crate) fn five_obstacles() -> Vec<(String, Pose, Pose)> {
    let v: serde_json::Value = serde_json::from_str(FIVE_OBSTACLES).unwrap();
    let pose = |a: &serde_json::Value| {
        let a: [f64; 3] = serde_json::from_value(a.clone()).unwrap();
        Pose::new(a[0], a[1], a[2])
    };
    v["problems"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["name"].as_str().unwrap().to_string(), pose(&p["start"]), pose(&p["goal"])))
        .collect()
}

/// The search run first, its trajectories as planned (no shortcut pass), so that tests
/// compare the search's own lengths.
fn unshortened_search(expansions: usize) -> PlannerConfig {
    PlannerConfig { search_first: true, shortcut_checks: 0, ..with_search(expansions) }
}

fn five(name: &str) -> (Pose, Pose) {
    let (_, s, g) = five_obstacles().into_iter().find(|(n, _, _)| n == name).unwrap();
    (s, g)
}

fn with_search(expansions: usize) -> PlannerConfig {
    PlannerConfig { search_expansions: expansions, ..PlannerConfig::default() }
}

/// Checks the footprint every `step` metres along every arc with `pose_free`, independently
/// of the exact arc checks the planner made; returns the number of poses checked.
pub(crate) fn dense_check(checker: &CollisionChecker, t: &Trajectory, step: f64) -> usize {
    let mut n = 0;
    for a in &t.arcs {
        let k = ((a.length.abs() / step).ceil() as usize).max(1);
        for i in 0..=k {
            let s = a.length * i as f64 / k as f64;
            let q = rs_curves::advance(&a.start, a.curvature, s);
            assert!(checker.pose_free(&q), "pose {q:?} on arc {a:?} collides");
            n += 1;
        }
    }
    for s in &t.samples {
        assert!(checker.pose_free(&s.pose), "sample {s:?} collides");
    }
    n
}

/// Fingerprint of a trajectory's geometry: FNV-1a over every arc's bits and the sample count.
fn digest(t: &Trajectory) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for a in &t.arcs {
        for v in [a.start.x, a.start.y, a.start.theta, a.curvature, a.length] {
            eat(v);
        }
    }
    eat(t.samples.len() as f64);
    h
}

fn strip_time(mut t: Trajectory) -> Trajectory {
    t.planning_time_s = 0.0;
    t
}

#[test]
fn search_gets_past_the_walls_where_greedy_stalls() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let rs = ReedsShepp::new(p.rho).unwrap();
    for name in ["five-004", "five-007", "five-008"] {
        let (s, g) = five(name);
        let mut greedy = Planner::new(PlannerConfig::default(), p.rho).unwrap();
        let e = greedy.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &s, &g).unwrap_err();
        assert!(matches!(e, PlanError::Stalled { .. }), "{name}: greedy gave {e}");

        let mut planner = Planner::new(with_search(5000), p.rho).unwrap();
        let t = planner.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &s, &g).unwrap();
        check_trajectory(&t, &checker, &s, &g);
        assert!(matches!(t.finish, Finish::ReedsShepp { .. }), "{name}: {:?}", t.finish);
        assert!(t.end().distance(&g) < 1e-6);
        assert!(rs_curves::normalize_angle(t.end().theta - g.theta).abs() < 1e-6);
        assert!(dense_check(&checker, &t, 0.01) > 100);
        assert!(t.search_expansions > 0 && t.search_expansions <= 5000);
        assert!(t.length() >= rs.distance(&s, &g).unwrap() - 1e-9);
        // The evaluations of the failed greedy descent (at least 100 stalled steps) count.
        assert!(t.cost_evaluations > 100, "{} evaluations", t.cost_evaluations);
        assert!(t.planning_time_s > 0.0);
        // The record says how it was made and round-trips.
        let back: Trajectory = serde_json::from_str(&t.to_json().unwrap()).unwrap();
        assert_eq!(back, t);
    }
}

#[test]
fn five_obstacle_suite_with_the_oracle() {
    // The oracle's greedy descent stalls on 4 of the 16 problems; the search solves all 16.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let problems = five_obstacles();
    assert_eq!(problems.len(), 16);
    let mut greedy = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let mut search = Planner::new(with_search(2000), p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    let (mut greedy_ok, mut search_ok, mut searched) = (0, 0, 0);
    for (name, s, g) in &problems {
        let a = greedy.plan(&checker, &mut cost, s, g);
        let b = search.plan(&checker, &mut cost, s, g).unwrap();
        check_trajectory(&b, &checker, s, g);
        dense_check(&checker, &b, 0.02);
        assert!(b.reaches_goal_exactly(), "{name}");
        search_ok += 1;
        match a {
            Ok(a) => {
                greedy_ok += 1;
                assert_eq!(strip_time(a), strip_time(b), "{name}: greedy succeeded, search ran");
            }
            Err(e) => {
                assert_eq!(e.kind(), "stalled", "{name}");
                assert!(b.search_expansions > 0, "{name}");
                searched += 1;
                eprintln!(
                    "{name}: greedy {}, search {:.3} m in {} expansions, {} gear switches",
                    e.kind(),
                    b.length(),
                    b.search_expansions,
                    b.gear_switches()
                );
            }
        }
    }
    assert_eq!((greedy_ok, search_ok, searched), (12, 16, 4));
}

#[test]
fn search_first_solves_the_suite_with_shorter_paths_than_greedy() {
    // Run first, the search never follows the greedy descent along a wall: every problem is
    // solved, and where greedy succeeds too the search's paths are no longer in total.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut greedy = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let first = PlannerConfig { search_first: true, ..with_search(2000) };
    let mut search = Planner::new(first, p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    let (mut greedy_len, mut search_len, mut both) = (0.0, 0.0, 0);
    for (name, s, g) in &five_obstacles() {
        let b = search.plan(&checker, &mut cost, s, g).unwrap();
        check_trajectory(&b, &checker, s, g);
        dense_check(&checker, &b, 0.02);
        assert!(b.reaches_goal_exactly(), "{name}");
        let rs = ReedsShepp::new(p.rho).unwrap().distance(s, g).unwrap();
        assert!(b.length() >= rs - 1e-9, "{name}: {} below the RS bound {rs}", b.length());
        if let Ok(a) = greedy.plan(&checker, &mut cost, s, g) {
            greedy_len += a.length();
            search_len += b.length();
            both += 1;
        }
    }
    assert_eq!(both, 12);
    eprintln!("12 problems both solve: greedy {greedy_len:.2} m, search first {search_len:.2} m");
    assert!(search_len <= greedy_len + 1e-9, "search {search_len} vs greedy {greedy_len}");

    // Exhausted when run first, the failure names no greedy descent.
    let tiny = PlannerConfig { search_first: true, ..with_search(1) };
    let (s, g) = five("five-005");
    let e = Planner::new(tiny, p.rho).unwrap().plan(&checker, &mut cost, &s, &g).unwrap_err();
    assert!(matches!(e, PlanError::SearchExhausted { greedy: None, .. }), "{e}");
    assert!(!e.to_string().contains("greedy"), "{e}");
}

#[test]
fn search_off_by_default_keeps_the_greedy_trajectories() {
    assert_eq!(PlannerConfig::default().search_expansions, 0);
    assert_eq!(PlannerConfig::default().search_weight, 1.5);
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    // Digest, length bits, steps and cost evaluations of the greedy planner before the
    // search existed (default config, RS oracle).
    let golden: [(&str, u64, u64, usize, u64); 4] = [
        ("boxes5", 0xc0f4_cad6_3431_e12f, 0x403b_e063_2690_4ee6, 80, 2276),
        ("five-000", 0x9b55_0c06_2f06_b6b6, 0x4046_771d_7357_1912, 126, 3470),
        ("five-009", 0xc05d_4497_204c_1dd5, 0x4029_efa9_5903_f0a5, 41, 1199),
        ("five-015", 0x4411_f51d_d2b7_0a63, 0x4027_d0ad_3830_5804, 22, 632),
    ];
    // The drive itself, so without the shortcut pass that follows it.
    let unshortened = PlannerConfig { shortcut_checks: 0, ..PlannerConfig::default() };
    let mut planner = Planner::new(unshortened.clone(), p.rho).unwrap();
    let searching = PlannerConfig { shortcut_checks: 0, ..with_search(5000) };
    let mut searching = Planner::new(searching, p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    for (name, d, len, steps, evals) in golden {
        let (s, g) = if name == "boxes5" { (p.start, p.goal) } else { five(name) };
        let t = planner.plan(&checker, &mut cost, &s, &g).unwrap();
        assert_eq!(
            (digest(&t), t.length().to_bits(), t.steps, t.cost_evaluations),
            (d, len, steps, evals),
            "{name}: the default planner drives differently"
        );
        assert_eq!(t.search_expansions, 0);
        // Switching the search on changes nothing where the greedy descent succeeds.
        let u = searching.plan(&checker, &mut cost, &s, &g).unwrap();
        assert_eq!(strip_time(u), strip_time(t), "{name}");
    }
    // Without expansion too (the `-noexp` variant of the evaluation).
    let noexp = PlannerConfig { expand_every: 0, ..unshortened };
    let t = Planner::new(noexp, p.rho).unwrap().plan(&checker, &mut cost, &p.start, &p.goal);
    let t = t.unwrap();
    assert_eq!((digest(&t), t.steps), (0xf02c_4387_76af_f0ce, 85));
    // Where the greedy descent stalls, the default still reports the stall.
    let (s, g) = five("five-004");
    let e = planner.plan(&checker, &mut cost, &s, &g).unwrap_err();
    assert!(matches!(e, PlanError::Stalled { step: 191, .. }), "{e}");
    // JSON written before the field existed reads as a greedy trajectory.
    let t = planner.plan(&checker, &mut cost, &p.start, &p.goal).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&t.to_json().unwrap()).unwrap();
    assert!(v.as_object_mut().unwrap().remove("search_expansions").is_some());
    let old: Trajectory = serde_json::from_value(v).unwrap();
    assert_eq!(old, t);
}

#[test]
fn an_exhausted_search_is_a_typed_failure() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let (s, g) = five("five-005");
    // five-005 needs about 900 expansions; 10 are not enough.
    let mut planner = Planner::new(with_search(10), p.rho).unwrap();
    let e = planner.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &s, &g).unwrap_err();
    let PlanError::SearchExhausted { expansions, budget, greedy: Some(greedy) } = &e else {
        panic!("expected SearchExhausted, got {e}")
    };
    assert_eq!((*expansions, *budget), (10, 10));
    assert!(matches!(**greedy, PlanError::Stalled { .. }), "{greedy}");
    assert_eq!(e.kind(), "search_exhausted");
    assert_eq!(e.steps(), greedy.steps());
    let text = e.to_string();
    assert!(text.contains("10 expansions") && text.contains("stalled"), "{text}");
    let r = planner::plan_result(&p, "c2g-oracle+search", &Err(e), 0.1);
    assert!(!r.success && r.failure.as_deref() == Some(text.as_str()));

    // A wall across the whole workspace: the goal cannot be reached, and the search stops
    // when every lattice cell on the start's side has been popped, within its budget.
    let ws = workspace(
        r#"{"name": "split", "bounds": [0, 4, 0, 4], "robot": {"type": "point"},
            "obstacles": [{"type": "box", "min": [1.9, 0], "max": [2.1, 4]}]}"#,
    );
    let checker = CollisionChecker::new(&ws, 1.0).unwrap();
    let (s, g) = (Pose::new(1.0, 2.0, 0.0), Pose::new(3.0, 2.0, 0.0));
    let mut planner = Planner::new(with_search(100_000), 1.0).unwrap();
    let e = planner.plan(&checker, &mut RsCost::new(1.0).unwrap(), &s, &g).unwrap_err();
    match &e {
        PlanError::SearchExhausted { expansions, budget: 100_000, .. } => {
            assert!((100..100_000).contains(expansions), "{expansions} expansions")
        }
        other => panic!("expected SearchExhausted, got {other}"),
    }
    assert!(e.to_string().contains("every reachable lattice cell tried"), "{e}");

    // A car boxed in so tightly that no control is feasible: one node popped, no children.
    let pocket = workspace(
        r#"{"name": "pocket", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
            "obstacles": [{"type": "box", "min": [0, 0], "max": [10, 4.9]},
                          {"type": "box", "min": [0, 5.1], "max": [10, 10]},
                          {"type": "box", "min": [0, 4.8], "max": [4.85, 5.2]},
                          {"type": "box", "min": [5.15, 4.8], "max": [10, 5.2]}]}"#,
    );
    let checker = CollisionChecker::new(&pocket, 1.0).unwrap();
    let e = Planner::new(with_search(50), 1.0)
        .unwrap()
        .plan(
            &checker,
            &mut EuclideanCost::new(),
            &Pose::new(5.0, 5.0, 0.0),
            &Pose::new(5.0, 5.0, 1.0),
        )
        .unwrap_err();
    match &e {
        PlanError::SearchExhausted { expansions: 1, budget: 50, greedy: Some(greedy) } => {
            assert!(matches!(**greedy, PlanError::NoFeasibleControl { step: 0, .. }), "{greedy}")
        }
        other => panic!("expected SearchExhausted, got {other}"),
    }
    // Input errors are not the search's business.
    let mut planner = Planner::new(with_search(50), 1.0).unwrap();
    let e = planner
        .plan(&checker, &mut EuclideanCost::new(), &Pose::new(1.0, 1.0, 0.0), &g)
        .unwrap_err();
    assert_eq!(e.kind(), "in_collision");
}

#[test]
fn search_is_deterministic() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let (s, g) = five("five-008");
    let mut reused = Planner::new(with_search(5000), p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    let first = strip_time(reused.plan(&checker, &mut cost, &s, &g).unwrap());
    assert!(first.search_expansions > 0);
    // Another search in between, so that the reused buffers hold other state.
    let (s2, g2) = five("five-004");
    assert!(reused.plan(&checker, &mut cost, &s2, &g2).unwrap().search_expansions > 0);
    let before = counting::allocations();
    let again = strip_time(reused.plan(&checker, &mut cost, &s, &g).unwrap());
    // With its buffers grown by the same search before, a search allocates only the
    // trajectory's vectors and the shortcut pass's, not once per expansion.
    let allocations = counting::allocations() - before;
    assert!(
        allocations <= 20,
        "{allocations} allocations in {} expansions",
        again.search_expansions
    );
    let fresh = strip_time(
        Planner::new(with_search(5000), p.rho).unwrap().plan(&checker, &mut cost, &s, &g).unwrap(),
    );
    assert_eq!(first, again, "a reused planner searched differently");
    assert_eq!(first, fresh, "a fresh planner searched differently");
}

#[test]
fn search_config_checks_name_the_field() {
    let bad: Vec<(PlannerConfig, &str)> = vec![
        (PlannerConfig { search_weight: 0.5, ..Default::default() }, "search_weight"),
        (PlannerConfig { search_weight: f64::NAN, ..Default::default() }, "search_weight"),
        (PlannerConfig { search_weight: f64::INFINITY, ..Default::default() }, "search_weight"),
        (PlannerConfig { search_expansions: 1_000_001, ..Default::default() }, "search_expansions"),
        (PlannerConfig { search_lazy_batch: 0, ..Default::default() }, "search_lazy_batch"),
        (PlannerConfig { search_lazy_batch: 257, ..Default::default() }, "search_lazy_batch"),
        (PlannerConfig { search_refine: 1_000_001, ..Default::default() }, "search_refine"),
        (PlannerConfig { search_refine_trust: -0.1, ..Default::default() }, "search_refine_trust"),
        (PlannerConfig { search_refine_trust: 1.5, ..Default::default() }, "search_refine_trust"),
        (
            PlannerConfig { search_refine_trust: f64::NAN, ..Default::default() },
            "search_refine_trust",
        ),
    ];
    for (config, field) in bad {
        match Planner::new(config, 1.0) {
            Err(PlanError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidConfig, got {other:?}"),
        }
    }
    let edge = PlannerConfig {
        search_expansions: 1_000_000,
        search_weight: 1.0,
        search_lazy_batch: 256,
        search_refine_trust: 1.0,
        ..Default::default()
    };
    assert!(Planner::new(edge, 1.0).is_ok());
    // serde: both default when omitted, unknown fields are still refused.
    let c: PlannerConfig = serde_json::from_str(r#"{"search_expansions": 300}"#).unwrap();
    assert_eq!(c, PlannerConfig { search_expansions: 300, ..Default::default() });
    let c: PlannerConfig = serde_json::from_str(r#"{"search_weight": 2.0}"#).unwrap();
    assert_eq!((c.search_expansions, c.search_weight), (0, 2.0));
    assert!(serde_json::from_str::<PlannerConfig>(r#"{"search_expansion": 3}"#).is_err());
}

/// A point car at (5, 5) facing a wall 0.45 m ahead, with another 0.45 m behind it: every
/// 1ρ arc of the coarse lattice hits one of them, the fine lattice's 0.25ρ and 0.5ρ arcs
/// turn it out of the pocket.
fn pocket() -> (CollisionChecker, Pose, Pose) {
    let ws = workspace(
        r#"{"name": "pocket", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
            "obstacles": [{"type": "box", "min": [5.45, 3.0], "max": [6.5, 7.0]},
                          {"type": "box", "min": [3.5, 3.0], "max": [4.55, 7.0]}]}"#,
    );
    let checker = CollisionChecker::new(&ws, 1.0).unwrap();
    (checker, Pose::new(5.0, 5.0, 0.0), Pose::new(5.0, 9.0, std::f64::consts::FRAC_PI_2))
}

#[test]
fn coarse_to_fine_falls_back_to_the_fine_lattice_where_coarse_arcs_cannot_leave() {
    let (checker, s, g) = pocket();
    let mut cost = RsCost::new(1.0).unwrap();
    let chain = PlannerConfig::coarse_to_fine(2000);
    assert_eq!(chain.chain().count(), 2);
    let fine = (**chain.fallback.as_ref().unwrap()).clone();
    let coarse = PlannerConfig { fallback: None, ..chain.clone() };
    assert_eq!(Planner::new(coarse.clone(), 1.0).unwrap().controls().len(), 10);

    // The coarse search alone: nothing leaves the start's cell.
    let e = Planner::new(coarse, 1.0).unwrap().plan(&checker, &mut cost, &s, &g).unwrap_err();
    assert!(matches!(e, PlanError::SearchExhausted { expansions: 1, greedy: None, .. }), "{e}");

    // The chain plans what the fine search plans, after one fallback that costed only the
    // start.
    let f = Planner::new(fine, 1.0).unwrap().plan(&checker, &mut cost, &s, &g).unwrap();
    let t = Planner::new(chain, 1.0).unwrap().plan(&checker, &mut cost, &s, &g).unwrap();
    check_trajectory(&t, &checker, &s, &g);
    dense_check(&checker, &t, 0.02);
    assert!(t.reaches_goal_exactly());
    assert_eq!((t.fallbacks, f.fallbacks), (1, 0));
    assert_eq!(t.cost_evaluations, f.cost_evaluations + 1);
    assert_eq!((digest(&t), t.search_expansions), (digest(&f), f.search_expansions));
    assert!(t.planning_time_s > 0.0);
}

#[test]
fn coarse_to_fine_runs_no_fallback_where_the_coarse_search_succeeds() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    let chain = PlannerConfig::coarse_to_fine(5000);
    let coarse = PlannerConfig { fallback: None, ..chain.clone() };
    let mut chained = Planner::new(chain, p.rho).unwrap();
    let mut alone = Planner::new(coarse, p.rho).unwrap();
    for (name, s, g) in
        std::iter::once(("boxes5".to_string(), p.start, p.goal)).chain(five_obstacles()).take(6)
    {
        let t = chained.plan(&checker, &mut cost, &s, &g).unwrap();
        let u = alone.plan(&checker, &mut cost, &s, &g).unwrap();
        check_trajectory(&t, &checker, &s, &g);
        assert_eq!(t.fallbacks, 0, "{name}");
        assert_eq!(strip_time(t), strip_time(u), "{name}");
    }
}

/// A cost-to-go that claims a turning radius and counts how often the planner asks for it:
/// once per attempt of a fallback chain.
struct AskedRho<C> {
    inner: C,
    claim: f64,
    asked: std::cell::Cell<usize>,
}

impl<C: CostToGo> CostToGo for AskedRho<C> {
    fn name(&self) -> &str {
        "asked-rho"
    }
    fn rho(&self) -> Option<f64> {
        self.asked.set(self.asked.get() + 1);
        Some(self.claim)
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.inner.set_goal(goal);
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        self.inner.costs(configs, out);
    }
}

#[test]
fn a_planning_failure_passes_to_the_fallback_and_a_refused_input_does_not() {
    let (checker, s, g) = pocket();
    let mut planner = Planner::new(PlannerConfig::coarse_to_fine(2000), 1.0).unwrap();
    let asked = |claim: f64| AskedRho {
        inner: RsCost::new(1.0).unwrap(),
        claim,
        asked: std::cell::Cell::new(0),
    };
    // The coarse search fails in the pocket, so the fine one plans: two attempts.
    let mut right = asked(1.0);
    let t = planner.plan(&checker, &mut right, &s, &g).unwrap();
    assert_eq!((t.fallbacks, right.asked.get()), (1, 2));
    // A cost-to-go for another ρ is refused by the first attempt, and not retried.
    let mut wrong = asked(2.0);
    let e = planner.plan(&checker, &mut wrong, &s, &g).unwrap_err();
    assert!(matches!(e, PlanError::RhoMismatch { .. }), "{e}");
    assert_eq!(wrong.asked.get(), 1);
}

#[test]
fn fallback_chains_are_checked_to_their_end_and_read_from_ron_and_json() {
    let bad_weight = PlannerConfig { search_weight: 0.5, ..PlannerConfig::default() };
    let nested = |inner: PlannerConfig| PlannerConfig {
        fallback: Some(Box::new(inner)),
        ..PlannerConfig::default()
    };
    let e = Planner::new(nested(nested(bad_weight)), 1.0).unwrap_err();
    match &e {
        PlanError::InvalidFallback { depth: 2, source } => assert!(
            matches!(**source, PlanError::InvalidConfig { field: "search_weight", .. }),
            "{source}"
        ),
        other => panic!("expected InvalidFallback at depth 2, got {other:?}"),
    }
    assert!(e.to_string().starts_with("fallback 2 of the planner config: "), "{e}");
    assert_eq!(e.kind(), "invalid_config");

    // Four fallbacks are allowed, five are not.
    assert_eq!(planner::MAX_FALLBACKS, 4);
    let mut c = PlannerConfig::default();
    for _ in 0..planner::MAX_FALLBACKS {
        c = nested(c);
    }
    assert!(Planner::new(c.clone(), 1.0).is_ok());
    let e = Planner::new(nested(c), 1.0).unwrap_err();
    assert!(matches!(e, PlanError::InvalidConfig { field: "fallback", .. }), "{e}");

    // The chain round-trips through RON; a JSON fallback leaves out what it keeps.
    let chain = PlannerConfig::coarse_to_fine(3000);
    let text = ron::to_string(&chain).unwrap();
    assert_eq!(ron::from_str::<PlannerConfig>(&text).unwrap(), chain);
    let c: PlannerConfig =
        serde_json::from_str(r#"{"fallback": {"search_expansions": 10, "search_first": true}}"#)
            .unwrap();
    assert_eq!(
        c.fallback.as_deref(),
        Some(&PlannerConfig { search_first: true, ..with_search(10) })
    );
    assert!(serde_json::from_str::<PlannerConfig>(r#"{"fallback": {"nope": 1}}"#).is_err());
}

/// What `Costly` makes of a pose and its RS distance.
type Shape = Box<dyn Fn(&Pose, f64) -> f64>;

/// An RS-based cost as if it were expensive (`is_cheap` left at false), so that the search
/// defers it under `search_lazy`: `shape(pose, RS distance)`. Counts the poses it is asked
/// for and its calls.
pub(crate) struct Costly {
    rs: RsCost,
    shape: Shape,
    poses: u64,
    calls: u64,
}

impl Costly {
    /// The RS distance itself.
    fn rs(rho: f64) -> Costly {
        Costly::shaped(rho, |_, c| c)
    }

    pub(crate) fn shaped(rho: f64, shape: impl Fn(&Pose, f64) -> f64 + 'static) -> Costly {
        Costly { rs: RsCost::new(rho).unwrap(), shape: Box::new(shape), poses: 0, calls: 0 }
    }
}

impl CostToGo for Costly {
    fn name(&self) -> &str {
        "costly"
    }
    fn rho(&self) -> Option<f64> {
        self.rs.rho()
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.rs.set_goal(goal);
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        self.poses += configs.len().min(out.len()) as u64;
        self.calls += 1;
        self.rs.costs(configs, out);
        for (q, c) in configs.iter().zip(out.iter_mut()) {
            *c = (self.shape)(q, *c);
        }
    }
}

#[test]
fn the_lazy_search_expands_what_the_eager_one_does_and_costs_fewer_poses() {
    // With a cost equal to its RS key, deferring changes no priority: a deferred node goes
    // back in under the key it came out with and comes straight out again. So the lazy
    // search pops and expands what the eager one does, and ends with the same trajectory,
    // but costs only the nodes it pops.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    assert!(RsCost::new(p.rho).unwrap().is_cheap() && EuclideanCost::new().is_cheap());
    assert!(!Costly::rs(p.rho).is_cheap());
    // One node costed at a time, so that the nodes are popped in the eager order: a batch
    // pops the nodes next in line before the first is expanded.
    let config = |lazy, batch| PlannerConfig {
        search_first: true,
        search_lazy: lazy,
        search_lazy_batch: batch,
        ..with_search(5000)
    };
    let mut eager = Planner::new(config(false, 1), p.rho).unwrap();
    let mut lazy = Planner::new(config(true, 1), p.rho).unwrap();
    let mut batched = Planner::new(config(true, 8), p.rho).unwrap();
    let (mut eager_poses, mut lazy_poses, mut calls) = (0, 0, [0u64; 2]);
    for (name, s, g) in five_obstacles() {
        let mut cost = Costly::rs(p.rho);
        let a = eager.plan(&checker, &mut cost, &s, &g).unwrap();
        eager_poses += std::mem::take(&mut cost.poses);
        let b = lazy.plan(&checker, &mut cost, &s, &g).unwrap();
        lazy_poses += cost.poses;
        check_trajectory(&b, &checker, &s, &g);
        assert_eq!(digest(&a), digest(&b), "{name}");
        assert_eq!(a.search_expansions, b.search_expansions, "{name}");
        assert_eq!(a.length().to_bits(), b.length().to_bits(), "{name}");
        assert_eq!(b.cost_evaluations, cost.poses, "{name}");
        assert!(b.cost_evaluations <= a.cost_evaluations, "{name}");
        // The RS cost itself is cheap: the default lazy search costs it eagerly, as before.
        let c = lazy.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &s, &g).unwrap();
        assert_eq!(c.cost_evaluations, a.cost_evaluations, "{name}");
        // Batches of up to 8 deferred nodes: the same trajectory, in fewer calls. A free
        // finish tried in a batch, ahead of its node's turn, waits for that turn.
        let (mut one, mut eight) = (Costly::rs(p.rho), Costly::rs(p.rho));
        lazy.plan(&checker, &mut one, &s, &g).unwrap();
        let d = batched.plan(&checker, &mut eight, &s, &g).unwrap();
        check_trajectory(&d, &checker, &s, &g);
        assert_eq!(digest(&a), digest(&d), "{name}");
        calls[0] += one.calls;
        calls[1] += eight.calls;
    }
    assert!(lazy_poses * 5 < eager_poses, "lazy {lazy_poses} poses, eager {eager_poses}");
    assert!(calls[1] * 2 < calls[0], "calls: one at a time {}, batched {}", calls[0], calls[1]);
}

#[test]
fn the_lazy_search_solves_what_the_eager_one_does_with_a_cost_above_its_key() {
    // A cost unlike its key changes priorities when it arrives, and an infinite one drops a
    // node the lazy search had already entered in its cell's table: the cell must go back
    // to what held it, or a later, finite way into it would be refused.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let config = |lazy, batch| PlannerConfig {
        search_first: true,
        search_lazy: lazy,
        search_lazy_batch: batch,
        ..with_search(3000)
    };
    let mut eager = Planner::new(config(false, 1), p.rho).unwrap();
    let mut lazy = [
        Planner::new(config(true, 1), p.rho).unwrap(),
        Planner::new(config(true, 8), p.rho).unwrap(),
    ];
    let (mut solved, mut evaluations, mut blocked) = ([0; 3], [0; 3], 0);
    for (name, s, g) in five_obstacles() {
        for (centre, radius) in [([5.0, 5.0], 1.5), ([3.0, 6.0], 1.0), ([7.0, 3.5], 1.2)] {
            let away = |q: &Pose| (q.x - centre[0]).hypot(q.y - centre[1]) > radius + 0.5;
            if !(away(&s) && away(&g)) {
                continue;
            }
            // RS stretched by a quarter, infinite inside the disc and on thin stripes (far
            // finer than the search's cells, so that a cell's children fall on both sides).
            let cost = || {
                Costly::shaped(p.rho, move |q, c| {
                    let inside = (q.x - centre[0]).hypot(q.y - centre[1]) < radius;
                    let stripe = (7.3 * q.x + 3.1 * q.y).rem_euclid(1.0) < 0.3;
                    if inside || stripe { f64::INFINITY } else { 1.25 * c }
                })
            };
            let results = [
                eager.plan(&checker, &mut cost(), &s, &g),
                lazy[0].plan(&checker, &mut cost(), &s, &g),
                lazy[1].plan(&checker, &mut cost(), &s, &g),
            ];
            for (k, r) in results.iter().enumerate() {
                if let Ok(t) = r {
                    check_trajectory(t, &checker, &s, &g);
                    solved[k] += 1;
                    evaluations[k] += t.cost_evaluations;
                }
            }
            blocked += 1;
            assert!(
                results[0].is_err() || (results[1].is_ok() && results[2].is_ok()),
                "{name}, disc at {centre:?}: the eager search solved it, a lazy one did not"
            );
        }
    }
    assert!(blocked > 20 && solved[0] > 20, "{blocked} cases, {solved:?} solved");
    assert!(evaluations[1] * 2 < evaluations[0], "{evaluations:?}");
}

#[test]
fn a_refined_search_is_never_longer_and_shortens_some_paths() {
    // After its first solution the search pops `search_refine` more nodes, keeping the
    // shortest trajectory: never longer than the first (shortcuts off, so that the search's
    // own lengths are compared), shorter on some of boxes5's problems, for a cheap cost and
    // for a deferred one, with the popped nodes counted against the budget as before (a lazy
    // search's batch of deferred nodes may take the count a few nodes past).
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let config = |refine| PlannerConfig { search_refine: refine, ..unshortened_search(5000) };
    let mut first = Planner::new(config(0), p.rho).unwrap();
    let mut refined = Planner::new(config(64), p.rho).unwrap();
    let (mut shorter, mut total) = ([0; 2], [[0.0; 2]; 2]);
    for (name, s, g) in five_obstacles() {
        for (k, cost) in
            [&mut RsCost::new(p.rho).unwrap() as &mut dyn CostToGo, &mut Costly::rs(p.rho)]
                .into_iter()
                .enumerate()
        {
            let a = first.plan(&checker, &mut *cost, &s, &g).unwrap();
            let b = refined.plan(&checker, &mut *cost, &s, &g).unwrap();
            check_trajectory(&b, &checker, &s, &g);
            assert!(b.length() <= a.length() + 1e-9, "{name}: {} > {}", b.length(), a.length());
            // A lazy search finishes the batch of deferred nodes it is popping.
            let most = a.search_expansions + 64 + PlannerConfig::default().search_lazy_batch - 1;
            assert!(b.search_expansions <= most, "{name}: {}", b.search_expansions);
            if b.length() < a.length() - 1e-6 {
                shorter[k] += 1;
            }
            total[k][0] += a.length();
            total[k][1] += b.length();
            // Refining is as deterministic as the rest.
            let c = refined.plan(&checker, &mut *cost, &s, &g).unwrap();
            assert_eq!(digest(&b), digest(&c), "{name}");
        }
    }
    assert!(shorter.iter().all(|&n| n >= 4), "shorter: {shorter:?}, lengths {total:?}");
}

#[test]
fn refining_that_trusts_the_cost_pops_fewer_nodes_and_leaves_a_lower_bound_alone() {
    // Trust adds that share of the cost-to-go's excess over the RS distance to the bound
    // refining passes nodes over by. A cost with no excess (RS itself, or 0.8 RS, floored
    // at RS by the bound) refines the same at any trust: same path, same pops. A cost above
    // RS (RS stretched by a quarter, as a network is behind obstacles) gets nodes passed
    // over unexpanded that trust 0 expands, so its open list runs dry within the 64
    // refining pops sooner, the more it trusts: fewer pops in all, in the lazy search and
    // in the eager one. The first solution still bounds every refined length.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let config = |refine, trust, lazy| PlannerConfig {
        search_refine: refine,
        search_refine_trust: trust,
        search_lazy: lazy,
        ..unshortened_search(5000)
    };
    let stretched = || Costly::shaped(p.rho, |_, c| 1.25 * c);
    let below = || Costly::shaped(p.rho, |_, c| 0.8 * c);
    for lazy in [true, false] {
        let mut first = Planner::new(config(0, 0.0, lazy), p.rho).unwrap();
        let mut planners =
            [0.0, 0.5, 1.0].map(|t| Planner::new(config(64, t, lazy), p.rho).unwrap());
        let (mut pops, mut lengths) = ([0; 3], [0.0; 3]);
        for (name, s, g) in five_obstacles() {
            for cost in [&Costly::rs as &dyn Fn(f64) -> Costly, &|_| below()] {
                let runs: Vec<(u64, usize)> = planners
                    .iter_mut()
                    .map(|planner| {
                        let t = planner.plan(&checker, &mut cost(p.rho), &s, &g).unwrap();
                        (digest(&t), t.search_expansions)
                    })
                    .collect();
                assert!(runs.iter().all(|r| *r == runs[0]), "{name}, lazy {lazy}: {runs:?}");
            }
            let a = first.plan(&checker, &mut stretched(), &s, &g).unwrap();
            for (k, planner) in planners.iter_mut().enumerate() {
                let b = planner.plan(&checker, &mut stretched(), &s, &g).unwrap();
                check_trajectory(&b, &checker, &s, &g);
                assert!(b.length() <= a.length() + 1e-9, "{name}: {} > {}", b.length(), a.length());
                pops[k] += b.search_expansions;
                lengths[k] += b.length();
            }
        }
        assert!(pops[2] < pops[1] && pops[1] < pops[0], "lazy {lazy}: pops {pops:?}, {lengths:?}");
    }
}

#[test]
fn a_search_that_runs_out_returns_a_finish_its_batch_found() {
    // A search's pops do not depend on its budget. So a budget as large as the pops an
    // unbounded search makes (E) plans too, and where a lazy batch found the free finish
    // before its node's turn (at pop k < E), every budget from k on plans: the waiting
    // finish is returned when the budget runs out, not lost (before, only budgets of
    // about E planned).
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let config = |budget| PlannerConfig { search_lazy_batch: 8, ..unshortened_search(budget) };
    let mut planners: Vec<Planner> =
        (1..=80).map(|b| Planner::new(config(b), p.rho).unwrap()).collect();
    let mut unbounded = Planner::new(config(5000), p.rho).unwrap();
    let (mut checked, mut early) = (0, 0);
    for (name, s, g) in five_obstacles() {
        let all = unbounded.plan(&checker, &mut Costly::rs(p.rho), &s, &g).unwrap();
        // Skip the plans the free RS curve from the start makes without a search, and
        // those longer than the budgets tried.
        if all.search_expansions == 0 || all.search_expansions > planners.len() {
            continue;
        }
        let solved: Vec<bool> = planners
            .iter_mut()
            .map(|planner| planner.plan(&checker, &mut Costly::rs(p.rho), &s, &g).is_ok())
            .collect();
        let first = solved.iter().position(|&ok| ok).unwrap() + 1;
        assert!(first <= all.search_expansions, "{name}: {first} > {}", all.search_expansions);
        assert!(solved[first - 1..].iter().all(|&ok| ok), "{name}: {solved:?}");
        // Counting aside (the pop that ends a search is not always counted), a search
        // whose batch found its finish plans well before its last pop.
        early += usize::from(first + 2 <= all.search_expansions);
        checked += 1;
    }
    assert!(checked >= 5 && early >= 3, "{early} of {checked} planned before the last pop");
}
