//! The classical Hybrid A* heuristic, as a `CostToGo`: max(obstacle-free Reeds-Shepp
//! distance, holonomic-with-obstacles distance), the second a 2-D Dijkstra from the goal over
//! a grid of the workspace whose obstacles are grown by the footprint's inscribed radius;
//! and `MaxCost`, the larger of two costs-to-go (to try max(network, classical)).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, Footprint, Workspace};

use crate::{CostToGo, PlanError};

/// Most cells the heuristic's grid may have (a 2,000 × 2,000 grid), bounding its memory.
pub const MAX_HEURISTIC_CELLS: usize = 4_000_000;

/// Settings of the classical heuristic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeuristicConfig {
    /// Side of the square cells of the holonomic grid, in units of ρ; finite and > 0, and the
    /// workspace may hold at most `MAX_HEURISTIC_CELLS` of them. Finer cells see narrower
    /// gaps and cost more to precompute (once per goal). Default 0.1 (a 100 × 100 grid for a
    /// 10 m square at ρ = 1 m).
    pub grid_resolution_rho: f64,
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        HeuristicConfig { grid_resolution_rho: 0.1 }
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

/// The radius of the largest disc about the footprint's reference point that the footprint
/// covers at every heading: the radius obstacles are grown by on the heuristic's grid (0 for
/// a point; the radius for a disc; for a rectangle the smaller of its half width and the
/// distance from the reference point to its nearer end, 0 when the reference point lies
/// outside it). Where the reference point is the rectangle's centre this is its inscribed
/// radius.
#[must_use]
pub fn inscribed_radius(footprint: &Footprint) -> f64 {
    match *footprint {
        Footprint::Point => 0.0,
        Footprint::Disc { radius } => radius.max(0.0),
        Footprint::Rectangle { length, width, ref_to_center } => {
            (0.5 * width).min(0.5 * length - ref_to_center.abs()).max(0.0)
        }
    }
}

/// The 16 moves of the grid's Dijkstra: (di, dj) and the cells the straight move crosses
/// besides its ends (each must be free).
const MOVES: [(i64, i64); 16] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
    (2, 1),
    (2, -1),
    (-2, 1),
    (-2, -1),
    (1, 2),
    (1, -2),
    (-1, 2),
    (-1, -2),
];

/// A Dijkstra queue entry, lowest distance first, ties to the lower cell index.
#[derive(Debug, Clone, Copy)]
struct Entry {
    d: f64,
    cell: usize,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.d.total_cmp(&self.d).then_with(|| other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The classical Hybrid A* heuristic (Dolgov et al.): `max(RS(q, goal), holonomic(q))`.
///
/// `holonomic(q)` is the length of the shortest 2-D path from q's position to the goal's
/// around the obstacles grown by [`inscribed_radius`] of the footprint: a Dijkstra from the
/// goal's cell over a grid of `grid_resolution_rho · ρ` cells, 16-connected (straight,
/// diagonal and knight moves, each crossing only free cells), so its distances are within
/// about 3 % of the Euclidean length in open space. A cell is free when the disc of radius
/// `inscribed − half diagonal` about its centre (a point where that is ≤ 0) is free under the
/// exact `world` check, so that every cell holding a free pose is free as long as the
/// inscribed radius reaches half a cell diagonal; the distance read at q is that of its cell
/// less one cell diagonal (at least 0), which keeps the term close to a lower bound of the
/// true length. Cells the Dijkstra cannot reach read +∞: `costs` is then infinite, and
/// Hybrid A* fails at once with [`PlanError::Unreachable`].
///
/// The obstacle grid is built once per workspace (`new`); the Dijkstra runs once per goal
/// (`set_goal`; a goal in the cell of the last one reuses its distances).
#[derive(Debug, Clone)]
pub struct ClassicalHeuristic {
    rs: ReedsShepp,
    rho: f64,
    xmin: f64,
    ymin: f64,
    resolution: f64,
    nx: usize,
    ny: usize,
    inflation: f64,
    blocked: Vec<bool>,
    dist: Vec<f64>,
    goal: Option<Pose>,
    /// The cell the distances were computed from.
    goal_cell: Option<usize>,
    heap: BinaryHeap<Entry>,
    build_s: f64,
    precompute_s: f64,
}

impl ClassicalHeuristic {
    /// Builds the obstacle grid of `workspace` for a car of turning radius `rho` (its robot
    /// footprint sets the inflation). Fails on an invalid `config`, radius or workspace, or
    /// a grid of more than `MAX_HEURISTIC_CELLS` cells.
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
        let (fx, fy) = (cells_along(b.width()), cells_along(b.height()));
        if fx * fy > MAX_HEURISTIC_CELLS as f64 {
            return Err(PlanError::InvalidConfig {
                field: "heuristic.grid_resolution_rho",
                value: config.grid_resolution_rho.to_string(),
                reason: "gives more than 4,000,000 heuristic cells for this workspace",
            });
        }
        let (nx, ny) = (fx as usize, fy as usize);
        let inflation = inscribed_radius(&workspace.robot);
        let half_diagonal = 0.5 * resolution * std::f64::consts::SQRT_2;
        let probe_radius = inflation - half_diagonal;
        let robot = if probe_radius > 0.0 {
            Footprint::Disc { radius: probe_radius }
        } else {
            Footprint::Point
        };
        let probe = Workspace { robot, ..workspace.clone() };
        let checker = CollisionChecker::new(&probe, rho)?;
        let mut blocked = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let x = (b.xmin + (i as f64 + 0.5) * resolution).min(b.xmax);
                let y = (b.ymin + (j as f64 + 0.5) * resolution).min(b.ymax);
                blocked.push(!checker.pose_free(&Pose::new(x, y, 0.0)));
            }
        }
        Ok(ClassicalHeuristic {
            rs,
            rho,
            xmin: b.xmin,
            ymin: b.ymin,
            resolution,
            nx,
            ny,
            inflation,
            blocked,
            dist: vec![f64::INFINITY; nx * ny],
            goal: None,
            goal_cell: None,
            heap: BinaryHeap::new(),
            build_s: t0.elapsed().as_secs_f64(),
            precompute_s: 0.0,
        })
    }

    /// Grid columns and rows.
    #[must_use]
    pub fn cells(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Cell side, m.
    #[must_use]
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The radius obstacles are grown by, m ([`inscribed_radius`] of the footprint).
    #[must_use]
    pub fn inflation(&self) -> f64 {
        self.inflation
    }

    /// Cells marked blocked.
    #[must_use]
    pub fn blocked_cells(&self) -> usize {
        self.blocked.iter().filter(|&&b| b).count()
    }

    /// Seconds `new` took to build the obstacle grid (once per workspace).
    #[must_use]
    pub fn build_s(&self) -> f64 {
        self.build_s
    }

    /// Seconds the last goal's Dijkstra took (the per-goal precompute; 0 before any goal).
    #[must_use]
    pub fn precompute_s(&self) -> f64 {
        self.precompute_s
    }

    /// The goal the distances are for, once one is set.
    #[must_use]
    pub fn goal(&self) -> Option<Pose> {
        self.goal
    }

    /// The holonomic-with-obstacles term alone at position (x, y): +∞ outside the grid, in a
    /// part the goal cannot be reached from, or before a goal is set.
    #[must_use]
    pub fn holonomic(&self, x: f64, y: f64) -> f64 {
        match self.index_of(x, y) {
            Some(k) => {
                let d = self.dist.get(k).copied().unwrap_or(f64::INFINITY);
                (d - self.resolution * std::f64::consts::SQRT_2).max(0.0)
            }
            None => f64::INFINITY,
        }
    }

    /// Whether the goal can be reached from (x, y) on the grid.
    #[must_use]
    pub fn reachable(&self, x: f64, y: f64) -> bool {
        self.holonomic(x, y).is_finite()
    }

    fn index_of(&self, x: f64, y: f64) -> Option<usize> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let fi = ((x - self.xmin) / self.resolution).floor();
        let fj = ((y - self.ymin) / self.resolution).floor();
        // A point on the upper bound belongs to the last cell.
        let i = if fi == self.nx as f64 { fi - 1.0 } else { fi };
        let j = if fj == self.ny as f64 { fj - 1.0 } else { fj };
        if i < 0.0 || j < 0.0 || i >= self.nx as f64 || j >= self.ny as f64 {
            return None;
        }
        Some(j as usize * self.nx + i as usize)
    }

    fn free(&self, i: i64, j: i64) -> bool {
        self.cell(i, j).is_some_and(|k| !self.blocked.get(k).copied().unwrap_or(true))
    }

    fn cell(&self, i: i64, j: i64) -> Option<usize> {
        let (i, j) = (usize::try_from(i).ok()?, usize::try_from(j).ok()?);
        (i < self.nx && j < self.ny).then_some(j * self.nx + i)
    }

    /// The Dijkstra from the goal's cell (seeded even where the goal's cell is marked
    /// blocked, so that a free goal always has distances); blocked cells then read the
    /// smallest distance of their eight neighbours plus the step, so that a free pose in a
    /// cell the grid marked blocked is not unreachable for that alone.
    fn dijkstra(&mut self, goal: &Pose) {
        self.dist.fill(f64::INFINITY);
        self.heap.clear();
        let Some(g) = self.index_of(goal.x, goal.y) else { return };
        if let Some(d) = self.dist.get_mut(g) {
            *d = 0.0;
        }
        self.heap.push(Entry { d: 0.0, cell: g });
        let nx = self.nx as i64;
        let res = self.resolution;
        while let Some(Entry { d, cell }) = self.heap.pop() {
            if d > self.dist.get(cell).copied().unwrap_or(f64::INFINITY) {
                continue;
            }
            let (i, j) = ((cell as i64) % nx, (cell as i64) / nx);
            for (di, dj) in MOVES {
                let (ti, tj) = (i + di, j + dj);
                if !self.free(ti, tj) {
                    continue;
                }
                // A knight move crosses the two cells beside its middle.
                let crosses_free = match (di.abs(), dj.abs()) {
                    (2, 1) => self.free(i + di / 2, j) && self.free(i + di / 2, j + dj),
                    (1, 2) => self.free(i, j + dj / 2) && self.free(i + di, j + dj / 2),
                    _ => true,
                };
                if !crosses_free {
                    continue;
                }
                let Some(t) = self.cell(ti, tj) else { continue };
                let nd = d + res * ((di * di + dj * dj) as f64).sqrt();
                if let Some(old) = self.dist.get_mut(t)
                    && nd < *old
                {
                    *old = nd;
                    self.heap.push(Entry { d: nd, cell: t });
                }
            }
        }
        for j in 0..self.ny as i64 {
            for i in 0..nx {
                if self.free(i, j) {
                    continue;
                }
                let mut best = f64::INFINITY;
                for (di, dj) in MOVES.iter().take(8) {
                    if let Some(k) = self.cell(i + di, j + dj)
                        && self.free(i + di, j + dj)
                    {
                        let step = res * ((di * di + dj * dj) as f64).sqrt();
                        best = best.min(self.dist.get(k).copied().unwrap_or(f64::INFINITY) + step);
                    }
                }
                if let Some(k) = self.cell(i, j)
                    && let Some(d) = self.dist.get_mut(k)
                {
                    *d = d.min(best);
                }
            }
        }
    }
}

impl CostToGo for ClassicalHeuristic {
    fn name(&self) -> &str {
        "classical"
    }
    fn rho(&self) -> Option<f64> {
        Some(self.rho)
    }
    /// Runs the grid's Dijkstra from `goal` (the per-goal precompute), unless the distances
    /// are already those of a goal in the same cell (they depend on the goal's cell alone).
    fn set_goal(&mut self, goal: &Pose) {
        let cell = self.index_of(goal.x, goal.y);
        if self.goal.is_none() || cell != self.goal_cell {
            let t0 = Instant::now();
            self.dijkstra(goal);
            self.goal_cell = cell;
            self.precompute_s = t0.elapsed().as_secs_f64();
        }
        self.goal = Some(*goal);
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
