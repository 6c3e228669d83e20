//! The classical Hybrid A* heuristic, as a `CostToGo`: max(obstacle-free Reeds-Shepp
//! distance, holonomic-with-obstacles distance), the second a 2-D Dijkstra from the goal over
//! world's `HolonomicGrid` of the workspace for the footprint's inscribed disc;
//! and `MaxCost`, the larger of two costs-to-go (to try max(network, classical)).

use std::time::Instant;

use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use world::{DistanceField, HolonomicGrid, MAX_HOLONOMIC_NODES, Workspace};

use crate::{CostToGo, PlanError};

/// Settings of the classical heuristic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeuristicConfig {
    /// Side of the square cells of the holonomic grid, in units of ρ; finite and > 0, and the
    /// workspace may hold at most `world::MAX_HOLONOMIC_NODES` of them. Finer cells see narrower
    /// gaps and cost more to precompute (once per goal). Default 0.1 (a 100 × 100 grid for a
    /// 10 m square at ρ = 1 m).
    pub grid_resolution_rho: f64,
    /// Run each goal's Dijkstra only as far as the poses costed so far need (world's
    /// [`HolonomicGrid::settle`]), nodes nearest the goal first, instead of over the whole
    /// grid in `set_goal`. The values are the same bits; a search that stays near the line
    /// between start and goal settles only part of the grid. With it, `precompute_s` times
    /// only the field's reset, and the rest of the Dijkstra counts in the search. Default
    /// true.
    pub deferred: bool,
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        HeuristicConfig { grid_resolution_rho: 0.1, deferred: true }
    }
}

impl HeuristicConfig {
    /// Checks every field, naming the one out of range (as `heuristic.<field>`).
    pub fn validate(&self) -> Result<(), PlanError> {
        let r = self.grid_resolution_rho;
        if !(r.is_finite() && r > 0.0) {
            return Err(PlanError::InvalidConfig {
                field: "heuristic.grid_resolution_rho",
                value: r.to_string(),
                reason: "must be finite and > 0",
            });
        }
        Ok(())
    }
}

/// The classical Hybrid A* heuristic (Dolgov et al.): `max(RS(q, goal), holonomic(q))`.
///
/// `holonomic(q)` is the length of the shortest 2-D path from q's position to the goal's
/// for the footprint's inscribed disc (`Footprint::inscribed_radius`: the obstacles grown by
/// that radius), from world's [`HolonomicGrid`]: a 16-neighbour grid of
/// `grid_resolution_rho · ρ` cells whose nodes and edges are checked exactly, and a Dijkstra
/// from the node nearest the goal ([`DistanceField`], interpolated between nodes). The value
/// read is that distance less half a cell diagonal (the goal's snap to its node), at least 0.
/// Where none of the four nodes around q reaches the goal but the node nearest q does (a
/// pose squeezed against an obstacle), it is that node's distance plus the way to it.
/// Positions the Dijkstra cannot reach read +∞: `costs` is then infinite, and Hybrid A*
/// fails at once with [`PlanError::Unreachable`].
///
/// The grid is built once per workspace (`new`); the Dijkstra runs once per goal (a goal
/// with the same nearest node as the last one reuses its distances): in `set_goal`, or with
/// `HeuristicConfig::deferred` (the default) as far as each `costs` call needs.
#[derive(Debug, Clone)]
pub struct ClassicalHeuristic {
    rs: ReedsShepp,
    rho: f64,
    resolution: f64,
    /// The lower corner of the workspace bounds (the grid's origin).
    bounds_min: [f64; 2],
    grid: HolonomicGrid,
    field: Option<DistanceField>,
    goal: Option<Pose>,
    /// The grid node the distances were computed from.
    goal_node: Option<usize>,
    deferred: bool,
    build_s: f64,
    precompute_s: f64,
}

impl ClassicalHeuristic {
    /// Builds the grid of `workspace` for a car of turning radius `rho` (its robot footprint
    /// sets the disc). Fails on an invalid `config`, radius or workspace, or a grid of more
    /// than `world::MAX_HOLONOMIC_NODES` nodes.
    pub fn new(
        workspace: &Workspace,
        rho: f64,
        config: &HeuristicConfig,
    ) -> Result<ClassicalHeuristic, PlanError> {
        let t0 = Instant::now();
        if !(rho.is_finite() && rho > 0.0) {
            return Err(PlanError::InvalidRadius { rho });
        }
        config.validate()?;
        workspace.validate()?;
        let rs = ReedsShepp::new(rho)?;
        let resolution = config.grid_resolution_rho * rho;
        let b = workspace.bounds;
        let cells_along = |extent: f64| ((extent / resolution).ceil()).max(1.0);
        if cells_along(b.width()) * cells_along(b.height()) > MAX_HOLONOMIC_NODES as f64 {
            return Err(PlanError::InvalidConfig {
                field: "heuristic.grid_resolution_rho",
                value: config.grid_resolution_rho.to_string(),
                reason: "gives more than 2^24 heuristic grid nodes for this workspace",
            });
        }
        let grid = HolonomicGrid::new(workspace, resolution)?;
        Ok(ClassicalHeuristic {
            rs,
            rho,
            resolution,
            bounds_min: [b.xmin, b.ymin],
            grid,
            field: None,
            goal: None,
            goal_node: None,
            deferred: config.deferred,
            build_s: t0.elapsed().as_secs_f64(),
            precompute_s: 0.0,
        })
    }

    /// Grid nodes along x and y.
    #[must_use]
    pub fn cells(&self) -> (usize, usize) {
        self.grid.dims()
    }

    /// The configured cell side, m (the grid's cells fit the bounds, so they are at most
    /// this).
    #[must_use]
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The radius of the disc the grid was checked for, m (the footprint's inscribed radius).
    #[must_use]
    pub fn inflation(&self) -> f64 {
        self.grid.disc_radius()
    }

    /// The grid (world's `HolonomicGrid`).
    #[must_use]
    pub fn grid(&self) -> &HolonomicGrid {
        &self.grid
    }

    /// Seconds `new` took to build the grid (once per workspace).
    #[must_use]
    pub fn build_s(&self) -> f64 {
        self.build_s
    }

    /// Seconds the last goal's `set_goal` took (the per-goal precompute; 0 before any goal):
    /// the Dijkstra, or with `HeuristicConfig::deferred` only the field's reset.
    #[must_use]
    pub fn precompute_s(&self) -> f64 {
        self.precompute_s
    }

    /// The goal's distance field, once a goal is set: with `HeuristicConfig::deferred`, as
    /// far as it has been settled ([`DistanceField::is_complete`]).
    #[must_use]
    pub fn field(&self) -> Option<&DistanceField> {
        self.field.as_ref()
    }

    /// The goal the distances are for, once one is set.
    #[must_use]
    pub fn goal(&self) -> Option<Pose> {
        self.goal
    }

    /// The holonomic-with-obstacles term alone at position (x, y): +∞ where the goal cannot
    /// be reached from, or before a goal is set. On a deferred field it runs the Dijkstra
    /// as far as (x, y) needs.
    pub fn holonomic(&mut self, x: f64, y: f64) -> f64 {
        let Some(field) = &mut self.field else { return f64::INFINITY };
        let (hx, hy) = self.grid.cell();
        let snap = 0.5 * hx.hypot(hy);
        self.grid.settle(field, x, y);
        let mut d = field.distance(x, y);
        if !d.is_finite()
            && field.reachable()
            && let Some(k) = self.grid.nearest_node(x, y)
        {
            let (nx, _) = self.grid.dims();
            let b = self.bounds_min;
            let (i, j) = ((k % nx.max(1)) as f64, (k / nx.max(1)) as f64);
            let (px, py) = (b[0] + (i + 0.5) * hx, b[1] + (j + 0.5) * hy);
            self.grid.settle(field, px, py);
            d = field.distance(px, py) + (px - x).hypot(py - y);
        }
        (d - snap).max(0.0)
    }

    /// Whether the goal can be reached from (x, y) on the grid.
    pub fn reachable(&mut self, x: f64, y: f64) -> bool {
        self.holonomic(x, y).is_finite()
    }
}

impl CostToGo for ClassicalHeuristic {
    fn name(&self) -> &str {
        "classical"
    }
    fn rho(&self) -> Option<f64> {
        Some(self.rho)
    }
    /// Runs the grid's Dijkstra from `goal` (the per-goal precompute), or with
    /// `HeuristicConfig::deferred` readies it to run, unless the distances are already those
    /// of a goal with the same nearest grid node.
    fn set_goal(&mut self, goal: &Pose) {
        let node = self.grid.nearest_node(goal.x, goal.y);
        if self.field.is_none() || node != self.goal_node {
            let t0 = Instant::now();
            let field = self.field.get_or_insert_with(|| self.grid.empty_field());
            if self.deferred {
                self.grid.field_deferred_into([goal.x, goal.y], field);
            } else {
                self.grid.field_into([goal.x, goal.y], field);
            }
            self.goal_node = node;
            self.precompute_s = t0.elapsed().as_secs_f64();
        }
        self.goal = Some(*goal);
    }
    /// A grid lookup and an RS distance per pose (and, deferred, the Dijkstra's next part).
    fn is_cheap(&self) -> bool {
        true
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        let Some(goal) = self.goal else {
            out.iter_mut().for_each(|c| *c = f64::INFINITY);
            return;
        };
        for (q, c) in configs.iter().zip(out.iter_mut()) {
            let holo = self.holonomic(q.x, q.y);
            *c = if holo.is_finite() {
                self.rs.distance(q, &goal).map_or(f64::INFINITY, |rs| rs.max(holo))
            } else {
                f64::INFINITY
            };
        }
    }
}

/// `max(a, b)` of two costs-to-go, for instance a network and the classical heuristic: a
/// NaN from one falls back to the other, an infinite cost from either is infinite (either
/// says the pose cannot reach the goal).
#[derive(Debug, Clone)]
pub struct MaxCost<A, B> {
    a: A,
    b: B,
    scratch: Vec<f64>,
    name: String,
}

impl<A: CostToGo, B: CostToGo> MaxCost<A, B> {
    /// The larger of `a` and `b`; fails when both have a turning radius and they differ.
    pub fn new(a: A, b: B) -> Result<MaxCost<A, B>, PlanError> {
        if let (Some(ra), Some(rb)) = (a.rho(), b.rho())
            && (ra - rb).abs() > 1e-9 * ra.abs().max(1.0)
        {
            return Err(PlanError::RhoMismatch {
                cost: b.name().to_string(),
                cost_rho: rb,
                planner_rho: ra,
            });
        }
        let name = format!("max({},{})", a.name(), b.name());
        Ok(MaxCost { a, b, scratch: Vec::new(), name })
    }

    /// The two costs-to-go.
    #[must_use]
    pub fn parts(&self) -> (&A, &B) {
        (&self.a, &self.b)
    }

    /// The two costs-to-go, mutably (to read a heuristic's precompute time, say).
    pub fn parts_mut(&mut self) -> (&mut A, &mut B) {
        (&mut self.a, &mut self.b)
    }
}

impl<A: CostToGo, B: CostToGo> CostToGo for MaxCost<A, B> {
    fn name(&self) -> &str {
        &self.name
    }
    fn rho(&self) -> Option<f64> {
        self.a.rho().or_else(|| self.b.rho())
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.a.set_goal(goal);
        self.b.set_goal(goal);
    }
    fn is_cheap(&self) -> bool {
        self.a.is_cheap() && self.b.is_cheap()
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        let n = configs.len().min(out.len());
        if self.scratch.len() < n {
            // Grows once to the largest batch; later calls reuse it.
            self.scratch.resize(n, 0.0);
        }
        let (Some(configs), Some(out), Some(other)) =
            (configs.get(..n), out.get_mut(..n), self.scratch.get_mut(..n))
        else {
            return;
        };
        self.a.costs(configs, out);
        self.b.costs(configs, other);
        for (c, &o) in out.iter_mut().zip(other.iter()) {
            *c = if c.is_nan() {
                o
            } else if o.is_nan() {
                *c
            } else {
                c.max(o)
            };
        }
    }
}
