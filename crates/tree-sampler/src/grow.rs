//! The extension steps shared by the planners and the dataset trees: nearest vertex,
//! truncated Reeds-Shepp steering, plain RRT extension and RRT* extension (choose-parent
//! with lazy collision checks in cost order, then rewiring of the neighbours that improve).

use rand::Rng;
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use std::collections::BinaryHeap;
use std::f64::consts::PI;
use world::{Bounds, CollisionChecker};

use crate::TreeError;
use crate::index::{Near, PoseIndex, Scratch};
use crate::tree::Tree;

/// Costs must improve by more than this to trigger a rewire (guards against cycles through
/// zero-length edges and against churn from rounding).
pub(crate) const REWIRE_EPS: f64 = 1e-9;

/// How RRT* picks the neighbours it chooses a parent among and rewires.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Neighbours {
    /// The `⌈k_rrt · ln(n + 1)⌉` vertices nearest in Reeds-Shepp length, n the tree size
    /// (Karaman and Frazzoli's k-nearest RRT*, OMPL's default; asymptotically optimal for
    /// `k_rrt > e·(1 + 1/3) ≈ 3.62` in the 3-dimensional C-space). Every neighbour needs
    /// its exact RS length.
    KNearest {
        /// The constant `k_rrt`.
        k_rrt: f64,
    },
    /// Every vertex within Reeds-Shepp length `r = min(gamma · (ln n / n)^(1/3),
    /// max_extension)` (Karaman and Frazzoli's shrinking ball), searched by branch and
    /// bound: exact RS lengths only where the lower bound cannot rule a vertex out.
    Radius {
        /// The constant γ, metres.
        gamma: f64,
    },
    /// [`Neighbours::Radius`] with `γ = factor · γ*`, where
    /// `γ* = 2 (1 + 1/3)^(1/3) (μ / ζ₃)^(1/3)` is Karaman and Frazzoli's threshold for the
    /// sampled volume `μ` = bounds area × 2πρ (θ measured in metres of turning, ζ₃ = 4π/3
    /// the unit-ball volume). The free volume is smaller, so `factor = 1` errs on the large
    /// side.
    ScaledRadius {
        /// Multiplier of γ*.
        factor: f64,
    },
}

impl Default for Neighbours {
    /// `ScaledRadius { factor: 1.0 }`.
    fn default() -> Neighbours {
        Neighbours::ScaledRadius { factor: 1.0 }
    }
}

impl Neighbours {
    /// OMPL's default: k-nearest with `k_rrt = e·(1 + 1/3)`.
    #[must_use]
    pub fn k_nearest_default() -> Neighbours {
        Neighbours::KNearest { k_rrt: std::f64::consts::E * (1.0 + 1.0 / 3.0) }
    }

    pub(crate) fn validate(&self) -> Result<(), TreeError> {
        let (field, v) = match *self {
            Neighbours::KNearest { k_rrt } => ("neighbours.k_rrt", k_rrt),
            Neighbours::Radius { gamma } => ("neighbours.gamma", gamma),
            Neighbours::ScaledRadius { factor } => ("neighbours.factor", factor),
        };
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(TreeError::config(field, v, "must be finite and > 0"))
        }
    }

    /// `(k, radius)` for a tree of `n` vertices sampled over a volume `volume` (m³, θ
    /// scaled by ρ); `k = usize::MAX` means a ball.
    fn resolve(&self, n: usize, max_extension: f64, volume: f64) -> (usize, f64) {
        let n = n as f64 + 1.0;
        let shrink = (n.ln() / n).cbrt();
        match *self {
            Neighbours::KNearest { k_rrt } => {
                ((k_rrt * n.ln()).ceil().max(1.0) as usize, f64::INFINITY)
            }
            Neighbours::Radius { gamma } => (usize::MAX, (gamma * shrink).min(max_extension)),
            Neighbours::ScaledRadius { factor } => {
                let zeta = 4.0 * PI / 3.0;
                let gamma_star = 2.0 * (4.0f64 / 3.0).cbrt() * (volume / zeta).cbrt();
                (usize::MAX, (factor * gamma_star * shrink).min(max_extension))
            }
        }
    }
}

/// A uniformly random pose inside `bounds` (not checked for collisions).
pub(crate) fn uniform_pose(bounds: &Bounds, rng: &mut impl Rng) -> Pose {
    let x = bounds.xmin + (bounds.xmax - bounds.xmin) * rng.random::<f64>();
    let y = bounds.ymin + (bounds.ymax - bounds.ymin) * rng.random::<f64>();
    let theta = -PI + 2.0 * PI * rng.random::<f64>();
    Pose::new(x, y, theta)
}

/// A uniformly random collision-free pose, or an error after `tries` misses.
pub(crate) fn free_pose(
    checker: &CollisionChecker,
    bounds: &Bounds,
    rng: &mut impl Rng,
    tries: usize,
) -> Result<Pose, TreeError> {
    for _ in 0..tries {
        let p = uniform_pose(bounds, rng);
        if checker.pose_free(&p) {
            return Ok(p);
        }
    }
    Err(TreeError::NoFreeSpace { tries })
}

/// A tree, its spatial index and the buffers of the extension steps.
pub(crate) struct Grower<'a> {
    pub(crate) rs: &'a ReedsShepp,
    pub(crate) checker: &'a CollisionChecker,
    pub(crate) tree: Tree,
    index: PoseIndex,
    scratch: Scratch,
    near: Vec<(u32, f64)>,
    order: Vec<(f64, u32)>,
    stack: Vec<u32>,
    /// Sampled volume, bounds area × 2πρ (for [`Neighbours::ScaledRadius`]).
    volume: f64,
    ball: Vec<Near>,
    keyed: Vec<(f64, u32)>,
    exact: Vec<f64>,
    heap: BinaryHeap<HeapItem>,
    /// Number of successful rewires so far.
    pub(crate) rewires: u64,
}

impl<'a> Grower<'a> {
    pub(crate) fn new(
        rs: &'a ReedsShepp,
        checker: &'a CollisionChecker,
        bounds: &Bounds,
        root: Pose,
    ) -> Grower<'a> {
        let mut index =
            PoseIndex::new(bounds.xmin, bounds.xmax, bounds.ymin, bounds.ymax, rs.rho());
        index.insert(0, &root);
        Grower {
            rs,
            checker,
            tree: Tree::new(root),
            index,
            scratch: Scratch::default(),
            near: Vec::new(),
            order: Vec::new(),
            stack: Vec::new(),
            volume: (bounds.xmax - bounds.xmin) * (bounds.ymax - bounds.ymin) * 2.0 * PI * rs.rho(),
            ball: Vec::new(),
            keyed: Vec::new(),
            exact: Vec::new(),
            heap: BinaryHeap::new(),
            rewires: 0,
        }
    }

    /// Adds a vertex to the tree and the index.
    pub(crate) fn insert(&mut self, pose: Pose, parent: usize, edge: f64) -> usize {
        let id = self.tree.push(pose, parent, edge);
        self.index.insert(id as u32, &pose);
        id
    }

    /// The vertex nearest to `q` in Reeds-Shepp length, and that length.
    pub(crate) fn nearest(&mut self, q: &Pose) -> Result<Option<(usize, f64)>, TreeError> {
        let rs = self.rs;
        self.index
            .query(q, 1, f64::INFINITY, &mut self.scratch, &mut self.near, |p| rs.distance(p, q))?;
        Ok(self.near.first().map(|&(id, d)| (id as usize, d)))
    }

    /// The pose reached from `from` towards `to` along their shortest Reeds-Shepp path,
    /// truncated at arc length `max_extension` (`to` itself when `d ≤ max_extension`).
    fn steer(&self, from: &Pose, to: &Pose, d: f64, max_extension: f64) -> Result<Pose, TreeError> {
        if d <= max_extension {
            return Ok(*to);
        }
        let path = self.rs.shortest_path(from, to)?;
        Ok(path.pose_at(from, max_extension))
    }

    /// One RRT extension towards `sample`; returns the new vertex, if any.
    pub(crate) fn extend_rrt(
        &mut self,
        sample: &Pose,
        max_extension: f64,
    ) -> Result<Option<usize>, TreeError> {
        let Some((near, d)) = self.nearest(sample)? else { return Ok(None) };
        if d < 1e-9 {
            return Ok(None);
        }
        let from = self.tree.pose(near).unwrap_or(*sample);
        let new = self.steer(&from, sample, d, max_extension)?;
        if !self.checker.pose_free(&new) {
            return Ok(None);
        }
        let path = self.rs.shortest_path(&from, &new)?;
        if !self.checker.path_free(&from, &path) {
            return Ok(None);
        }
        Ok(Some(self.insert(new, near, path.length())))
    }

    /// One RRT* extension towards `sample`. Only vertices with id `≥ rewire_from` may be
    /// rewired (the dataset trees keep their optimal phase-1 branches fixed).
    pub(crate) fn extend_star(
        &mut self,
        sample: &Pose,
        max_extension: f64,
        neighbours: &Neighbours,
        rewire_from: usize,
    ) -> Result<Option<usize>, TreeError> {
        let Some((nearest, d)) = self.nearest(sample)? else { return Ok(None) };
        if d < 1e-9 {
            return Ok(None);
        }
        let from = self.tree.pose(nearest).unwrap_or(*sample);
        let new = self.steer(&from, sample, d, max_extension)?;
        if !self.checker.pose_free(&new) {
            return Ok(None);
        }
        let (k, radius) = neighbours.resolve(self.tree.len(), max_extension, self.volume);
        if k == usize::MAX {
            self.star_ball(&new, radius, nearest, rewire_from)
        } else {
            self.star_knearest(&new, k, nearest, rewire_from)
        }
    }

    /// RRT* step with the k nearest vertices by exact RS length.
    fn star_knearest(
        &mut self,
        new: &Pose,
        k: usize,
        nearest: usize,
        rewire_from: usize,
    ) -> Result<Option<usize>, TreeError> {
        let rs = self.rs;
        self.index.query(new, k, f64::INFINITY, &mut self.scratch, &mut self.near, |p| {
            rs.distance(p, new)
        })?;
        if self.near.is_empty() {
            let from = self.tree.pose(nearest).unwrap_or(*new);
            self.near.push((nearest as u32, rs.distance(&from, new)?));
        }

        // Choose the parent: cheapest cost-through first, collision-check lazily.
        self.order.clear();
        self.order.extend(self.near.iter().map(|&(id, dn)| (self.tree.cost(id as usize) + dn, id)));
        self.order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut chosen = None;
        for &(_, id) in &self.order {
            let Some(p) = self.tree.pose(id as usize) else { continue };
            let path = rs.shortest_path(&p, new)?;
            if self.checker.path_free(&p, &path) {
                chosen = Some((id as usize, path.length()));
                break;
            }
        }
        let Some((parent, edge)) = chosen else { return Ok(None) };
        let id = self.insert(*new, parent, edge);

        // Rewire: only neighbours whose cost would strictly drop are checked.
        let c_new = self.tree.cost(id);
        for i in 0..self.near.len() {
            let Some(&(u, du)) = self.near.get(i) else { break };
            let u = u as usize;
            if u == parent
                || u < rewire_from
                || u == 0
                || c_new + du >= self.tree.cost(u) - REWIRE_EPS
            {
                continue;
            }
            let Some(pu) = self.tree.pose(u) else { continue };
            self.try_rewire(id, new, u, &pu, c_new)?;
        }
        Ok(Some(id))
    }

    /// RRT* step with the ball of RS radius `radius`, by branch and bound: exact RS lengths
    /// are computed only where the lower bound cannot already rule a vertex out.
    fn star_ball(
        &mut self,
        new: &Pose,
        radius: f64,
        nearest: usize,
        rewire_from: usize,
    ) -> Result<Option<usize>, TreeError> {
        let rs = self.rs;
        self.index.within_lower_bound(new, radius, &mut self.ball);
        // Key = cost through the vertex by the lower bound; exact length cached in `exact`.
        self.keyed.clear();
        for (i, n) in self.ball.iter().enumerate() {
            self.keyed.push((self.tree.cost(n.id as usize) + n.lb, i as u32));
        }
        self.keyed.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        self.exact.clear();
        self.exact.resize(self.ball.len(), f64::NAN);

        // Best-first choose-parent: pop the cheapest exactly-costed vertex once no bound
        // below it remains, collision-check it, and stop at the first free edge.
        self.heap.clear();
        let mut next = 0;
        let mut chosen = None;
        loop {
            let bound = self.keyed.get(next).map_or(f64::INFINITY, |k| k.0);
            let top = self.heap.peek().map(|h| h.0);
            if let Some(top) = top.filter(|&t| t <= bound) {
                let Some(HeapItem(_, i)) = self.heap.pop() else { break };
                let _ = top;
                let Some(n) = self.ball.get(i as usize).copied() else { continue };
                let path = rs.shortest_path(&n.pose, new)?;
                if self.checker.path_free(&n.pose, &path) {
                    chosen = Some((n.id as usize, path.length()));
                    break;
                }
            } else if let Some(&(_, i)) = self.keyed.get(next) {
                next += 1;
                let Some(n) = self.ball.get(i as usize).copied() else { continue };
                let d = rs.distance(&n.pose, new)?;
                if let Some(slot) = self.exact.get_mut(i as usize) {
                    *slot = d;
                }
                if d <= radius {
                    self.heap.push(HeapItem(self.tree.cost(n.id as usize) + d, i));
                }
            } else {
                break;
            }
        }
        if chosen.is_none() && self.heap.is_empty() && next >= self.keyed.len() {
            // No vertex within the ball has a free edge: fall back to the nearest vertex
            // when the ball missed it (a ball smaller than the gap to the tree).
            let in_ball = self.ball.iter().any(|n| n.id as usize == nearest);
            if !in_ball && let Some(p) = self.tree.pose(nearest) {
                let path = rs.shortest_path(&p, new)?;
                if self.checker.path_free(&p, &path) {
                    chosen = Some((nearest, path.length()));
                }
            }
        }
        let Some((parent, edge)) = chosen else { return Ok(None) };
        let id = self.insert(*new, parent, edge);

        // Rewire: a vertex is looked at only if the bound says its cost could drop.
        let c_new = self.tree.cost(id);
        for i in 0..self.ball.len() {
            let Some(n) = self.ball.get(i).copied() else { break };
            let u = n.id as usize;
            if u == parent
                || u < rewire_from
                || u == 0
                || c_new + n.lb >= self.tree.cost(u) - REWIRE_EPS
            {
                continue;
            }
            let cached = self.exact.get(i).copied().unwrap_or(f64::NAN);
            let d = if cached.is_nan() { rs.distance(new, &n.pose)? } else { cached };
            if d > radius || c_new + d >= self.tree.cost(u) - REWIRE_EPS {
                continue;
            }
            self.try_rewire(id, new, u, &n.pose, c_new)?;
        }
        Ok(Some(id))
    }

    /// Makes `new` (vertex `id`, cost `c_new`) the parent of `u` if the RS edge lowers
    /// `u`'s cost and is collision-free.
    fn try_rewire(
        &mut self,
        id: usize,
        new: &Pose,
        u: usize,
        pu: &Pose,
        c_new: f64,
    ) -> Result<(), TreeError> {
        let path = self.rs.shortest_path(new, pu)?;
        let len = path.length();
        if c_new + len < self.tree.cost(u) - REWIRE_EPS && self.checker.path_free(new, &path) {
            self.tree.reparent(u, id, len, &mut self.stack);
            self.rewires += 1;
        }
        Ok(())
    }
}

/// A min-heap item: cost through a ball entry, and its index.
#[derive(Debug, Clone, Copy)]
struct HeapItem(f64, u32);

impl PartialEq for HeapItem {
    fn eq(&self, other: &HeapItem) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for HeapItem {}

impl PartialOrd for HeapItem {
    fn partial_cmp(&self, other: &HeapItem) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for HeapItem {
    /// Reversed, so that `BinaryHeap` pops the smallest cost (ties: smallest index).
    fn cmp(&self, other: &HeapItem) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// The Reeds-Shepp length from `a` to `b`, evaluated in both directions and the shorter
/// kept. The length is symmetric (the car is reversible), so this is exact; it guards the
/// dataset invariants against `rs_curves::ReedsShepp::distance` missing the optimal word in
/// one direction (an earlier rs-curves did so on about 3 in 10,000 pairs closer than 2ρ);
/// callers ask for it only when a cost falls short of the forward length.
pub(crate) fn rs_length(rs: &ReedsShepp, a: &Pose, b: &Pose) -> Result<f64, TreeError> {
    Ok(rs.distance(a, b)?.min(rs.distance(b, a)?))
}

/// The shortest Reeds-Shepp path from `a` to `b`, taking the reverse query's path driven
/// backwards when that one is shorter (see [`rs_length`]).
pub(crate) fn rs_path(rs: &ReedsShepp, a: &Pose, b: &Pose) -> Result<rs_curves::RsPath, TreeError> {
    let forward = rs.shortest_path(a, b)?;
    if rs.distance(b, a)? < forward.length() {
        let backward = rs.shortest_path(b, a)?.reversed();
        if backward.length() < forward.length() {
            return Ok(backward);
        }
    }
    Ok(forward)
}
