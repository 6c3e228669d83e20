//! Planner input robustness (moved here from the xtask's tests): every bad start, goal, radius or configuration is a typed
//! `PlanError`, never a panic; every trajectory the planner returns for random valid
//! problems is collision-free under a dense pose-by-pose check that does not use `arc_free`;
//! the same problem gives the same trajectory every time.

use planner::{
    CostToGo, EuclideanCost, Finish, Floored, PlanError, Planner, PlannerConfig, RsCost, Trajectory,
};
use proptest::prop_assert;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, advance};
use world::{CollisionChecker, Footprint, GeneratorConfig, Problem, Workspace};

/// The reference problem with five boxes (ρ = 1).
fn boxes5() -> Problem {
    Problem::from_json_str(world::BOXES5_JSON).unwrap()
}

fn plan(
    p: &Problem,
    cost: &mut dyn CostToGo,
    start: Pose,
    goal: Pose,
) -> Result<Trajectory, PlanError> {
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut planner = Planner::new(PlannerConfig::default(), p.rho)?;
    planner.plan(&checker, cost, &start, &goal)
}

/// The fewest of the 48 random problems the greedy planner (150 steps) must solve: it
/// solves 46 (all 48 are drawn), so a planner that solved nothing, or far fewer, fails.
const MIN_SOLVED_GREEDY: usize = 40;

/// The fewest the coarse-to-fine chain must solve (it solves 47).
const MIN_SOLVED_CHAINED: usize = 42;

/// One bad input and the error kind it must give.
fn check(label: &str, start: Pose, goal: Pose, kind: &str) {
    let p = boxes5();
    let mut cost = RsCost::new(p.rho).unwrap();
    match plan(&p, &mut cost, start, goal) {
        Err(e) => assert_eq!(e.kind(), kind, "{label}: wrong error {e}"),
        Ok(t) => panic!("{label}: planned {} m instead of failing with {kind}", t.length()),
    }
}

#[test]
fn bad_poses_are_typed_errors() {
    let p = boxes5();
    let (s, g) = (p.start, p.goal);
    let at = |x: f64, y: f64, theta: f64| Pose { x, y, theta };
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        check("NaN/inf start x", at(v, s.y, s.theta), g, "non_finite_pose");
        check("NaN/inf start y", at(s.x, v, s.theta), g, "non_finite_pose");
        check("NaN/inf start theta", at(s.x, s.y, v), g, "non_finite_pose");
        check("NaN/inf goal x", s, at(v, g.y, g.theta), "non_finite_pose");
        check("NaN/inf goal theta", s, at(g.x, g.y, v), "non_finite_pose");
    }
    check("start out of bounds", at(-1.0, 5.0, 0.0), g, "out_of_bounds");
    check("goal out of bounds", s, at(5.0, 1e9, 0.0), "out_of_bounds");
    check("goal on the far side of the bounds", s, at(10.5, 5.0, 0.0), "out_of_bounds");
    // (2.5, 4.0) is inside the box [2, 3] x [2, 6] of boxes5.
    check("start in collision", at(2.5, 4.0, 0.3), g, "in_collision");
    check("goal in collision", s, at(2.5, 4.0, -2.0), "in_collision");
}

#[test]
fn goal_equal_to_start_is_an_empty_trajectory() {
    let p = boxes5();
    let mut cost = RsCost::new(p.rho).unwrap();
    let t = plan(&p, &mut cost, p.start, p.start).unwrap();
    assert_eq!(t.finish, Finish::AtStart);
    assert_eq!(t.length(), 0.0);
    assert!(t.arcs.is_empty());
}

#[test]
fn radius_and_config_errors_are_typed() {
    let p = boxes5();
    // A cost-to-go built for another turning radius than the car's.
    let mut other = RsCost::new(2.0 * p.rho).unwrap();
    let e = plan(&p, &mut other, p.start, p.goal).unwrap_err();
    assert!(matches!(e, PlanError::RhoMismatch { .. }), "{e}");
    for rho in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Planner::new(PlannerConfig::default(), rho).unwrap_err();
        assert!(matches!(e, PlanError::InvalidRadius { .. }), "rho {rho}: {e}");
    }
    let bad = [
        PlannerConfig { curvature_levels: 4, ..PlannerConfig::default() },
        PlannerConfig { step_lengths_rho: vec![], ..PlannerConfig::default() },
        PlannerConfig { step_lengths_rho: vec![f64::NAN], ..PlannerConfig::default() },
        PlannerConfig { sample_step_rho: 0.0, ..PlannerConfig::default() },
        PlannerConfig { stop_heading_rad: f64::INFINITY, ..PlannerConfig::default() },
    ];
    for cfg in bad {
        let e = Planner::new(cfg.clone(), p.rho).unwrap_err();
        assert!(matches!(e, PlanError::InvalidConfig { .. }), "{cfg:?}: {e}");
    }
}

/// Checks a trajectory independently of the planner's own exact arc checks: the arcs are
/// chained (each starts where the previous ended), it starts at the start and (for exact
/// finishes) ends on the goal, and every pose sampled along every arc at most `step` apart
/// passes world's pose check.
fn dense_check(checker: &CollisionChecker, t: &Trajectory, step: f64) -> Result<usize, String> {
    let close = |a: &Pose, b: &Pose| {
        a.distance(b) < 1e-6 && rs_curves::normalize_angle(a.theta - b.theta).abs() < 1e-6
    };
    let mut at = t.start;
    let mut checked = 0;
    if !checker.pose_free(&at) {
        return Err(format!("start {at:?} collides"));
    }
    for (i, arc) in t.arcs.iter().enumerate() {
        if !close(&arc.start, &at) {
            return Err(format!(
                "arc {i} starts at {:?}, the previous one ended at {at:?}",
                arc.start
            ));
        }
        let n = (arc.length.abs() / step).ceil().max(1.0) as usize;
        for k in 0..=n {
            let s = arc.length * k as f64 / n as f64;
            let pose = advance(&arc.start, arc.curvature, s);
            if !checker.pose_free(&pose) {
                return Err(format!("arc {i} collides at s = {s:.4}: {pose:?}"));
            }
            checked += 1;
        }
        at = arc.end();
    }
    let miss = at.distance(&t.goal);
    if t.reaches_goal_exactly() && (miss.is_nan() || miss >= 1e-6) {
        return Err(format!("ends at {at:?}, not on the goal {:?}", t.goal));
    }
    Ok(checked)
}

/// A random valid problem: a generated workspace (open, five boxes or cluttered, with a
/// point, disc or rectangular car) and a free start and goal drawn from the seed.
fn random_problem(seed: u64, preset: usize, robot: usize) -> Option<(Workspace, Pose, Pose)> {
    let mut cfg =
        [GeneratorConfig::open(), GeneratorConfig::five_obstacles(), GeneratorConfig::cluttered()]
            [preset % 3]
            .clone();
    cfg.robot = [
        Footprint::Point,
        Footprint::Disc { radius: 0.2 },
        Footprint::Rectangle { length: 0.6, width: 0.3, ref_to_center: 0.15 },
    ][robot % 3];
    let ws = cfg.generate(seed).ok()?;
    let checker = CollisionChecker::new(&ws, 1.0).ok()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let start = checker.sample_free(&mut rng, 1000)?;
    let goal = checker.sample_free(&mut rng, 1000)?;
    Some((ws, start, goal))
}

/// What one random problem gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// No problem could be drawn from the seed (no free start or goal).
    NoProblem,
    /// A trajectory that passed the dense check.
    Solved,
    /// A typed planning failure.
    Failed,
}

/// Plans a random problem with `config` and the cost-to-go `which` picks (RS, floored
/// Euclidean, Euclidean), and checks what comes back: a trajectory must pass the dense
/// independent collision check, a failure must be a typed planning failure.
fn plan_and_check(
    config: PlannerConfig,
    seed: u64,
    preset: usize,
    robot: usize,
    which: usize,
) -> Result<Outcome, String> {
    let Some((ws, start, goal)) = random_problem(seed, preset, robot) else {
        return Ok(Outcome::NoProblem);
    };
    let checker = CollisionChecker::new(&ws, 1.0).unwrap();
    let mut planner = Planner::new(config, 1.0).unwrap();
    let mut rs = RsCost::new(1.0).unwrap();
    let mut floored = Floored::new(EuclideanCost::new(), 1.0).unwrap();
    let mut euclid = EuclideanCost::new();
    let cost: &mut dyn CostToGo = match which {
        0 => &mut rs,
        1 => &mut floored,
        _ => &mut euclid,
    };
    match planner.plan(&checker, cost, &start, &goal) {
        Ok(t) => dense_check(&checker, &t, 0.01)
            .map(|_| Outcome::Solved)
            .map_err(|e| format!("seed {seed} preset {preset} robot {robot}: {e}")),
        Err(e) if e.is_planning_failure() => Ok(Outcome::Failed),
        Err(e) => Err(format!("seed {seed}: a valid problem gave an input error {e}")),
    }
}

/// Runs `plan_and_check` with `config` on 48 random problems (a fixed proptest seed, so
/// every run checks the same ones, shrinking to the smallest failing one) and returns how
/// many were drawn, solved and failed.
fn run_cases(config: &PlannerConfig) -> (usize, usize, usize) {
    use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestRunner};
    let cfg = Config {
        cases: 48,
        rng_seed: RngSeed::Fixed(0x0c2_9a7e),
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        ..Config::default()
    };
    let counts = std::cell::Cell::new((0, 0, 0));
    let mut runner = TestRunner::new(cfg);
    let strategy = (0u64..1_000_000, 0usize..3, 0usize..3, 0usize..3);
    let result = runner.run(&strategy, |(seed, preset, robot, which)| {
        let outcome = plan_and_check(config.clone(), seed, preset, robot, which);
        prop_assert!(outcome.is_ok(), "{}", outcome.clone().unwrap_err());
        let (mut drawn, mut solved, mut failed) = counts.get();
        match outcome {
            Ok(Outcome::Solved) => (drawn, solved) = (drawn + 1, solved + 1),
            Ok(Outcome::Failed) => (drawn, failed) = (drawn + 1, failed + 1),
            _ => {}
        }
        counts.set((drawn, solved, failed));
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    counts.get()
}

/// Every trajectory returned for a random valid problem is collision-free under the dense
/// independent check; failures are typed planning failures, never input errors; and the
/// planner solves most of them (a planner that solved nothing would fail here).
#[test]
fn returned_trajectories_are_collision_free() {
    let config = PlannerConfig { max_steps: 150, ..PlannerConfig::default() };
    let (drawn, solved, failed) = run_cases(&config);
    assert!(drawn >= 40, "only {drawn} of 48 problems could be drawn");
    assert!(solved >= MIN_SOLVED_GREEDY, "solved {solved}, failed {failed} of {drawn}");
}

/// The same for a fallback chain: a coarse search with a budget of 3 expansions, so that
/// it often fails and the fine search behind it plans.
#[test]
fn chained_trajectories_are_collision_free() {
    let fine =
        PlannerConfig { search_expansions: 300, search_first: true, ..PlannerConfig::default() };
    let (drawn, solved, failed) = run_cases(&fine.coarse_first(3));
    assert!(drawn >= 40, "only {drawn} of 48 problems could be drawn");
    assert!(solved >= MIN_SOLVED_CHAINED, "solved {solved}, failed {failed} of {drawn}");
}

#[test]
fn dense_check_catches_a_colliding_trajectory() {
    // The check itself must be able to fail: a straight arc through the first box of boxes5.
    let p = boxes5();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let start = Pose::new(1.0, 4.0, 0.0);
    let arc = planner::Arc { start, curvature: 0.0, length: 3.0 };
    // A planned trajectory (its length and gear switches are derived, so it is not built
    // field by field) with its arcs replaced by that one.
    let mut planner = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let mut t =
        planner.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &p.start, &p.goal).unwrap();
    assert!(dense_check(&checker, &t, 0.01).is_ok());
    t.start = start;
    t.goal = arc.end();
    t.arcs = vec![arc];
    t.finish = Finish::WithinTolerance { position_error: 0.0, heading_error: 0.0 };
    assert!(dense_check(&checker, &t, 0.01).is_err());
}

#[test]
fn the_same_problem_gives_the_same_trajectory() {
    let p = boxes5();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut reused = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let strip = |mut t: Trajectory| {
        t.planning_time_s = 0.0;
        t
    };
    let first =
        strip(reused.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &p.start, &p.goal).unwrap());
    // Another problem in between, so that the reused planner's buffers hold other state.
    let _ = reused.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &p.goal, &p.start);
    let again =
        strip(reused.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &p.start, &p.goal).unwrap());
    let mut fresh = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let third =
        strip(fresh.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &p.start, &p.goal).unwrap());
    assert!(!first.arcs.is_empty());
    assert_eq!(first, again, "a reused planner drove differently");
    assert_eq!(first, third, "a fresh planner drove differently");
    assert_eq!(first.to_json().unwrap(), third.to_json().unwrap());
}

/// A start or goal in an unknown or occupied cell of an occupancy-grid map is refused as
/// `InCollision` naming it, by the c2g planner and by Hybrid A*; with unknown cells counted
/// free, the same start plans.
#[test]
fn starts_and_goals_in_unknown_or_occupied_map_cells_are_refused() {
    use std::sync::Arc;
    use world::{GridMap, Obstacle, OccupancyGrid, UnknownCells};
    // 12 × 12 cells of 1 m, free but for an unknown cell at (1, 1) and an occupied one at
    // (10, 10).
    let mut cells = vec![0_i8; 144];
    cells[12 + 1] = -1;
    cells[10 * 12 + 10] = 100;
    let grid = OccupancyGrid::new(12, 12, 1.0, [0.0, 0.0], cells).unwrap();
    let workspace = |unknown| Workspace {
        name: "grid".into(),
        bounds: world::Bounds::new(0.0, 12.0, 0.0, 12.0).unwrap(),
        obstacles: vec![Obstacle::Grid(Arc::new(GridMap::from_grid(grid.clone(), unknown)))],
        robot: Footprint::Point,
    };
    let (unknown, occupied, free) =
        (Pose::new(1.5, 1.5, 0.0), Pose::new(10.5, 10.5, 0.0), Pose::new(6.0, 6.0, 0.0));
    let ws = workspace(UnknownCells::Occupied);
    for (start, goal, which) in
        [(unknown, free, "start"), (free, occupied, "goal"), (free, unknown, "goal")]
    {
        let p = Problem { name: "grid".into(), workspace: ws.clone(), start, goal, rho: 1.0 };
        let e = plan(&p, &mut RsCost::new(1.0).unwrap(), start, goal).unwrap_err();
        assert!(matches!(e, PlanError::InCollision { which: w, .. } if w == which), "{which}: {e}");
        assert!(e.to_string().contains(which), "{e}");
        let e = planner::HybridAStar::new(planner::HybridAStarConfig::default(), 1.0)
            .unwrap()
            .plan_problem(&p)
            .unwrap_err();
        assert!(
            matches!(e, PlanError::InCollision { which: w, .. } if w == which),
            "hybrid {which}: {e}"
        );
    }
    let p = Problem {
        name: "grid".into(),
        workspace: workspace(UnknownCells::Free),
        start: unknown,
        goal: free,
        rho: 1.0,
    };
    let t = plan(&p, &mut RsCost::new(1.0).unwrap(), unknown, free).unwrap();
    assert!(t.length() > 0.0);
}
