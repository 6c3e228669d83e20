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

/// The search's storage, kept in the `Planner` so that later searches reuse its capacity.
#[derive(Debug, Clone, Default)]
pub(super) struct Buffers {
    nodes: Vec<Node>,
    open: BinaryHeap<Open>,
    /// The node with the lowest g of each cell reached.
    best: HashMap<Cell, usize>,
}

impl Planner {
    /// Weighted A* from `start` to `goal` (already set on `cost`), after the greedy descent
    /// failed with `greedy` (`None`: the search runs first). At most `search_expansions`
    /// nodes are popped.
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
        let stop_cost = self.config.stop_cost_rho * self.rho;
        let stop_position = self.config.stop_position_rho * self.rho;
        // A child replaces a cell's node only when it is shorter by more than rounding.
        let tie = 1e-9 * self.rho;
        self.search.nodes.clear();
        self.search.open.clear();
        self.search.best.clear();
        let h = self.cost_of(cost, start);
        self.search.nodes.push(Node::root(*start, h));
        self.search.best.insert(cell(&self.config, self.rho, start), 0);
        self.search.open.push(Open { f: weight * h, node: 0 });
        let mut expansions = 0;
        while let Some(Open { node: index, .. }) = self.search.open.pop() {
            let Some(&node) = self.search.nodes.get(index) else { continue };
            if self.search.best.get(&cell(&self.config, self.rho, &node.pose)) != Some(&index) {
                // Superseded by a shorter way into the same cell.
                continue;
            }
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
            self.expand(checker, cost, index, &node, weight, tie);
        }
        Err(PlanError::SearchExhausted { expansions, budget, greedy: greedy.map(Box::new) })
    }

    /// Rolls out every control from `node`, costs the collision-free ones in one batch and
    /// opens those that reach a new cell or an old one by a shorter way.
    fn expand<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        index: usize,
        node: &Node,
        weight: f64,
        tie: f64,
    ) {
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
        let n = self.roll_out(checker, cost, &node.pose, &skip);
        self.skip = skip;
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
            self.search.nodes.push(Node {
                pose: *q,
                g,
                h,
                parent: index,
                curvature: u.curvature,
                length: u.length,
                depth: node.depth + 1,
            });
            self.search.open.push(Open { f: g + weight * h, node: child });
        }
    }
}
