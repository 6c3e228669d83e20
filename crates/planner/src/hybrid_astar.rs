//! Hybrid A* (Dolgov, Thrun, Montemerlo, Diebel 2008/2010): the classical planner for a
//! car-like robot, on the project's parts — the control lattice, node and open list of the
//! c2g search (`lattice`), world's exact collision checks, the exact Reeds-Shepp shot — with
//! the classical heuristic (`ClassicalHeuristic`) or any other `CostToGo` as its heuristic.

use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use rs_curves::{Pose, ReedsShepp, RsPath, advance};
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, Problem};

use crate::heuristic::{ClassicalHeuristic, HeuristicConfig};
use crate::lattice::{Cell, Node, Open, cell, chain, controls};
use crate::planner::validate_pose;
use crate::trajectory::{Arc, Finish, Trajectory, heading_error, rs_arcs};
use crate::{Control, CostToGo, PlanError};

/// Upper bound of `HybridAStarConfig::max_expansions`: each expansion can store up to K
/// nodes, so this bounds the search's memory.
const MAX_EXPANSIONS: usize = 10_000_000;

/// Settings of Hybrid A*. Lengths are in units of the turning radius ρ and penalties are
/// added to the cost g the search minimises, never to the length reported; every field has
/// a documented default and serde rejects unknown ones.
///
/// The cost of driving a control of signed length L at curvature κ after a control at κ′ is
/// `|L| · (1 + steering_penalty · |κρ|) · (reverse_penalty if L < 0, else 1)`
/// `+ gear_change_penalty_rho · ρ` (where the gear changes)
/// `+ steering_change_penalty_rho · ρ · |κρ − κ′ρ|`; the start has no previous control.
/// Every term is at least the length, so the Reeds-Shepp distance stays a lower bound.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HybridAStarConfig {
    /// Steering curvatures of the motion primitives, evenly spaced over `[-1/ρ, 1/ρ]`; odd
    /// and at least 3, at most 101. Default 5 (full lock, half lock and straight).
    pub curvature_levels: usize,
    /// Arc length of a motion primitive, in units of ρ, in `(0, 10]`; it should exceed the
    /// cell diagonal so that a child leaves its parent's cell. Default 0.5.
    pub step_length_rho: f64,
    /// Whether reverse primitives are expanded too (a Reeds-Shepp car). Default true.
    pub reverse: bool,
    /// Side of the closed cells in x and y, in units of ρ; finite and > 0. Default 0.25.
    pub cell_rho: f64,
    /// Heading bins of the closed cells over a full turn, 1 to 3600. Default 72 (5°).
    pub heading_bins: u32,
    /// Factor on the length driven in reverse, finite and >= 1. Default 1.5.
    pub reverse_penalty: f64,
    /// Cost added at every change between forward and reverse, in units of ρ; finite and
    /// >= 0. Default 1.0.
    pub gear_change_penalty_rho: f64,
    /// Extra cost per unit length at full lock (linear in |κρ|), as a fraction; finite and
    /// >= 0. Default 0.05.
    pub steering_penalty: f64,
    /// Cost of a change of curvature between consecutive primitives, in units of ρ per
    /// unit of |Δκρ| (full left to full right is 2); finite and >= 0. Default 0.05.
    pub steering_change_penalty_rho: f64,
    /// Weight w of the heuristic in the priority `g + w · h`; finite and >= 1 (1 is A*).
    /// Default 1.0.
    pub heuristic_weight: f64,
    /// The classical heuristic's grid (used by `plan_problem`; `plan` takes any heuristic).
    pub heuristic: HeuristicConfig,
    /// Analytic expansion: at most this many expansions pass between two Reeds-Shepp
    /// shots to the goal, far from it; 1 to 1,000,000. Default 8.
    pub analytic_max_interval: usize,
    /// Analytic expansion: the shot interval is `ceil(h / (analytic_near_rho · ρ))`
    /// expansions, clamped to `[1, analytic_max_interval]`, with h the popped node's
    /// heuristic, so that within this distance of the goal every popped node shoots; finite
    /// and > 0. Default 2.0.
    pub analytic_near_rho: f64,
    /// Budget in node expansions, 1 to 10,000,000. Default 200,000.
    pub max_expansions: usize,
    /// Hard wall-clock limit of one `plan` call, s (the heuristic's per-goal precompute
    /// included); finite and > 0. Default 5.0.
    pub time_limit_s: f64,
    /// Spacing of the trajectory's dense samples, in units of ρ; finite and > 0.
    /// Default 0.05.
    pub sample_step_rho: f64,
    /// Reeds-Shepp shortcuts over the found trajectory, as the c2g planner's
    /// [`PlannerConfig::shortcut_checks`](crate::PlannerConfig::shortcut_checks) (a path
    /// smoother; the planners compare on the same footing): at most this many collision
    /// checks per waypoint, 0 keeping the trajectory as searched; at most 1,024.
    /// Default 64.
    pub shortcut_checks: usize,
    /// Where the shortcuts may leave the trajectory besides the poses where arcs meet, as
    /// the c2g planner's
    /// [`PlannerConfig::shortcut_spacing_rho`](crate::PlannerConfig::shortcut_spacing_rho):
    /// 0 or in [0.05, 100]. Default 0.5.
    pub shortcut_spacing_rho: f64,
}

impl Default for HybridAStarConfig {
    fn default() -> Self {
        HybridAStarConfig {
            curvature_levels: 5,
            step_length_rho: 0.5,
            reverse: true,
            cell_rho: 0.25,
            heading_bins: 72,
            reverse_penalty: 1.5,
            gear_change_penalty_rho: 1.0,
            steering_penalty: 0.05,
            steering_change_penalty_rho: 0.05,
            heuristic_weight: 1.0,
            heuristic: HeuristicConfig::default(),
            analytic_max_interval: 8,
            analytic_near_rho: 2.0,
            max_expansions: 200_000,
            time_limit_s: 5.0,
            sample_step_rho: 0.05,
            shortcut_checks: 64,
            shortcut_spacing_rho: 0.5,
        }
    }
}

impl HybridAStarConfig {
    /// Checks every field, naming the first one out of range.
    pub fn validate(&self) -> Result<(), PlanError> {
        fn bad(field: &'static str, value: impl ToString, reason: &'static str) -> PlanError {
            PlanError::InvalidConfig { field, value: value.to_string(), reason }
        }
        crate::trajectory::validate_shortcuts(self.shortcut_checks, self.shortcut_spacing_rho)?;
        let c = self.curvature_levels;
        if c < 3 || c.is_multiple_of(2) || c > 101 {
            return Err(bad("curvature_levels", c, "must be odd and in 3..=101"));
        }
        let l = self.step_length_rho;
        if !(l.is_finite() && l > 0.0 && l <= 10.0) {
            return Err(bad("step_length_rho", l, "must be in (0, 10]"));
        }
        for (field, v) in [
            ("cell_rho", self.cell_rho),
            ("analytic_near_rho", self.analytic_near_rho),
            ("time_limit_s", self.time_limit_s),
            ("sample_step_rho", self.sample_step_rho),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v, "must be finite and > 0"));
            }
        }
        for (field, v) in
            [("reverse_penalty", self.reverse_penalty), ("heuristic_weight", self.heuristic_weight)]
        {
            if !(v.is_finite() && v >= 1.0) {
                return Err(bad(field, v, "must be finite and >= 1"));
            }
        }
        for (field, v) in [
            ("gear_change_penalty_rho", self.gear_change_penalty_rho),
            ("steering_penalty", self.steering_penalty),
            ("steering_change_penalty_rho", self.steering_change_penalty_rho),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(field, v, "must be finite and >= 0"));
            }
        }
        if self.heading_bins == 0 || self.heading_bins > 3600 {
            return Err(bad("heading_bins", self.heading_bins, "must be in 1..=3600"));
        }
        if self.analytic_max_interval == 0 || self.analytic_max_interval > 1_000_000 {
            return Err(bad(
                "analytic_max_interval",
                self.analytic_max_interval,
                "must be in 1..=1000000",
            ));
        }
        if self.max_expansions == 0 || self.max_expansions > MAX_EXPANSIONS {
            return Err(bad("max_expansions", self.max_expansions, "must be in 1..=10000000"));
        }
        self.heuristic.validate()
    }
}

/// Figures of the last `plan` call beyond what the `Trajectory` holds (also set when it
/// failed).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct HybridStats {
    /// Nodes expanded (popped and not skipped as closed or superseded).
    pub expansions: usize,
    /// Nodes created.
    pub nodes: usize,
    /// Reeds-Shepp shots tried (analytic expansions).
    pub shots: usize,
    /// Poses whose heuristic was evaluated.
    pub heuristic_evaluations: u64,
    /// Seconds of the heuristic's `set_goal` (the per-goal precompute: the classical
    /// heuristic's Dijkstra, or with `HeuristicConfig::deferred` only its field's reset).
    pub precompute_s: f64,
    /// Seconds of the whole call, precompute included.
    pub total_s: f64,
}

/// What a closed-cell table entry holds: the cell's best open node, or that it is closed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum CellState {
    Open(usize),
    Closed,
}

/// The Hybrid A* planner: holds its motion primitives and every buffer of the search, so
/// that later plans reuse their capacity; reuse one for many problems with the same ρ.
#[derive(Debug, Clone)]
pub struct HybridAStar {
    config: HybridAStarConfig,
    rho: f64,
    rs: ReedsShepp,
    controls: Vec<Control>,
    nodes: Vec<Node>,
    open: BinaryHeap<Open>,
    cells: HashMap<Cell, CellState>,
    /// Children of the node being expanded: pose, cost g, control.
    children: Vec<(Pose, f64, Control)>,
    child_poses: Vec<Pose>,
    child_h: Vec<f64>,
    arcs: Vec<Arc>,
    stats: HybridStats,
}

impl HybridAStar {
    /// A planner for a car of turning radius `rho`, after checking `config`.
    pub fn new(config: HybridAStarConfig, rho: f64) -> Result<HybridAStar, PlanError> {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(PlanError::InvalidRadius { rho });
        }
        config.validate()?;
        let rs = ReedsShepp::new(rho)?;
        let controls =
            controls(config.curvature_levels, &[config.step_length_rho * rho], config.reverse, rho);
        Ok(HybridAStar {
            rho,
            rs,
            children: Vec::with_capacity(controls.len()),
            child_poses: Vec::with_capacity(controls.len()),
            child_h: vec![0.0; controls.len()],
            controls,
            nodes: Vec::new(),
            open: BinaryHeap::new(),
            cells: HashMap::new(),
            arcs: Vec::new(),
            stats: HybridStats::default(),
            config,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &HybridAStarConfig {
        &self.config
    }

    /// The car's turning radius.
    #[must_use]
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The motion primitives expanded at every node (forward first).
    #[must_use]
    pub fn controls(&self) -> &[Control] {
        &self.controls
    }

    /// Figures of the last `plan` call.
    #[must_use]
    pub fn stats(&self) -> HybridStats {
        self.stats
    }

    /// Builds the collision checker and the classical heuristic (config `heuristic`) of
    /// `problem` and plans it: the per-workspace grid and the per-goal Dijkstra are both in
    /// the returned trajectory's `planning_time_s`. The problem's ρ must be the planner's.
    pub fn plan_problem(&mut self, problem: &Problem) -> Result<Trajectory, PlanError> {
        let t0 = Instant::now();
        if (problem.rho - self.rho).abs() > 1e-9 * self.rho.max(1.0) {
            return Err(PlanError::RhoMismatch {
                cost: format!("problem {}", problem.name),
                cost_rho: problem.rho,
                planner_rho: self.rho,
            });
        }
        let checker = CollisionChecker::new(&problem.workspace, self.rho)?;
        let mut heuristic =
            ClassicalHeuristic::new(&problem.workspace, self.rho, &self.config.heuristic)?;
        let mut t = self.plan(&checker, &mut heuristic, &problem.start, &problem.goal)?;
        t.planning_time_s = t0.elapsed().as_secs_f64();
        Ok(t)
    }

    /// Plans from `start` to `goal` in the workspace of `checker` with `heuristic` (the
    /// classical [`ClassicalHeuristic`], or any cost-to-go: a network, `RsCost`, a
    /// `MaxCost` of two).
    ///
    /// The trajectory is a chain of motion primitives, each checked with the exact
    /// `arc_free`, and an exact Reeds-Shepp shot to the goal checked with `path_free`: it
    /// always ends on the goal (`Finish::ReedsShepp`, or `Finish::AtStart` when start = goal).
    /// Its `search_expansions` counts the expanded nodes, `steps` the primitives driven,
    /// `cost_evaluations` the heuristic's evaluations, `planning_time_s` the whole call.
    ///
    /// Failures are typed: invalid or blocked start and goal, a heuristic for another ρ, a
    /// heuristic that is not finite at the start ([`PlanError::Unreachable`], at once:
    /// the classical heuristic's grid does not join start and goal), the expansion budget or
    /// an empty open list ([`PlanError::SearchExhausted`]), the wall-clock limit
    /// ([`PlanError::TimeLimit`]).
    pub fn plan<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        heuristic: &mut C,
        start: &Pose,
        goal: &Pose,
    ) -> Result<Trajectory, PlanError> {
        let t0 = Instant::now();
        self.stats = HybridStats::default();
        let step = self.config.sample_step_rho * self.rho;
        let outcome = self.search(checker, heuristic, start, goal, t0).and_then(|t| {
            let c = &self.config;
            t.shortcut(
                &self.rs,
                checker,
                c.shortcut_checks,
                c.shortcut_spacing_rho * self.rho,
                step,
            )
        });
        self.stats.nodes = self.nodes.len();
        self.stats.total_s = t0.elapsed().as_secs_f64();
        let mut t = outcome?;
        t.search_expansions = self.stats.expansions;
        t.cost_evaluations = self.stats.heuristic_evaluations;
        t.planning_time_s = self.stats.total_s;
        Ok(t)
    }

    fn search<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        heuristic: &mut C,
        start: &Pose,
        goal: &Pose,
        t0: Instant,
    ) -> Result<Trajectory, PlanError> {
        let start = validate_pose("start", start, checker)?;
        let goal = validate_pose("goal", goal, checker)?;
        if let Some(r) = heuristic.rho()
            && (r - self.rho).abs() > 1e-9 * self.rho.max(1.0)
        {
            return Err(PlanError::RhoMismatch {
                cost: heuristic.name().to_string(),
                cost_rho: r,
                planner_rho: self.rho,
            });
        }
        self.nodes.clear();
        self.open.clear();
        self.cells.clear();
        let sample_step = self.config.sample_step_rho * self.rho;
        if start.distance(&goal) <= 1e-9 * self.rho
            && heading_error(start.theta, goal.theta) <= 1e-9
        {
            let t = Trajectory::from_arcs(
                start,
                goal,
                self.rho,
                Vec::new(),
                sample_step,
                0,
                Finish::AtStart,
            );
            return Ok(t);
        }
        let tp = Instant::now();
        heuristic.set_goal(&goal);
        self.stats.precompute_s = tp.elapsed().as_secs_f64();
        let mut h0 = [f64::INFINITY];
        heuristic.costs(std::slice::from_ref(&start), &mut h0);
        self.stats.heuristic_evaluations += 1;
        let h0 = h0[0];
        if !h0.is_finite() {
            return Err(PlanError::Unreachable {
                heuristic: heuristic.name().to_string(),
                start,
                goal,
            });
        }
        let (size, bins) = (self.config.cell_rho * self.rho, self.config.heading_bins);
        let weight = self.config.heuristic_weight;
        let budget = self.config.max_expansions;
        let limit = self.config.time_limit_s;
        let near = self.config.analytic_near_rho * self.rho;
        self.nodes.push(Node::root(start, h0));
        self.cells.insert(cell(size, bins, &start), CellState::Open(0));
        self.open.push(Open { f: weight * h0, node: 0 });
        // The first popped node (the start) always shoots.
        let mut since_shot = usize::MAX;
        while let Some(Open { node: index, .. }) = self.open.pop() {
            let Some(&node) = self.nodes.get(index) else { continue };
            let c = cell(size, bins, &node.pose);
            if self.cells.get(&c) != Some(&CellState::Open(index)) {
                // Closed, or superseded by a cheaper way into the same cell.
                continue;
            }
            self.cells.insert(c, CellState::Closed);
            let elapsed = t0.elapsed().as_secs_f64();
            if elapsed > limit {
                return Err(PlanError::TimeLimit {
                    expansions: self.stats.expansions,
                    elapsed_s: elapsed,
                    limit_s: limit,
                });
            }
            self.stats.expansions += 1;
            let interval = if node.h.is_finite() {
                ((node.h / near).ceil().max(1.0) as usize).min(self.config.analytic_max_interval)
            } else {
                self.config.analytic_max_interval
            };
            since_shot = since_shot.saturating_add(1);
            if since_shot >= interval {
                since_shot = 0;
                self.stats.shots += 1;
                if let Some(path) = self.shot(checker, &node.pose, &goal) {
                    chain(&self.nodes, index, &mut self.arcs);
                    let mut arcs = Vec::with_capacity(self.arcs.len() + path.segments().len());
                    arcs.extend_from_slice(&self.arcs);
                    rs_arcs(&node.pose, &path, &mut arcs);
                    let finish = Finish::ReedsShepp {
                        length: path.length(),
                        word: path.word().to_string(),
                        after_steps: node.depth,
                    };
                    return Ok(Trajectory::from_arcs(
                        start,
                        goal,
                        self.rho,
                        arcs,
                        sample_step,
                        node.depth,
                        finish,
                    ));
                }
            }
            if self.stats.expansions >= budget {
                break;
            }
            self.expand(checker, heuristic, index, &node, size, bins, weight);
        }
        Err(PlanError::SearchExhausted { expansions: self.stats.expansions, budget, greedy: None })
    }

    /// The exact Reeds-Shepp path from `from` to `goal`, where it is collision-free.
    fn shot(&self, checker: &CollisionChecker, from: &Pose, goal: &Pose) -> Option<RsPath> {
        let path = self.rs.shortest_path(from, goal).ok()?;
        checker.path_free(from, &path).then_some(path)
    }

    /// The cost of driving `u` after a control of curvature `prev_curvature` and signed
    /// length `prev_length` (0: none, at the start).
    fn edge_cost(&self, u: &Control, prev_curvature: f64, prev_length: f64) -> f64 {
        let cfg = &self.config;
        let rho = self.rho;
        let mut cost = u.length.abs() * (1.0 + cfg.steering_penalty * (u.curvature * rho).abs());
        if u.length < 0.0 {
            cost *= cfg.reverse_penalty;
        }
        if prev_length != 0.0 {
            if (prev_length < 0.0) != (u.length < 0.0) {
                cost += cfg.gear_change_penalty_rho * rho;
            }
            cost += cfg.steering_change_penalty_rho
                * rho
                * ((u.curvature - prev_curvature) * rho).abs();
        }
        cost
    }

    /// Rolls every primitive out from `node`, keeps those whose arc is free and whose cell
    /// is neither closed nor reached more cheaply, evaluates their heuristic in one batch and
    /// opens the ones with a finite heuristic.
    #[allow(clippy::too_many_arguments)]
    fn expand<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        heuristic: &mut C,
        index: usize,
        node: &Node,
        size: f64,
        bins: u32,
        weight: f64,
    ) {
        // A child replaces a cell's node only when it is cheaper by more than rounding.
        let tie = 1e-9 * self.rho;
        self.children.clear();
        self.child_poses.clear();
        for u in &self.controls {
            let q = advance(&node.pose, u.curvature, u.length);
            let g = node.g + self.edge_cost(u, node.curvature, node.length);
            let better = match self.cells.get(&cell(size, bins, &q)) {
                Some(CellState::Closed) => false,
                Some(CellState::Open(b)) => self.nodes.get(*b).is_none_or(|old| g + tie < old.g),
                None => true,
            };
            if better && checker.arc_free(&node.pose, u.curvature, u.length) {
                self.children.push((q, g, *u));
                self.child_poses.push(q);
            }
        }
        let n = self.child_poses.len();
        let Some(out) = self.child_h.get_mut(..n) else { return };
        if n == 0 {
            return;
        }
        heuristic.costs(&self.child_poses, out);
        self.stats.heuristic_evaluations += n as u64;
        for (&(q, g, u), &h) in self.children.iter().zip(self.child_h.iter()) {
            if !h.is_finite() {
                continue;
            }
            let c = cell(size, bins, &q);
            let child = self.nodes.len();
            // Two children of one expansion may share a cell: the cheaper wins.
            if let Some(CellState::Open(b)) = self.cells.get(&c)
                && self.nodes.get(*b).is_some_and(|old| old.g <= g + tie)
            {
                continue;
            }
            self.cells.insert(c, CellState::Open(child));
            self.nodes.push(Node {
                pose: q,
                g,
                h,
                parent: index,
                curvature: u.curvature,
                length: u.length,
                depth: node.depth + 1,
            });
            self.open.push(Open { f: g + weight * h, node: child });
        }
    }
}
