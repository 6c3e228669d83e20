//! The best-first search fallback (beyond the paper): weighted A* over the planner's control
//! lattice, run from the start when the greedy descent fails.
//!
//! A node is a pose reached from the start by a chain of lattice controls, each arc checked
//! exactly with `CollisionChecker::arc_free`; g is the length driven, the priority
//! `g + search_weight · c2g`. Popping a node tries the exact Reeds-Shepp finish (under the
//! greedy descent's rule: at every node whose depth is a multiple of `expand_every`, or where
//! a stop rule fires) and, failing that, expands it: all K controls rolled out, the
//! collision-free ones costed in one batch. Duplicates are merged on the revisit guard's
//! cells, the lowest g winning; a superseded node stays in the open list and is skipped when
//! popped. Every returned trajectory is therefore collision-free under exact arc checks, as
//! the greedy one is.
//!
//! With `search_lazy` and a cost-to-go that is not cheap (a network), children are not
//! costed when generated: each enters keyed by its Reeds-Shepp distance, and is costed alone
//! the first time it is popped and its finish is blocked, then pushed back under its true
//! priority (deferred heuristic evaluation). Where the cost-to-go is never below the RS
//! distance (the lower-bound head), a node is expanded only once its true priority is the
//! least open, as in the eager search; its finish is only tried earlier. With a cost equal
//! to its key, the two searches expand the same nodes in the same order.

use std::collections::{BinaryHeap, HashMap};

use rs_curves::{Pose, advance};
use world::CollisionChecker;

use super::{Cell, Planner, cell};
use crate::lattice::{Node, Open, chain};
use crate::trajectory::{Trajectory, heading_error};
use crate::{CostToGo, PlanError};

/// Whether a greedy failure is one the search may repair: a local minimum, a cycle, the step
/// cap or a dead end (not an invalid input, which the search would meet again).
pub(super) fn takes_over(e: &PlanError) -> bool {
    e.is_planning_failure() && !matches!(e, PlanError::SearchExhausted { .. })
}

/// Where a node stands with its cost-to-go and its finish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Its h is the Reeds-Shepp key of a lazy search, its finish not yet tried.
    Deferred,
    /// Its h is the cost-to-go's, its finish not yet tried.
    Costed,
    /// Its finish was tried and is blocked: the next pop expands it.
    Tried,
}

/// The search's storage, kept in the `Planner` so that later searches reuse its capacity.
#[derive(Debug, Clone, Default)]
pub(super) struct Buffers {
    nodes: Vec<Node>,
    /// Per node, where it stands (`State`).
    states: Vec<State>,
    open: BinaryHeap<Open>,
    /// The node with the lowest g of each cell reached.
    best: HashMap<Cell, usize>,
}

impl Buffers {
    fn push(&mut self, node: Node, state: State, f: f64) -> usize {
        let index = self.nodes.len();
        self.nodes.push(node);
        self.states.push(state);
        self.open.push(Open { f, node: index });
        index
    }
}

impl Planner {
    /// Weighted A* from `start` to `goal` (already set on `cost`), after the greedy descent
    /// failed with `greedy` (`None`: the search runs first). At most `search_expansions`
    /// nodes are popped (a node deferred by `search_lazy` and popped again counts once).
    pub(super) fn search<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        start: &Pose,
        goal: &Pose,
        greedy: Option<PlanError>,
    ) -> Result<Trajectory, PlanError> {
        let budget = self.config.search_expansions;
        let weight = self.config.search_weight;
        let lazy = self.config.search_lazy && !cost.is_cheap();
        let stop_cost = self.config.stop_cost_rho * self.rho;
        let stop_position = self.config.stop_position_rho * self.rho;
        // A child replaces a cell's node only when it is shorter by more than rounding.
        let tie = 1e-9 * self.rho;
        self.search.nodes.clear();
        self.search.states.clear();
        self.search.open.clear();
        self.search.best.clear();
        let (h, state) = if lazy {
            (self.rs.distance(start, goal).unwrap_or(f64::INFINITY), State::Deferred)
        } else {
            (self.cost_of(cost, start), State::Costed)
        };
        self.search.push(Node::root(*start, h), state, weight * h);
        self.search.best.insert(cell(&self.config, self.rho, start), 0);
        let mut expansions = 0;
        while let Some(Open { node: index, .. }) = self.search.open.pop() {
            let (Some(&node), Some(&state)) =
                (self.search.nodes.get(index), self.search.states.get(index))
            else {
                continue;
            };
            if self.search.best.get(&cell(&self.config, self.rho, &node.pose)) != Some(&index) {
                // Superseded by a shorter way into the same cell.
                continue;
            }
            if state != State::Tried {
                expansions += 1;
                let position_error = node.pose.distance(goal);
                let heading = heading_error(node.pose.theta, goal.theta);
                let near = position_error < stop_position && heading < self.config.stop_heading_rad;
                if near || node.h < stop_cost || self.expands_at(node.depth) {
                    chain(&self.search.nodes, index, &mut self.arcs);
                    if let Some(mut t) =
                        self.finished(checker, start, goal, &node.pose, node.depth, near)
                    {
                        t.search_expansions = expansions;
                        return Ok(t);
                    }
                }
                if expansions >= budget {
                    break;
                }
                if let Some(s) = self.search.states.get_mut(index) {
                    *s = State::Tried;
                }
                // A deferred node is costed now and goes back in under its true priority,
                // unless nothing else is open (it would come straight back out).
                if state == State::Deferred && !self.search.open.is_empty() {
                    let h = self.cost_of(cost, &node.pose);
                    if let Some(n) = self.search.nodes.get_mut(index) {
                        n.h = h;
                    }
                    if h.is_finite() {
                        self.search.open.push(Open { f: node.g + weight * h, node: index });
                    }
                    continue;
                }
            }
            self.expand(checker, cost, goal, index, &node, lazy, tie);
        }
        Err(PlanError::SearchExhausted { expansions, budget, greedy: greedy.map(Box::new) })
    }

    /// Rolls out every control from `node` and opens the collision-free children that reach
    /// a new cell or an old one by a shorter way: costed in one batch, or keyed by their
    /// Reeds-Shepp distance to `goal` when `lazy`.
    #[allow(clippy::too_many_arguments)]
    fn expand<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        goal: &Pose,
        index: usize,
        node: &Node,
        lazy: bool,
        tie: f64,
    ) {
        let weight = self.config.search_weight;
        // A child whose cell already holds a node at most as long is dropped below whatever
        // its cost; skipping it here saves its collision check and its network evaluation
        // and changes nothing else (a cell's best g only falls during the expansion).
        for (u, skip) in self.controls.iter().zip(self.skip.iter_mut()) {
            let q = advance(&node.pose, u.curvature, u.length);
            let g = node.g + u.length.abs();
            *skip = self
                .search
                .best
                .get(&cell(&self.config, self.rho, &q))
                .and_then(|&b| self.search.nodes.get(b))
                .is_some_and(|old| old.g <= g + tie);
        }
        let skip = std::mem::take(&mut self.skip);
        let n = if lazy {
            let n = self.feasible(checker, &node.pose, &skip);
            if let (Some(q), Some(out)) = (self.candidates.get(..n), self.costs.get_mut(..n))
                && self.rs.distances_to(q, goal, out).is_err()
            {
                // A pose the RS solver refuses comes back as NaN and is dropped below.
                out.iter_mut().filter(|c| c.is_nan()).for_each(|c| *c = f64::INFINITY);
            }
            n
        } else {
            self.roll_out(checker, cost, &node.pose, &skip)
        };
        self.skip = skip;
        let state = if lazy { State::Deferred } else { State::Costed };
        let Some(costs) = self.costs.get(..n) else { return };
        for ((&h, q), &k) in costs.iter().zip(&self.candidates).zip(&self.candidate_controls) {
            let Some(u) = self.controls.get(k) else { continue };
            if !h.is_finite() {
                continue;
            }
            let g = node.g + u.length.abs();
            let c = cell(&self.config, self.rho, q);
            let child = self.search.nodes.len();
            match self.search.best.get_mut(&c) {
                Some(b) => {
                    if self.search.nodes.get(*b).is_some_and(|old| old.g <= g + tie) {
                        continue;
                    }
                    *b = child;
                }
                None => {
                    self.search.best.insert(c, child);
                }
            }
            let child = Node {
                pose: *q,
                g,
                h,
                parent: index,
                curvature: u.curvature,
                length: u.length,
                depth: node.depth + 1,
            };
            self.search.push(child, state, g + weight * h);
        }
    }
}
