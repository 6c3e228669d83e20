//! Integration tests of the planner: the free-space oracle figures, typed failures, the
//! trajectory's invariants and the configuration's checks.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use planner::{
    CostToGo, EuclideanCost, Finish, Floored, PlanError, Planner, PlannerConfig, RsCost,
    Trajectory, plan_result,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};
use world::{CollisionChecker, Problem, Workspace};

/// Counts heap allocations per thread, so that a test can check that stepping allocates
/// nothing while other tests run on other threads.
mod counting {
    #![allow(unsafe_code)]
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    }

    pub struct Counting;

    // SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
    // const-initialised thread-local `Cell`, which itself never allocates.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract, passed on as is.
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            // SAFETY: `ptr` came from `System.alloc` with this layout.
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            // SAFETY: as for `alloc` and `dealloc`.
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    /// Allocations made so far on this thread.
    pub fn allocations() -> u64 {
        ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
    }
}

/// The best-first search fallback: five-obstacle problems, exhaustion, determinism.
mod robustness;
mod search;
mod shortcut;

/// Hybrid A* and the classical heuristic.
mod hybrid;

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;

const OPEN10: &str = world::OPEN10_JSON;
const BOXES5: &str = world::BOXES5_JSON;

fn problem(json: &str) -> Problem {
    serde_json::from_str(json).unwrap()
}

fn workspace(json: &str) -> Workspace {
    serde_json::from_str(json).unwrap()
}

fn free10() -> Workspace {
    workspace(
        r#"{"name": "free10", "bounds": [0, 10, 0, 10], "obstacles": [], "robot": {"type": "point"}}"#,
    )
}

/// Checks what a successful trajectory promises: it starts at the start, ends on the goal,
/// every arc is collision-free, the samples are dense and consistent with the arcs.
fn check_trajectory(t: &Trajectory, checker: &CollisionChecker, start: &Pose, goal: &Pose) {
    let first = t.samples.first().unwrap();
    assert!(first.pose.distance(start) < 1e-12);
    let end = t.end();
    if t.reaches_goal_exactly() {
        assert!(end.distance(goal) < 1e-6, "end {end:?} goal {goal:?}");
        assert!(rs_curves::normalize_angle(end.theta - goal.theta).abs() < 1e-6);
    }
    let last = t.samples.last().unwrap();
    assert!(last.pose.distance(&end) < 1e-9);
    for a in &t.arcs {
        assert!(checker.arc_free(&a.start, a.curvature, a.length), "arc {a:?} collides");
        assert!(a.curvature.abs() <= 1.0 / t.rho + 1e-12);
    }
    for w in t.arcs.windows(2) {
        assert!(w[0].end().distance(&w[1].start) < 1e-9, "arcs not contiguous");
    }
    let sum: f64 = t.arcs.iter().map(|a| a.length.abs()).sum();
    assert!((t.length() - sum).abs() < 1e-9);
    assert!((last.s - t.length()).abs() < 1e-9);
    for w in t.samples.windows(2) {
        let ds = w[1].s - w[0].s;
        assert!((0.0..=0.05 * t.rho + 1e-9).contains(&ds), "sample spacing {ds}");
        assert!(w[0].pose.distance(&w[1].pose) <= ds + 1e-9);
    }
}

/// Plans 100 random seeded start/goal problems in a free 10 m × 10 m square with the exact
/// RS distance as cost-to-go (poses at least `margin` from the walls) and returns
/// (successes, median and max of length / optimal RS, mean steps).
fn oracle_suite(config: PlannerConfig, seed: u64, margin: f64) -> (usize, f64, f64, f64) {
    let ws = free10();
    let rho = 1.0;
    let checker = CollisionChecker::new(&ws, rho).unwrap();
    let rs = ReedsShepp::new(rho).unwrap();
    let mut planner = Planner::new(config, rho).unwrap();
    let mut cost = RsCost::new(rho).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ratios = Vec::new();
    let mut successes = 0;
    let mut steps = 0;
    for _ in 0..100 {
        let mut draw = || {
            let x = rng.random_range(margin..10.0 - margin);
            let y = rng.random_range(margin..10.0 - margin);
            let th = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            Pose::new(x, y, th)
        };
        let (s, g) = (draw(), draw());
        let optimal = rs.distance(&s, &g).unwrap();
        match planner.plan(&checker, &mut cost, &s, &g) {
            Ok(t) => {
                check_trajectory(&t, &checker, &s, &g);
                assert!(t.reaches_goal_exactly());
                successes += 1;
                steps += t.steps;
                ratios.push(t.length() / optimal);
            }
            Err(e) => eprintln!("oracle failure {s:?} -> {g:?}: {e}"),
        }
    }
    ratios.sort_by(f64::total_cmp);
    let median = ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN);
    let max = ratios.last().copied().unwrap_or(f64::NAN);
    (successes, median, max, steps as f64 / 100.0)
}

#[test]
fn oracle_free_space_greedy_descent() {
    // No analytic expansion: the car follows the RS distance step by step and only the
    // final metre is an exact RS finish. This is the test of the stepping mechanics.
    let config = PlannerConfig { expand_every: 0, ..PlannerConfig::default() };
    let (ok, median, max, steps) = oracle_suite(config, 7, 1.5);
    eprintln!(
        "oracle greedy: success {ok}/100, median ratio {median:.5}, max {max:.5}, mean steps {steps:.1}"
    );
    assert_eq!(ok, 100);
    assert!(median <= 1.01, "median ratio {median}");
}

#[test]
fn oracle_free_space_default_config() {
    // Poses anywhere in the square: where the direct RS path leaves the bounds the car has
    // to step, and the free-space RS length is only a lower bound.
    let (ok, median, max, steps) = oracle_suite(PlannerConfig::default(), 8, 0.2);
    eprintln!(
        "oracle default: success {ok}/100, median ratio {median:.5}, max {max:.5}, mean steps {steps:.1}"
    );
    assert_eq!(ok, 100);
    assert!(median <= 1.01, "median ratio {median}");
}

#[test]
fn boxes5_with_the_rs_oracle_is_collision_free_and_exact() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let (s, g) = (p.start, p.goal);
    for config in
        [PlannerConfig::default(), PlannerConfig { expand_every: 0, ..PlannerConfig::default() }]
    {
        let mut planner = Planner::new(config, p.rho).unwrap();
        let t = planner.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &s, &g).unwrap();
        check_trajectory(&t, &checker, &s, &g);
        let lower = ReedsShepp::new(p.rho).unwrap().distance(&s, &g).unwrap();
        assert!(t.length() >= lower - 1e-9);
        assert!(t.steps > 0, "the RS path from the start crosses boxes");
        // The JSON record round-trips and matches what the xtask prints.
        let back: Trajectory = serde_json::from_str(&t.to_json().unwrap()).unwrap();
        assert_eq!(back, t);
        let r = plan_result(&p, "c2g-rs", &Ok(t.clone()), 0.0);
        assert!(r.success && r.failure.is_none());
        assert_eq!(r.length, Some(t.length()));
        assert_eq!(r.waypoints.len(), t.samples.len());
        assert_eq!(r.gear_switches, Some(t.gear_switches()));
    }
}

#[test]
fn stepping_allocates_nothing() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut planner = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let mut rs = RsCost::new(p.rho).unwrap();
    let mut floored = Floored::new(EuclideanCost::new(), p.rho).unwrap();
    rs.set_goal(&p.goal);
    floored.set_goal(&p.goal);
    // Warm up: the floored cost sizes its scratch buffer on its first batch.
    planner.step(&checker, &mut floored, &p.start).unwrap();
    let before = counting::allocations();
    let mut q = p.start;
    for _ in 0..20 {
        q = planner.step(&checker, &mut rs, &q).unwrap().pose;
        planner.step(&checker, &mut floored, &q).unwrap();
    }
    assert_eq!(counting::allocations() - before, 0, "allocations in 40 steps");
    // A whole plan allocates a fixed handful of times (the trajectory's vectors, and the
    // shortcut pass's tables and its new trajectory), not once per step.
    let before = counting::allocations();
    let t = planner.plan(&checker, &mut rs, &p.start, &p.goal).unwrap();
    let allocations = counting::allocations() - before;
    assert!(t.steps >= 20, "a long enough plan: {} steps", t.steps);
    assert!(allocations <= 20, "{allocations} allocations in a plan of {} steps", t.steps);
}

#[test]
fn planning_is_deterministic() {
    let p = problem(BOXES5);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut planner = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let mut cost = RsCost::new(p.rho).unwrap();
    let a = planner.plan(&checker, &mut cost, &p.start, &p.goal).unwrap();
    let b = planner.plan(&checker, &mut cost, &p.start, &p.goal).unwrap();
    assert_eq!(a.arcs, b.arcs);
    assert_eq!(a.samples, b.samples);
}

#[test]
fn goal_equal_to_start_is_an_empty_success() {
    let p = problem(OPEN10);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut planner = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    let s = p.start;
    let t = planner.plan(&checker, &mut RsCost::new(p.rho).unwrap(), &s, &s).unwrap();
    assert_eq!(t.length(), 0.0);
    assert_eq!(t.finish, Finish::AtStart);
    assert_eq!(t.samples.len(), 1);
    assert!(t.arcs.is_empty());
}

/// A cost-to-go that pulls toward a fixed point far from the goal and never falls under
/// the stop threshold: the car reaches the point and dithers there.
struct Attractor([f64; 2]);

impl CostToGo for Attractor {
    fn name(&self) -> &str {
        "attractor"
    }
    fn rho(&self) -> Option<f64> {
        None
    }
    fn set_goal(&mut self, _: &Pose) {}
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        for (q, c) in configs.iter().zip(out.iter_mut()) {
            *c = 100.0 + (q.x - self.0[0]).hypot(q.y - self.0[1]);
        }
    }
}

/// A cost-to-go that returns NaN everywhere.
struct Broken;

impl CostToGo for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn rho(&self) -> Option<f64> {
        None
    }
    fn set_goal(&mut self, _: &Pose) {}
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        out.iter_mut().take(configs.len()).for_each(|c| *c = f64::NAN);
    }
}

#[test]
fn failures_are_typed() {
    let p = problem(BOXES5);
    let rho = p.rho;
    let checker = CollisionChecker::new(&p.workspace, rho).unwrap();
    let (s, g) = (p.start, p.goal);
    let no_expand = PlannerConfig { expand_every: 0, ..PlannerConfig::default() };
    let mut planner = Planner::new(no_expand.clone(), rho).unwrap();
    let mut rs = RsCost::new(rho).unwrap();

    let check = |got: Result<Trajectory, PlanError>, kind: &str| {
        let e = got.expect_err(kind);
        assert_eq!(e.kind(), kind, "{e}");
        e
    };
    // Start and goal inside a box, outside the bounds, not finite.
    let inside = Pose::new(2.5, 4.0, 0.0);
    check(planner.plan(&checker, &mut rs, &inside, &g), "in_collision");
    check(planner.plan(&checker, &mut rs, &s, &inside), "in_collision");
    let outside = Pose::new(-1.0, 4.0, 0.0);
    check(planner.plan(&checker, &mut rs, &outside, &g), "out_of_bounds");
    check(planner.plan(&checker, &mut rs, &s, &Pose::new(5.0, 11.0, 0.0)), "out_of_bounds");
    let nan = Pose { x: f64::NAN, y: 1.0, theta: 0.0 };
    let e = check(planner.plan(&checker, &mut rs, &nan, &g), "non_finite_pose");
    assert!(matches!(e, PlanError::NonFinitePose { which: "start", field: "x", .. }));
    let e = check(
        planner.plan(&checker, &mut rs, &s, &Pose { x: 1.0, y: 1.0, theta: f64::INFINITY }),
        "non_finite_pose",
    );
    assert!(matches!(e, PlanError::NonFinitePose { which: "goal", field: "theta", .. }));
    // A cost-to-go for another car.
    let e = check(planner.plan(&checker, &mut RsCost::new(2.0).unwrap(), &s, &g), "rho_mismatch");
    assert!(matches!(e, PlanError::RhoMismatch { cost_rho: 2.0, planner_rho: 1.0, .. }));
    // A collision checker for another car: refused before anything is planned.
    let checker3 = CollisionChecker::new(&p.workspace, 3.0).unwrap();
    let e = check(planner.plan(&checker3, &mut rs, &s, &g), "checker_rho_mismatch");
    assert!(matches!(e, PlanError::CheckerRhoMismatch { checker_rho: 3.0, planner_rho: 1.0 }));
    // Every cost NaN: nothing is feasible.
    check(planner.plan(&checker, &mut Broken, &s, &g), "no_feasible_control");
    // A local minimum far from the goal: the car circles it until the stall guard fires.
    let e = check(planner.plan(&checker, &mut Attractor([1.0, 8.0]), &s, &g), "stalled");
    assert!(e.steps().unwrap() >= 100);
    // Too few steps.
    let mut capped = Planner::new(PlannerConfig { max_steps: 3, ..no_expand }, rho).unwrap();
    let e = check(capped.plan(&checker, &mut rs, &s, &g), "step_cap");
    assert_eq!(e.steps(), Some(3));
    // The failure record keeps the reason.
    let reason = e.to_string();
    let r = plan_result(&p, "c2g", &Err(e), 0.5);
    assert!(!r.success);
    assert_eq!(r.failure, Some(reason));
    assert_eq!(r.planning_time_s, 0.5);
}

#[test]
fn a_boxed_in_car_has_no_feasible_control() {
    // A point car in a corridor 0.2 m wide and 0.3 m long: every step of 0.25 m or more
    // either leaves the corridor or hits its end walls.
    let ws = workspace(
        r#"{"name": "pocket", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
            "obstacles": [{"type": "box", "min": [0, 0], "max": [10, 4.9]},
                          {"type": "box", "min": [0, 5.1], "max": [10, 10]},
                          {"type": "box", "min": [0, 4.8], "max": [4.85, 5.2]},
                          {"type": "box", "min": [5.15, 4.8], "max": [10, 5.2]}]}"#,
    );
    let checker = CollisionChecker::new(&ws, 1.0).unwrap();
    let mut planner = Planner::new(PlannerConfig::default(), 1.0).unwrap();
    let e = planner
        .plan(
            &checker,
            &mut EuclideanCost::new(),
            &Pose::new(5.0, 5.0, 0.0),
            &Pose::new(5.0, 5.0, 1.0),
        )
        .unwrap_err();
    assert!(matches!(e, PlanError::NoFeasibleControl { step: 0, candidates: 36, .. }), "{e}");
}

#[test]
fn shuttling_in_a_corridor_is_an_oscillation() {
    // A corridor 4 mm wide and 1 m long: only straight steps fit, so the car can only
    // shuttle back and forth around the attractor until a cell has been entered too often.
    let ws = workspace(
        r#"{"name": "corridor", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
            "obstacles": [{"type": "box", "min": [0, 0], "max": [10, 4.998]},
                          {"type": "box", "min": [0, 5.002], "max": [10, 10]},
                          {"type": "box", "min": [0, 4.9], "max": [4.5, 5.1]},
                          {"type": "box", "min": [5.5, 4.9], "max": [10, 5.1]}]}"#,
    );
    let checker = CollisionChecker::new(&ws, 1.0).unwrap();
    let config = PlannerConfig { expand_every: 0, ..PlannerConfig::default() };
    let mut planner = Planner::new(config, 1.0).unwrap();
    let (s, g) = (Pose::new(5.0, 5.0, 0.0), Pose::new(5.25, 5.0, std::f64::consts::PI));
    let e = planner.plan(&checker, &mut Attractor([5.1, 5.0]), &s, &g).unwrap_err();
    assert!(matches!(e, PlanError::Oscillation { visits: 4, limit: 3, .. }), "{e}");
}

#[test]
#[cfg(feature = "network")]
fn network_cost_plans_and_refuses_another_rho() {
    use planner::NetworkCost;
    // A small untrained network: enough to exercise the network path end to end.
    let cfg = hof_net::ModelConfig {
        width: 16,
        point_layers: vec![16, 16],
        global_layers: vec![],
        points_per_cloud: 64,
        ..hof_net::ModelConfig::default()
    };
    let model = hof_net::Model::init(&cfg, 1).unwrap();
    let p = problem(OPEN10);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut net = NetworkCost::new(&model, &p.workspace, p.rho).unwrap();
    assert_eq!(net.function().width(), 16);
    let mut planner = Planner::new(PlannerConfig::default(), p.rho).unwrap();
    // The direct RS path is free in open10: the first analytic expansion finishes.
    let t = planner.plan(&checker, &mut net, &p.start, &p.goal).unwrap();
    check_trajectory(&t, &checker, &p.start, &p.goal);
    assert_eq!(t.steps, 0);
    // Without expansion the car follows the untrained network; whatever happens is either a
    // valid trajectory or a typed failure.
    let mut greedy =
        Planner::new(PlannerConfig { expand_every: 0, ..Default::default() }, p.rho).unwrap();
    let mut floored = Floored::new(net, p.rho).unwrap();
    match greedy.plan(&checker, &mut floored, &p.start, &p.goal) {
        Ok(t) => check_trajectory(&t, &checker, &p.start, &p.goal),
        Err(e) => assert!(e.steps().is_some(), "{e}"),
    }
    // A model trained for ρ = 2 refuses a car with ρ = 1.
    let dir = std::env::temp_dir().join(format!("planner-it-model-{}", std::process::id()));
    model.save(&dir).unwrap();
    let sidecar = dir.join(hof_net::SIDECAR_FILE);
    let text = std::fs::read_to_string(&sidecar).unwrap();
    assert!(text.contains("rho: None"), "{text}");
    std::fs::write(&sidecar, text.replace("rho: None", "rho: Some(2.0)")).unwrap();
    let trained_for_2 = hof_net::Model::load(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let e = NetworkCost::new(&trained_for_2, &p.workspace, 1.0).unwrap_err();
    assert!(matches!(e, PlanError::RhoMismatch { cost_rho: 2.0, planner_rho: 1.0, .. }), "{e}");
}

#[test]
#[cfg(feature = "network")]
fn skipping_activation_zeros_leaves_every_step_of_a_greedy_descent_the_same() {
    use planner::NetworkCost;
    // An untrained W = 64 network with the geodesic inputs and the lower-bound head, floored,
    // greedy on boxes5: its sparse and dense kernels must choose the same control at every
    // step and end the same way.
    let cfg = hof_net::ModelConfig {
        width: 64,
        point_layers: vec![16, 32],
        global_layers: vec![],
        points_per_cloud: 64,
        head: hof_net::HeadKind::LowerBound,
        inputs: hof_net::Inputs::Geodesic { resolution: 0.5 },
        ..hof_net::ModelConfig::default()
    };
    let model = hof_net::Model::init(&cfg, 3).unwrap();
    let p = problem(world::BOXES5_JSON);
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let fast = model.function(&p.workspace, p.rho).unwrap();
    let mut dense = fast.clone();
    dense.set_skip_zeros(false);
    let mut results = Vec::new();
    for f in [fast, dense] {
        let mut cost = Floored::new(NetworkCost::from_function(f, p.rho), p.rho).unwrap();
        let mut planner =
            Planner::new(PlannerConfig { expand_every: 0, ..Default::default() }, p.rho).unwrap();
        // Everything but the wall-clock planning time.
        let r = planner.plan(&checker, &mut cost, &p.start, &p.goal).map(|t| {
            format!("{:?}", (&t.arcs, t.length(), t.steps, t.cost_evaluations, &t.finish))
        });
        results.push(format!("{r:?}"));
    }
    assert!(results[0].len() > 100, "{}", results[0]);
    assert_eq!(results[0], results[1]);
}

#[test]
fn floored_costs_are_the_max_of_both() {
    let rho = 1.0;
    let rs_dist = ReedsShepp::new(rho).unwrap();
    let mut floored = Floored::new(EuclideanCost::new(), rho).unwrap();
    let mut rs = RsCost::new(rho).unwrap();
    let mut attract = Floored::new(Attractor([0.0, 0.0]), rho).unwrap();
    let goal = Pose::new(3.0, 4.0, 0.5);
    floored.set_goal(&goal);
    rs.set_goal(&goal);
    attract.set_goal(&goal);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let qs: Vec<Pose> = (0..64)
        .map(|_| {
            Pose::new(
                rng.random_range(0.0..10.0),
                rng.random_range(0.0..10.0),
                rng.random_range(-3.0..3.0),
            )
        })
        .collect();
    let (mut a, mut b, mut c) = (vec![0.0; 64], vec![0.0; 64], vec![0.0; 64]);
    floored.costs(&qs, &mut a);
    rs.costs(&qs, &mut b);
    attract.costs(&qs, &mut c);
    for i in 0..64 {
        // RS is never below Euclidean, so flooring Euclidean by RS gives RS.
        assert_eq!(a[i], b[i]);
        assert!((b[i] - rs_dist.distance(&qs[i], &goal).unwrap()).abs() < 1e-12);
        // The attractor's costs are above 100, beyond every RS distance here.
        assert!(c[i] >= 100.0 && c[i] >= b[i]);
    }
    assert_eq!(floored.name(), "floored(euclid)");
    // Flooring a cost-to-go built for another ρ is refused.
    let e = Floored::new(RsCost::new(2.0).unwrap(), 1.0).unwrap_err();
    assert!(matches!(e, PlanError::RhoMismatch { .. }));
}

#[test]
fn config_checks_name_the_field() {
    let bad: Vec<(PlannerConfig, &str)> = vec![
        (PlannerConfig { curvature_levels: 4, ..Default::default() }, "curvature_levels"),
        (PlannerConfig { curvature_levels: 1, ..Default::default() }, "curvature_levels"),
        (PlannerConfig { step_lengths_rho: vec![], ..Default::default() }, "step_lengths_rho"),
        (
            PlannerConfig { step_lengths_rho: vec![0.5, -0.1], ..Default::default() },
            "step_lengths_rho",
        ),
        (
            PlannerConfig { step_lengths_rho: vec![f64::NAN], ..Default::default() },
            "step_lengths_rho",
        ),
        (PlannerConfig { stop_cost_rho: 0.0, ..Default::default() }, "stop_cost_rho"),
        (
            PlannerConfig { stop_heading_rad: f64::INFINITY, ..Default::default() },
            "stop_heading_rad",
        ),
        (PlannerConfig { max_steps: 0, ..Default::default() }, "max_steps"),
        (PlannerConfig { revisit_penalty_rho: -1.0, ..Default::default() }, "revisit_penalty_rho"),
        (PlannerConfig { revisit_heading_bins: 0, ..Default::default() }, "revisit_heading_bins"),
        (PlannerConfig { max_revisits: 0, ..Default::default() }, "max_revisits"),
        (PlannerConfig { sample_step_rho: 0.0, ..Default::default() }, "sample_step_rho"),
    ];
    for (config, field) in bad {
        match Planner::new(config, 1.0) {
            Err(PlanError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidConfig, got {other:?}"),
        }
    }
    assert!(matches!(
        Planner::new(PlannerConfig::default(), 0.0),
        Err(PlanError::InvalidRadius { .. })
    ));
    assert!(matches!(
        Planner::new(PlannerConfig::default(), f64::NAN),
        Err(PlanError::InvalidRadius { .. })
    ));
    // The default has K = 9 × 2 × 2 controls with exact straight and full-lock curvatures.
    let planner = Planner::new(PlannerConfig::default(), 2.0).unwrap();
    assert_eq!(planner.controls().len(), 36);
    assert_eq!(planner.config().controls_per_step(), 36);
    assert!(planner.controls().iter().any(|u| u.curvature == 0.0));
    assert!(planner.controls().iter().any(|u| u.curvature == 0.5));
    assert!(planner.controls().iter().any(|u| u.curvature == -0.5 && u.length == -0.5));
    // serde: defaults fill omitted fields, unknown fields are refused.
    let c: PlannerConfig = serde_json::from_str(r#"{"max_steps": 10}"#).unwrap();
    assert_eq!(c, PlannerConfig { max_steps: 10, ..Default::default() });
    assert!(serde_json::from_str::<PlannerConfig>(r#"{"max_step": 10}"#).is_err());
}

/// `RsCost::costs` (the batched Reeds-Shepp query) gives bit-for-bit `distance` of each
/// configuration, and infinity for one that `distance` rejects.
#[test]
fn rs_costs_are_bit_identical_to_distance() {
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    for rho in [0.5, 1.0, 2.5] {
        let goal = Pose::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0), 0.3);
        let mut qs: Vec<Pose> = (0..203)
            .map(|_| {
                Pose::new(
                    rng.random_range(-12.0..12.0),
                    rng.random_range(-12.0..12.0),
                    rng.random_range(-3.2..3.2),
                )
            })
            .collect();
        qs[7] = goal;
        qs[101].x = f64::NAN;
        let mut cost = RsCost::new(rho).unwrap();
        cost.set_goal(&goal);
        let mut out = vec![0.0; qs.len()];
        cost.costs(&qs, &mut out);
        let rs = ReedsShepp::new(rho).unwrap();
        for (q, c) in qs.iter().zip(&out) {
            let one = rs.distance(q, &goal).unwrap_or(f64::INFINITY);
            assert_eq!(c.to_bits(), one.to_bits(), "{q:?}: {c} vs {one}");
        }
        assert_eq!(out[101], f64::INFINITY);
    }
}
