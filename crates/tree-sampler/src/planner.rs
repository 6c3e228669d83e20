//! RRT and RRT* with Reeds-Shepp steering: configurations, budgets, the anytime record of
//! the best cost against time, and the solution path.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Gear, Pose, ReedsShepp, RsPath};
use serde::{Deserialize, Serialize};
use std::time::Instant;
use world::{Bounds, CollisionChecker};

use crate::TreeError;
use crate::grow::{Grower, Neighbours, REWIRE_EPS, uniform_pose};

/// When a planner stops: after `time_limit_s` seconds, after `max_iterations` iterations,
/// or at whichever comes first when both are set. At least one must be set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Budget {
    /// Wall-clock limit in seconds. Default `Some(1.0)`.
    pub time_limit_s: Option<f64>,
    /// Iteration limit (one iteration = one sample, whether or not it adds a vertex, as in
    /// OMPL). Default `None`. Set it, and leave the time unset, for a run that is
    /// reproducible bit for bit.
    pub max_iterations: Option<u64>,
}

impl Default for Budget {
    fn default() -> Budget {
        Budget { time_limit_s: Some(1.0), max_iterations: None }
    }
}

impl Budget {
    /// A pure iteration budget (deterministic).
    #[must_use]
    pub fn iterations(n: u64) -> Budget {
        Budget { time_limit_s: None, max_iterations: Some(n) }
    }

    /// A pure time budget.
    #[must_use]
    pub fn seconds(s: f64) -> Budget {
        Budget { time_limit_s: Some(s), max_iterations: None }
    }

    fn validate(&self) -> Result<(), TreeError> {
        match (self.time_limit_s, self.max_iterations) {
            (None, None) => {
                Err(TreeError::config("budget", "none", "set time_limit_s, max_iterations or both"))
            }
            (Some(t), _) if !(t.is_finite() && t > 0.0) => {
                Err(TreeError::config("budget.time_limit_s", t, "must be finite and > 0"))
            }
            (_, Some(0)) => Err(TreeError::config("budget.max_iterations", 0, "must be > 0")),
            _ => Ok(()),
        }
    }

    fn exhausted(&self, iterations: u64, start: &Instant) -> bool {
        if self.max_iterations.is_some_and(|n| iterations >= n) {
            return true;
        }
        self.time_limit_s.is_some_and(|t| start.elapsed().as_secs_f64() >= t)
    }
}

fn check_probability(field: &'static str, p: f64) -> Result<(), TreeError> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(TreeError::config(field, p, "must lie in [0, 1]"))
    }
}

fn check_positive(field: &'static str, v: f64) -> Result<(), TreeError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(TreeError::config(field, v, "must be finite and > 0"))
    }
}

/// Settings of [`Rrt`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RrtConfig {
    /// Longest Reeds-Shepp arc length one extension adds, metres. Default 2.0.
    pub max_extension: f64,
    /// Probability of steering towards the goal instead of a uniform sample. Default 0.03.
    pub goal_bias: f64,
    /// A new vertex within this Reeds-Shepp length of the goal tries to reach it with one
    /// collision-free RS curve, metres. Default 3.0.
    pub goal_connect_radius: f64,
    /// Stop at the first solution, as classic RRT does. Default true.
    pub stop_at_first_solution: bool,
    /// When to stop. Default: 1 s.
    pub budget: Budget,
}

impl Default for RrtConfig {
    fn default() -> RrtConfig {
        RrtConfig {
            max_extension: 2.0,
            goal_bias: 0.03,
            goal_connect_radius: 3.0,
            stop_at_first_solution: true,
            budget: Budget::default(),
        }
    }
}

impl RrtConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), TreeError> {
        check_positive("max_extension", self.max_extension)?;
        check_probability("goal_bias", self.goal_bias)?;
        if !(self.goal_connect_radius.is_finite() && self.goal_connect_radius >= 0.0) {
            return Err(TreeError::config(
                "goal_connect_radius",
                self.goal_connect_radius,
                "must be finite and >= 0",
            ));
        }
        self.budget.validate()
    }
}

/// Settings of [`RrtStar`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RrtStarConfig {
    /// Longest Reeds-Shepp arc length one extension adds, metres. Default 2.0.
    pub max_extension: f64,
    /// Probability of steering towards the goal instead of a uniform sample. Default 0.03.
    pub goal_bias: f64,
    /// A new vertex within this Reeds-Shepp length of the goal tries to reach it with one
    /// collision-free RS curve, metres. Default 3.0.
    pub goal_connect_radius: f64,
    /// The neighbourhood of choose-parent and rewire. Default: the shrinking ball with
    /// Karaman and Frazzoli's γ* (`ScaledRadius { factor: 1.0 }`).
    pub neighbours: Neighbours,
    /// When to stop. Default: 1 s.
    pub budget: Budget,
}

impl Default for RrtStarConfig {
    fn default() -> RrtStarConfig {
        RrtStarConfig {
            max_extension: 2.0,
            goal_bias: 0.03,
            goal_connect_radius: 3.0,
            neighbours: Neighbours::default(),
            budget: Budget::default(),
        }
    }
}

impl RrtStarConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), TreeError> {
        check_positive("max_extension", self.max_extension)?;
        check_probability("goal_bias", self.goal_bias)?;
        if !(self.goal_connect_radius.is_finite() && self.goal_connect_radius >= 0.0) {
            return Err(TreeError::config(
                "goal_connect_radius",
                self.goal_connect_radius,
                "must be finite and >= 0",
            ));
        }
        self.neighbours.validate()?;
        self.budget.validate()
    }
}

/// One point of the anytime record: the best cost known after `time_s` seconds and
/// `iterations` iterations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostSample {
    /// Seconds since planning started.
    pub time_s: f64,
    /// Iterations done by then.
    pub iterations: u64,
    /// Length of the best solution by then.
    pub cost: f64,
}

/// A collision-free path from start to goal: the tree vertices it passes and the exact RS
/// curve between each consecutive pair.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Start, the tree vertices on the way, goal.
    pub poses: Vec<Pose>,
    /// `edges[i]` drives from `poses[i]` to `poses[i + 1]`.
    pub edges: Vec<RsPath>,
    /// Total length, metres (sum of the edge lengths; [`Solution::length`]).
    length: f64,
}

impl Solution {
    /// Total length, metres: the sum of the edge lengths (a method, as on `RsPath` and
    /// `planner::Trajectory`).
    #[must_use]
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Poses along the whole path about every `step` metres (each edge sampled by
    /// `RsPath::sample`, the junctions kept once).
    #[must_use]
    pub fn waypoints(&self, step: f64) -> Vec<Pose> {
        let mut out: Vec<Pose> = Vec::new();
        for (edge, start) in self.edges.iter().zip(&self.poses) {
            for s in edge.sample(start, step) {
                let dup = out.last().is_some_and(|l| {
                    l.distance(&s.pose) < 1e-12 && (l.theta - s.pose.theta).abs() < 1e-12
                });
                if !dup {
                    out.push(s.pose);
                }
            }
        }
        if out.is_empty() {
            out.extend(self.poses.first().copied());
        }
        out
    }

    /// Number of changes between forward and reverse along the whole path.
    #[must_use]
    pub fn gear_switches(&self) -> usize {
        let mut last: Option<Gear> = None;
        let mut n = 0;
        for seg in self.edges.iter().flat_map(|e| e.segments().iter()) {
            if seg.length.abs() < 1e-12 {
                continue;
            }
            let g = seg.gear();
            if last.is_some_and(|l| l != g) {
                n += 1;
            }
            last = Some(g);
        }
        n
    }
}

/// What one planning run did.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// The best path found, if any.
    pub solution: Option<Solution>,
    /// Iterations done (samples drawn).
    pub iterations: u64,
    /// Wall-clock seconds spent.
    pub elapsed_s: f64,
    /// Vertices in the final tree.
    pub vertices: usize,
    /// Successful rewires (0 for RRT).
    pub rewires: u64,
    /// Every improvement of the best cost, in time order; the first entry is the first
    /// solution.
    pub history: Vec<CostSample>,
}

impl PlanOutcome {
    /// The first solution found, if any.
    #[must_use]
    pub fn first_solution(&self) -> Option<CostSample> {
        self.history.first().copied()
    }

    /// The best cost known at `time_s` seconds (`None` if nothing was found by then).
    #[must_use]
    pub fn cost_at(&self, time_s: f64) -> Option<f64> {
        self.history.iter().take_while(|c| c.time_s <= time_s).last().map(|c| c.cost)
    }

    /// Iterations per second over the whole run.
    #[must_use]
    pub fn iterations_per_s(&self) -> f64 {
        if self.elapsed_s > 0.0 { self.iterations as f64 / self.elapsed_s } else { 0.0 }
    }

    /// The one JSON result record of this run (`world::PlanResult`), with waypoints every
    /// `waypoint_step` metres and the run's own `elapsed_s` as its planning time. A run that
    /// found nothing is a failure "no solution within the budget". The one conversion of the
    /// project: `cargo xtask plan` and eval both use it.
    #[must_use]
    pub fn to_plan_result(
        &self,
        problem: &str,
        planner: &str,
        waypoint_step: f64,
    ) -> world::PlanResult {
        let sol = self.solution.as_ref();
        world::PlanResult {
            problem: problem.to_owned(),
            planner: planner.to_owned(),
            success: sol.is_some(),
            length: sol.map(|s| s.length),
            planning_time_s: self.elapsed_s,
            iterations: self.iterations,
            waypoints: sol.map_or_else(Vec::new, |s| {
                s.waypoints(waypoint_step).iter().map(|p| [p.x, p.y, p.theta]).collect()
            }),
            failure: sol.is_none().then(|| "no solution within the budget".to_owned()),
            failure_kind: sol.is_none().then_some(world::FailureKind::NoSolution),
            gear_switches: sol.and_then(|s| u32::try_from(s.gear_switches()).ok()),
        }
    }
}

/// Tracks the vertices that reach the goal with one collision-free RS curve.
struct GoalLinks {
    goal: Pose,
    radius: f64,
    links: Vec<(usize, f64)>,
    best: Option<(usize, f64)>,
}

impl GoalLinks {
    fn best_cost(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |b| b.1)
    }

    /// Tries to link vertex `v`; true when the best cost improved.
    fn try_link(&mut self, g: &Grower<'_>, v: usize) -> Result<bool, TreeError> {
        let Some(p) = g.tree.pose(v) else { return Ok(false) };
        let cost = g.tree.cost(v);
        let lb = p.distance(&self.goal);
        if lb > self.radius || cost + lb >= self.best_cost() - REWIRE_EPS {
            return Ok(false);
        }
        let d = g.rs.distance(&p, &self.goal)?;
        if d > self.radius || cost + d >= self.best_cost() - REWIRE_EPS {
            return Ok(false);
        }
        let path = g.rs.shortest_path(&p, &self.goal)?;
        if !g.checker.path_free(&p, &path) {
            return Ok(false);
        }
        self.links.push((v, path.length()));
        self.best = Some((v, cost + path.length()));
        Ok(true)
    }

    /// Re-evaluates the best link after rewiring lowered vertex costs; true if it improved.
    fn refresh(&mut self, g: &Grower<'_>) -> bool {
        let before = self.best_cost();
        for &(v, d) in &self.links {
            let c = g.tree.cost(v) + d;
            if c < self.best_cost() {
                self.best = Some((v, c));
            }
        }
        self.best_cost() < before
    }
}

/// Builds the solution through vertex `v`, re-deriving each edge as the (deterministic)
/// shortest RS path between its ends and re-checking it.
fn extract(g: &Grower<'_>, v: usize, goal: &Pose) -> Result<Solution, TreeError> {
    let mut poses: Vec<Pose> =
        g.tree.branch(v).into_iter().filter_map(|i| g.tree.pose(i)).collect();
    poses.push(*goal);
    let mut edges = Vec::with_capacity(poses.len().saturating_sub(1));
    let mut length = 0.0;
    for w in poses.windows(2) {
        let [a, b] = w else { continue };
        let path = g.rs.shortest_path(a, b)?;
        if !g.checker.path_free(a, &path) {
            return Err(TreeError::Inconsistent {
                reason: format!("tree edge from {a:?} to {b:?} fails its collision re-check"),
            });
        }
        length += path.length();
        edges.push(path);
    }
    Ok(Solution { poses, edges, length })
}

fn check_endpoints(checker: &CollisionChecker, start: &Pose, goal: &Pose) -> Result<(), TreeError> {
    for (which, p) in [("start", start), ("goal", goal)] {
        p.check_finite()?;
        if !checker.pose_free(p) {
            return Err(TreeError::PoseNotFree { which, x: p.x, y: p.y, theta: p.theta });
        }
    }
    Ok(())
}

/// RRT with Reeds-Shepp steering: nearest vertex by exact RS length (grid index, no linear
/// scan), extension truncated at `max_extension`, every edge checked as a whole RS curve.
#[derive(Debug, Clone)]
pub struct Rrt<'a> {
    cfg: RrtConfig,
    checker: &'a CollisionChecker,
    bounds: Bounds,
    rs: ReedsShepp,
}

impl<'a> Rrt<'a> {
    /// A planner over `checker`'s workspace: it samples inside the checker's bounds and
    /// steers with the checker's turning radius.
    pub fn new(cfg: RrtConfig, checker: &'a CollisionChecker) -> Result<Rrt<'a>, TreeError> {
        cfg.validate()?;
        Ok(Rrt { cfg, checker, bounds: *checker.bounds(), rs: ReedsShepp::new(checker.rho())? })
    }

    /// The configuration in use.
    #[must_use]
    pub fn config(&self) -> &RrtConfig {
        &self.cfg
    }

    /// Plans from `start` to `goal`; the same seed and an iteration budget give the same
    /// result bit for bit.
    pub fn plan(&self, start: &Pose, goal: &Pose, seed: u64) -> Result<PlanOutcome, TreeError> {
        check_endpoints(self.checker, start, goal)?;
        let t0 = Instant::now();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut g = Grower::new(&self.rs, self.checker, &self.bounds, *start);
        let mut links = GoalLinks {
            goal: *goal,
            radius: self.cfg.goal_connect_radius,
            links: Vec::new(),
            best: None,
        };
        let mut history = Vec::new();
        let mut iterations = 0u64;
        if links.try_link(&g, 0)? {
            history.push(CostSample {
                time_s: t0.elapsed().as_secs_f64(),
                iterations,
                cost: links.best_cost(),
            });
        }
        let done = |links: &GoalLinks, iterations| {
            (self.cfg.stop_at_first_solution && links.best.is_some())
                || self.cfg.budget.exhausted(iterations, &t0)
        };
        while !done(&links, iterations) {
            iterations += 1;
            let sample = if rng.random::<f64>() < self.cfg.goal_bias {
                *goal
            } else {
                uniform_pose(&self.bounds, &mut rng)
            };
            if let Some(v) = g.extend_rrt(&sample, self.cfg.max_extension)?
                && links.try_link(&g, v)?
            {
                history.push(CostSample {
                    time_s: t0.elapsed().as_secs_f64(),
                    iterations,
                    cost: links.best_cost(),
                });
            }
        }
        let solution = match links.best {
            Some((v, _)) => Some(extract(&g, v, goal)?),
            None => None,
        };
        Ok(PlanOutcome {
            solution,
            iterations,
            elapsed_s: t0.elapsed().as_secs_f64(),
            vertices: g.tree.len(),
            rewires: 0,
            history,
        })
    }
}

/// RRT* with Reeds-Shepp steering and cost = RS length: k-nearest (or shrinking-ball)
/// neighbourhoods from the grid index, choose-parent with lazy collision checks in cost
/// order, rewiring that checks only the edges that would lower a cost.
#[derive(Debug, Clone)]
pub struct RrtStar<'a> {
    cfg: RrtStarConfig,
    checker: &'a CollisionChecker,
    bounds: Bounds,
    rs: ReedsShepp,
}

impl<'a> RrtStar<'a> {
    /// A planner over `checker`'s workspace: it samples inside the checker's bounds and
    /// steers with the checker's turning radius.
    pub fn new(
        cfg: RrtStarConfig,
        checker: &'a CollisionChecker,
    ) -> Result<RrtStar<'a>, TreeError> {
        cfg.validate()?;
        Ok(RrtStar { cfg, checker, bounds: *checker.bounds(), rs: ReedsShepp::new(checker.rho())? })
    }

    /// The configuration in use.
    #[must_use]
    pub fn config(&self) -> &RrtStarConfig {
        &self.cfg
    }

    /// Plans from `start` to `goal` until the budget is spent, keeping the best cost against
    /// time; the same seed and an iteration budget give the same result bit for bit.
    pub fn plan(&self, start: &Pose, goal: &Pose, seed: u64) -> Result<PlanOutcome, TreeError> {
        check_endpoints(self.checker, start, goal)?;
        let t0 = Instant::now();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut g = Grower::new(&self.rs, self.checker, &self.bounds, *start);
        let mut links = GoalLinks {
            goal: *goal,
            radius: self.cfg.goal_connect_radius,
            links: Vec::new(),
            best: None,
        };
        let mut history = Vec::new();
        let mut iterations = 0u64;
        if links.try_link(&g, 0)? {
            history.push(CostSample {
                time_s: t0.elapsed().as_secs_f64(),
                iterations,
                cost: links.best_cost(),
            });
        }
        while !self.cfg.budget.exhausted(iterations, &t0) {
            iterations += 1;
            let sample = if rng.random::<f64>() < self.cfg.goal_bias {
                *goal
            } else {
                uniform_pose(&self.bounds, &mut rng)
            };
            let rewires_before = g.rewires;
            let Some(v) =
                g.extend_star(&sample, self.cfg.max_extension, &self.cfg.neighbours, 1)?
            else {
                continue;
            };
            let mut improved = g.rewires != rewires_before && links.refresh(&g);
            improved |= links.try_link(&g, v)?;
            if improved {
                history.push(CostSample {
                    time_s: t0.elapsed().as_secs_f64(),
                    iterations,
                    cost: links.best_cost(),
                });
            }
        }
        let solution = match links.best {
            Some((v, _)) => Some(extract(&g, v, goal)?),
            None => None,
        };
        Ok(PlanOutcome {
            solution,
            iterations,
            elapsed_s: t0.elapsed().as_secs_f64(),
            vertices: g.tree.len(),
            rewires: g.rewires,
            history,
        })
    }
}
