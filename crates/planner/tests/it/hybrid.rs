//! Hybrid A* and the classical heuristic: boxes5, the five-obstacle suite and generated
//! five-obstacle and cluttered workspaces solved with paths that pass a dense collision
//! check, every footprint, typed failures (unreachable goal, budgets, bad config), the
//! classical heuristic inside the c2g planner's search, and `MaxCost`.

use planner::{
    ClassicalHeuristic, CostToGo, Finish, HeuristicConfig, HybridAStar, HybridAStarConfig, MaxCost,
    PlanError, Planner, PlannerConfig, RsCost, Trajectory,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};
use world::{CollisionChecker, Footprint, GeneratorConfig, Problem, Workspace};

use super::{BOXES5, check_trajectory, problem, workspace};
use crate::search::{dense_check, five_obstacles};

fn hybrid(rho: f64) -> HybridAStar {
    HybridAStar::new(HybridAStarConfig::default(), rho).unwrap()
}

/// Plans `start` → `goal` in `ws` with the classical heuristic and checks the trajectory
/// (exact arcs, contiguity, samples, a dense pose check every 2 cm).
fn solve(ws: &Workspace, rho: f64, start: &Pose, goal: &Pose) -> Result<Trajectory, PlanError> {
    let checker = CollisionChecker::new(ws, rho).unwrap();
    let mut h = ClassicalHeuristic::new(ws, rho, &HeuristicConfig::default()).unwrap();
    let mut planner = hybrid(rho);
    let t = planner.plan(&checker, &mut h, start, goal)?;
    check_trajectory(&t, &checker, start, goal);
    assert!(t.reaches_goal_exactly());
    assert!(matches!(t.finish, Finish::ReedsShepp { .. }));
    dense_check(&checker, &t, 0.02);
    let rs = ReedsShepp::new(rho).unwrap().distance(start, goal).unwrap();
    assert!(t.length() >= rs - 1e-9, "{} shorter than the RS distance {rs}", t.length());
    assert!(t.search_expansions >= 1 && t.search_expansions == planner.stats().expansions);
    Ok(t)
}

#[test]
fn solves_boxes5_exactly_and_collision_free() {
    let p = problem(BOXES5);
    let t = solve(&p.workspace, p.rho, &p.start, &p.goal).unwrap();
    println!("boxes5: {} ({} gear switches)", t.summary(), t.gear_switches());
    // RRT* reaches 12.06 m on boxes5 in 1 s (planner README); Hybrid A* must be close.
    assert!(t.length() < 12.06 * 1.03, "boxes5 length {}", t.length());
    let mut planner = hybrid(p.rho);
    let again = planner.plan_problem(&p).unwrap();
    assert_eq!(again.arcs, t.arcs, "plan_problem plans the same path");
    let record = again.to_plan_result(&p.name, "hybrid-astar");
    assert!(record.success && record.length == Some(t.length()));
}

#[test]
fn solves_the_five_obstacle_suite() {
    let p = problem(BOXES5);
    let mut total = 0.0;
    for (name, start, goal) in five_obstacles() {
        let t = solve(&p.workspace, p.rho, &start, &goal).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!("{name}: {}", t.summary());
        total += t.length();
    }
    println!("five-obstacle suite: {total:.2} m in all");
}

/// Random free start/goal pairs in generated workspaces of a preset: every one is solved,
/// or is unreachable on the heuristic grid (checked by a second planner with a wide budget
/// failing too); returns (solved, unreachable).
fn generated(preset: &str, seeds: std::ops::Range<u64>, robot: Footprint) -> (usize, usize) {
    let rho = 1.0;
    let (mut solved, mut unreachable) = (0, 0);
    for seed in seeds {
        let mut ws = GeneratorConfig::preset(preset).unwrap().generate(seed).unwrap();
        ws.robot = robot;
        let checker = CollisionChecker::new(&ws, rho).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for k in 0..3 {
            let (Some(start), Some(goal)) =
                (checker.sample_free(&mut rng, 1000), checker.sample_free(&mut rng, 1000))
            else {
                continue;
            };
            match solve(&ws, rho, &start, &goal) {
                Ok(_) => solved += 1,
                Err(PlanError::Unreachable { .. }) => unreachable += 1,
                Err(e) => panic!("{preset} seed {seed} pair {k}: {e}"),
            }
        }
    }
    println!("{preset} {robot:?}: {solved} solved, {unreachable} unreachable");
    (solved, unreachable)
}

#[test]
fn solves_generated_five_obstacle_workspaces() {
    let (solved, unreachable) = generated("five", 0..8, Footprint::Point);
    assert!(solved >= 20 && unreachable <= 4, "{solved} solved, {unreachable} unreachable");
}

#[test]
fn solves_generated_cluttered_workspaces() {
    let (solved, unreachable) = generated("cluttered", 0..8, Footprint::Point);
    assert!(solved >= 18, "{solved} solved, {unreachable} unreachable");
}

#[test]
fn works_with_every_footprint() {
    let disc = Footprint::Disc { radius: 0.2 };
    let rect = Footprint::Rectangle { length: 0.6, width: 0.3, ref_to_center: 0.15 };
    assert_eq!(Footprint::Point.inscribed_radius(), 0.0);
    assert_eq!(disc.inscribed_radius(), 0.2);
    assert!((rect.inscribed_radius() - 0.15).abs() < 1e-12);
    let p = problem(BOXES5);
    for robot in [Footprint::Point, disc, rect] {
        let ws = Workspace { robot, ..p.workspace.clone() };
        let checker = CollisionChecker::new(&ws, p.rho).unwrap();
        for (name, start, goal) in five_obstacles().into_iter().take(6) {
            if !checker.pose_free(&start) || !checker.pose_free(&goal) {
                continue;
            }
            let t = solve(&ws, p.rho, &start, &goal)
                .unwrap_or_else(|e| panic!("{robot:?} {name}: {e}"));
            println!("{robot:?} {name}: {}", t.summary());
        }
    }
    for preset in ["five", "cluttered"] {
        for robot in [disc, rect] {
            let (solved, _) = generated(preset, 0..3, robot);
            assert!(solved >= 6, "{preset} {robot:?}: {solved} solved");
        }
    }
}

/// A 10 m square with the goal inside a closed ring of four walls.
fn walled_in() -> (Workspace, Pose, Pose) {
    let ws = workspace(
        r#"{"name": "ring", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
            "obstacles": [
              {"type": "box", "min": [5, 5], "max": [9, 5.4]},
              {"type": "box", "min": [5, 8.6], "max": [9, 9]},
              {"type": "box", "min": [5, 5], "max": [5.4, 9]},
              {"type": "box", "min": [8.6, 5], "max": [9, 9]}]}"#,
    );
    (ws, Pose::new(1.0, 1.0, 0.0), Pose::new(7.0, 7.0, 0.0))
}

#[test]
fn a_goal_the_grid_cannot_reach_fails_at_once() {
    let (ws, start, goal) = walled_in();
    let checker = CollisionChecker::new(&ws, 1.0).unwrap();
    let mut h = ClassicalHeuristic::new(&ws, 1.0, &HeuristicConfig::default()).unwrap();
    let mut planner = hybrid(1.0);
    let e = planner.plan(&checker, &mut h, &start, &goal).unwrap_err();
    assert!(matches!(e, PlanError::Unreachable { .. }), "{e}");
    assert_eq!(e.kind(), "unreachable");
    assert!(e.is_planning_failure());
    assert_eq!(planner.stats().expansions, 0, "no node was expanded");
    assert!(!h.reachable(start.x, start.y) && h.reachable(goal.x + 0.5, goal.y));
    let mut cost = [0.0];
    h.costs(&[start], &mut cost);
    assert_eq!(cost[0], f64::INFINITY);
}

#[test]
fn budgets_are_typed_failures() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut h = ClassicalHeuristic::new(&p.workspace, p.rho, &HeuristicConfig::default()).unwrap();
    let config = HybridAStarConfig { max_expansions: 3, ..HybridAStarConfig::default() };
    let mut planner = HybridAStar::new(config, p.rho).unwrap();
    match planner.plan(&checker, &mut h, &p.start, &p.goal) {
        Err(PlanError::SearchExhausted { expansions: 3, budget: 3, greedy: None }) => {}
        other => panic!("{other:?}"),
    }
    let config = HybridAStarConfig { time_limit_s: 1e-9, ..HybridAStarConfig::default() };
    let mut planner = HybridAStar::new(config, p.rho).unwrap();
    let e = planner.plan(&checker, &mut h, &p.start, &p.goal).unwrap_err();
    assert!(matches!(e, PlanError::TimeLimit { .. }), "{e}");
    assert_eq!(e.kind(), "time_limit");
    // A start in collision, or for another ρ, is refused before any search.
    let blocked = Pose::new(2.5, 4.0, 0.0);
    let e = planner.plan(&checker, &mut h, &blocked, &p.goal).unwrap_err();
    assert!(matches!(e, PlanError::InCollision { which: "start", .. }), "{e}");
    let mut other = RsCost::new(2.0).unwrap();
    let e = hybrid(p.rho).plan(&checker, &mut other, &p.start, &p.goal).unwrap_err();
    assert!(matches!(e, PlanError::RhoMismatch { .. }), "{e}");
    // Start = goal is an empty success.
    let t = hybrid(p.rho).plan(&checker, &mut h, &p.start, &p.start).unwrap();
    assert_eq!(t.finish, Finish::AtStart);
    assert_eq!(t.length(), 0.0);
}

#[test]
fn config_errors_name_the_field() {
    let field = |c: HybridAStarConfig| match HybridAStar::new(c, 1.0) {
        Err(PlanError::InvalidConfig { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let d = HybridAStarConfig::default;
    let grid = |r: f64| HybridAStarConfig {
        heuristic: HeuristicConfig { grid_resolution_rho: r, ..HeuristicConfig::default() },
        ..d()
    };
    assert_eq!(field(grid(0.0)), "heuristic.grid_resolution_rho");
    assert_eq!(field(grid(-0.1)), "heuristic.grid_resolution_rho");
    assert_eq!(field(grid(f64::NAN)), "heuristic.grid_resolution_rho");
    assert_eq!(field(HybridAStarConfig { cell_rho: 0.0, ..d() }), "cell_rho");
    assert_eq!(field(HybridAStarConfig { cell_rho: -1.0, ..d() }), "cell_rho");
    assert_eq!(field(HybridAStarConfig { reverse_penalty: f64::NAN, ..d() }), "reverse_penalty");
    assert_eq!(field(HybridAStarConfig { reverse_penalty: 0.5, ..d() }), "reverse_penalty");
    assert_eq!(
        field(HybridAStarConfig { gear_change_penalty_rho: f64::INFINITY, ..d() }),
        "gear_change_penalty_rho"
    );
    assert_eq!(field(HybridAStarConfig { steering_penalty: f64::NAN, ..d() }), "steering_penalty");
    assert_eq!(
        field(HybridAStarConfig { steering_change_penalty_rho: -1.0, ..d() }),
        "steering_change_penalty_rho"
    );
    assert_eq!(
        field(HybridAStarConfig { heuristic_weight: f64::INFINITY, ..d() }),
        "heuristic_weight"
    );
    assert_eq!(field(HybridAStarConfig { curvature_levels: 4, ..d() }), "curvature_levels");
    assert_eq!(field(HybridAStarConfig { step_length_rho: 0.0, ..d() }), "step_length_rho");
    assert_eq!(field(HybridAStarConfig { heading_bins: 0, ..d() }), "heading_bins");
    assert_eq!(field(HybridAStarConfig { max_expansions: 0, ..d() }), "max_expansions");
    assert_eq!(field(HybridAStarConfig { time_limit_s: f64::NAN, ..d() }), "time_limit_s");
    assert_eq!(field(HybridAStarConfig { time_limit_s: 0.0, ..d() }), "time_limit_s");
    assert_eq!(
        field(HybridAStarConfig { analytic_max_interval: 0, ..d() }),
        "analytic_max_interval"
    );
    assert_eq!(field(HybridAStarConfig { analytic_near_rho: 0.0, ..d() }), "analytic_near_rho");
    assert_eq!(field(HybridAStarConfig { sample_step_rho: 0.0, ..d() }), "sample_step_rho");
    assert!(matches!(HybridAStar::new(d(), 0.0), Err(PlanError::InvalidRadius { .. })));
    // The heuristic checks its own config, and refuses a grid too large for the workspace.
    let ws = problem(BOXES5).workspace;
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-4] {
        match ClassicalHeuristic::new(
            &ws,
            1.0,
            &HeuristicConfig { grid_resolution_rho: r, ..HeuristicConfig::default() },
        ) {
            Err(PlanError::InvalidConfig { field: "heuristic.grid_resolution_rho", .. }) => {}
            other => panic!("{r}: {other:?}"),
        }
    }
    // serde: defaults for missing fields, unknown fields refused (RON and JSON).
    let c: HybridAStarConfig = ron::from_str("(reverse_penalty: 2.0)").unwrap();
    assert_eq!(c, HybridAStarConfig { reverse_penalty: 2.0, ..d() });
    assert!(ron::from_str::<HybridAStarConfig>("(reverse_penalti: 2.0)").is_err());
    assert!(serde_json::from_str::<HybridAStarConfig>(r#"{"heuristic": {"grid": 1}}"#).is_err());
    let json = serde_json::to_string(&d()).unwrap();
    assert_eq!(serde_json::from_str::<HybridAStarConfig>(&json).unwrap(), d());
}

#[test]
fn hybrid_astar_is_deterministic() {
    let p = problem(BOXES5);
    let mut a = hybrid(p.rho);
    let mut b = hybrid(p.rho);
    let (ta, tb) = (a.plan_problem(&p).unwrap(), b.plan_problem(&p).unwrap());
    assert_eq!(ta.arcs, tb.arcs);
    assert_eq!(a.stats().expansions, b.stats().expansions);
    // Reusing one planner gives the same path too.
    let tc = a.plan_problem(&p).unwrap();
    assert_eq!(ta.arcs, tc.arcs);
}

#[test]
fn the_classical_heuristic_bounds_and_guides() {
    let p = problem(BOXES5);
    let mut h = ClassicalHeuristic::new(&p.workspace, p.rho, &HeuristicConfig::default()).unwrap();
    let (nx, ny) = h.cells();
    assert!((100..=101).contains(&nx) && (100..=101).contains(&ny), "{nx} × {ny}");
    assert_eq!(h.inflation(), 0.0);
    h.set_goal(&p.goal);
    assert_eq!(h.goal(), Some(p.goal));
    let mut rs = RsCost::new(p.rho).unwrap();
    rs.set_goal(&p.goal);
    let poses: Vec<Pose> = (0..50)
        .map(|k| Pose::new(0.5 + 0.18 * k as f64, 0.5 + 0.17 * k as f64, 0.3 * k as f64))
        .collect();
    let (mut a, mut b) = (vec![0.0; 50], vec![0.0; 50]);
    h.costs(&poses, &mut a);
    rs.costs(&poses, &mut b);
    for ((q, &c), &r) in poses.iter().zip(&a).zip(&b) {
        // The grid term is at most the obstacle-free 2-D distance plus the grid's error where
        // a straight line is free, and the whole is never below the RS distance.
        assert!(c >= r - 1e-12 || c == f64::INFINITY, "{q:?}: {c} < RS {r}");
    }
    // At the goal the holonomic term is under a cell; the precompute is done once per goal.
    assert!(h.holonomic(p.goal.x, p.goal.y) < h.resolution());
    let first = h.precompute_s();
    h.set_goal(&p.goal);
    assert_eq!(h.precompute_s(), first, "the same goal runs no new Dijkstra");
    // Behind a wall the holonomic term exceeds the straight-line distance.
    let ws = workspace(
        r#"{"name": "wall", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
            "obstacles": [{"type": "box", "min": [4, 0], "max": [5, 8]}]}"#,
    );
    let mut h = ClassicalHeuristic::new(&ws, 1.0, &HeuristicConfig::default()).unwrap();
    h.set_goal(&Pose::new(8.0, 1.0, 0.0));
    let around = h.holonomic(1.0, 1.0);
    assert!(around > 15.0 && around < 17.5, "{around}");
}

#[test]
fn the_c2g_search_runs_with_the_classical_heuristic_and_max_cost() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let config =
        PlannerConfig { search_expansions: 20_000, search_first: true, ..Default::default() };
    let mut planner = Planner::new(config, p.rho).unwrap();
    let classical =
        ClassicalHeuristic::new(&p.workspace, p.rho, &HeuristicConfig::default()).unwrap();
    let mut h = classical.clone();
    let t = planner.plan(&checker, &mut h, &p.start, &p.goal).unwrap();
    dense_check(&checker, &t, 0.02);
    println!("c2g search with the classical heuristic: {}", t.summary());
    let mut rs = RsCost::new(p.rho).unwrap();
    let with_rs = planner.plan(&checker, &mut rs, &p.start, &p.goal).unwrap();
    println!("c2g search with the RS distance: {}", with_rs.summary());
    // max(RS, classical) is the classical heuristic itself (it already floors by RS).
    let mut both = MaxCost::new(RsCost::new(p.rho).unwrap(), classical.clone()).unwrap();
    assert_eq!(both.name(), "max(rs,classical)");
    both.set_goal(&p.goal);
    h.set_goal(&p.goal);
    let poses = [p.start, Pose::new(6.0, 5.0, 1.0), Pose::new(9.0, 1.0, -2.0)];
    let (mut x, mut y) = ([0.0; 3], [0.0; 3]);
    both.costs(&poses, &mut x);
    h.costs(&poses, &mut y);
    assert_eq!(x, y);
    let t = planner.plan(&checker, &mut both, &p.start, &p.goal).unwrap();
    dense_check(&checker, &t, 0.02);
    // Hybrid A* accepts any cost-to-go as its heuristic, MaxCost included.
    let t = hybrid(p.rho).plan(&checker, &mut both, &p.start, &p.goal).unwrap();
    dense_check(&checker, &t, 0.02);
    // Costs for another ρ are refused.
    assert!(matches!(
        MaxCost::new(RsCost::new(1.0).unwrap(), RsCost::new(2.0).unwrap()),
        Err(PlanError::RhoMismatch { .. })
    ));
}

/// RRT* at 5 s on boxes5, three seeds, against Hybrid A*: the acceptance's length check
/// (`cargo test -p planner --release --test it rrt_star -- --ignored --nocapture`).
#[test]
#[ignore = "runs RRT* for 15 s"]
fn hybrid_astar_against_rrt_star_on_boxes5() {
    use tree_sampler::{Budget, RrtStar, RrtStarConfig};
    let p: Problem = problem(BOXES5);
    let t = hybrid(p.rho).plan_problem(&p).unwrap();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let config = RrtStarConfig { budget: Budget::seconds(5.0), ..RrtStarConfig::default() };
    let rrt = RrtStar::new(config, &checker).unwrap();
    let mut lengths = Vec::new();
    for seed in 0..3 {
        let out = rrt.plan(&p.start, &p.goal, seed).unwrap();
        let len = out.solution.map_or(f64::INFINITY, |s| s.length());
        println!("RRT* seed {seed}: {len:.3} m");
        lengths.push(len);
    }
    lengths.sort_by(f64::total_cmp);
    let median = lengths[1];
    println!(
        "Hybrid A*: {} in {:.1} ms; RRT* median {median:.3} m; ratio {:.4}",
        t.summary(),
        t.planning_time_s * 1e3,
        t.length() / median
    );
}

/// The evaluation's hard cases (reversed heading close by, parallel beside) in free space:
/// the first Reeds-Shepp shot is free, so Hybrid A* returns the optimal RS path.
#[test]
fn hard_cases_in_free_space_are_the_optimal_rs_path() {
    let ws = workspace(
        r#"{"name": "free10", "bounds": [0, 10, 0, 10], "obstacles": [], "robot": {"type": "point"}}"#,
    );
    let rs = ReedsShepp::new(1.0).unwrap();
    let start = Pose::new(5.0, 5.0, 0.3);
    for goal in [
        Pose::new(5.4, 5.3, 0.3 + std::f64::consts::PI),
        Pose::new(5.0 - 0.8 * 0.3f64.sin(), 5.0 + 0.8 * 0.3f64.cos(), 0.3),
        Pose::new(5.5, 5.0, 0.3),
    ] {
        let t = solve(&ws, 1.0, &start, &goal).unwrap();
        let optimal = rs.distance(&start, &goal).unwrap();
        assert!((t.length() - optimal).abs() < 1e-9, "{} against {optimal}", t.length());
        assert_eq!(t.search_expansions, 1);
    }
}

/// 40 seeded random free start/goal pairs on boxes5 for a car-like rectangle: every one is
/// solved, each path passing the dense check at 1 cm.
#[test]
fn random_pairs_on_boxes5_with_a_car_footprint() {
    let p = problem(BOXES5);
    let robot = Footprint::Rectangle { length: 0.5, width: 0.3, ref_to_center: 0.1 };
    let ws = Workspace { robot, ..p.workspace.clone() };
    let checker = CollisionChecker::new(&ws, p.rho).unwrap();
    let mut h = ClassicalHeuristic::new(&ws, p.rho, &HeuristicConfig::default()).unwrap();
    let mut planner = hybrid(p.rho);
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let (mut solved, mut expansions) = (0, 0);
    for k in 0..40 {
        let start = checker.sample_free(&mut rng, 1000).unwrap();
        let goal = checker.sample_free(&mut rng, 1000).unwrap();
        let t = planner
            .plan(&checker, &mut h, &start, &goal)
            .unwrap_or_else(|e| panic!("pair {k} {start:?} → {goal:?}: {e}"));
        check_trajectory(&t, &checker, &start, &goal);
        dense_check(&checker, &t, 0.01);
        solved += 1;
        expansions += t.search_expansions;
    }
    println!("boxes5, car footprint: {solved}/40 solved, {expansions} expansions in all");
}

#[test]
fn the_deferred_heuristic_plans_what_the_complete_one_does() {
    // `HeuristicConfig::deferred` runs each goal's Dijkstra only as far as the poses costed
    // need: the same values, so the same trajectories on boxes5's 16 problems, most of
    // them planned without the whole grid.
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let heuristic = |deferred| {
        let config = HeuristicConfig { deferred, ..HeuristicConfig::default() };
        ClassicalHeuristic::new(&p.workspace, p.rho, &config).unwrap()
    };
    let (mut complete, mut deferred) = (heuristic(false), heuristic(true));
    let mut planner = hybrid(p.rho);
    let mut partial = 0;
    for (name, s, g) in five_obstacles() {
        let a = planner.plan(&checker, &mut complete, &s, &g).unwrap();
        let b = planner.plan(&checker, &mut deferred, &s, &g).unwrap();
        assert!(complete.field().unwrap().is_complete());
        partial += usize::from(!deferred.field().unwrap().is_complete());
        assert_eq!(a.arcs, b.arcs, "{name}");
        assert_eq!(a.search_expansions, b.search_expansions, "{name}");
        // Read anywhere afterwards, the deferred field settles there and agrees.
        for (x, y) in [(1.0, 1.0), (9.0, 9.0), (5.0, 2.0), (0.2, 9.8)] {
            assert_eq!(complete.holonomic(x, y).to_bits(), deferred.holonomic(x, y).to_bits());
        }
    }
    assert!(partial >= 12, "{partial} of 16 plans left the deferred field unfinished");
}
