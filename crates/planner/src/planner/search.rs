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
//! costed when generated: each enters keyed by its Reeds-Shepp distance, and is costed the
//! first time it is popped and its finish is blocked, then pushed back under its true
//! priority (deferred heuristic evaluation), in one call with the deferred nodes next in
//! line, up to `search_lazy_batch`. Where the cost-to-go is never below the RS
//! distance (the lower-bound head), a node is expanded only once its true priority is the
//! least open, as in the eager search; its finish is only tried earlier. With a cost equal
//! to its key and batches of 1, the two searches expand the same nodes in the same order.
//!
//! A free finish tried ahead of its node's turn (in a lazy batch) waits for that turn, so
//! that batches change how the cost is called, not where the search ends.
//! With `search_refine`, the first solution does not end the search: it pops that many more
//! nodes, passing over those whose g plus RS distance (a lower bound) is no shorter than the
//! best trajectory found (with `search_refine_trust`, plus that share of the cost-to-go's
//! excess over the RS distance), and returns the best (an exact finish over one within the
//! stop tolerances, else the shortest).

use std::collections::{BTreeMap, BinaryHeap, HashMap};

use rs_curves::{Pose, advance};
use world::CollisionChecker;

use super::{Cell, Planner, cell};
use crate::cost::rs_distances;
use crate::lattice::{NO_PARENT, Node, Open, chain};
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
    /// Its finish was tried ahead of its turn, in a lazy batch, and is free: the next pop
    /// ends the search with it (`Buffers::ready`).
    Ready,
}

/// The search's storage, kept in the `Planner` so that later searches reuse its capacity.
#[derive(Debug, Clone, Default)]
pub(super) struct Buffers {
    nodes: Vec<Node>,
    /// Per node, where it stands (`State`).
    states: Vec<State>,
    /// Per node, the node it replaced as its cell's best (`NO_PARENT`: none), so that a
    /// deferred node whose cost turns out infinite can give its cell back.
    replaced: Vec<usize>,
    open: BinaryHeap<Open>,
    /// The node with the lowest g of each cell reached.
    best: HashMap<Cell, usize>,
    /// Deferred nodes popped to be costed together, their poses and their costs.
    batch: Vec<usize>,
    batch_poses: Vec<Pose>,
    batch_costs: Vec<f64>,
    /// The free finishes of `State::Ready` nodes, by node (in node order, for ties).
    ready: BTreeMap<usize, Box<Trajectory>>,
    /// The best trajectory found so far, and the pop count at which refining it ends.
    solution: Option<Box<Trajectory>>,
    refine_until: usize,
}

/// What the search does with a node popped while a solution is known.
enum Pruned {
    /// It may still lead to a shorter way: it goes on.
    No,
    /// No way through it is shorter (with `search_refine_trust`, none is expected to be):
    /// it is passed over.
    Beyond,
    /// Refining has used its pops: the search ends.
    Done,
}

/// What popping a node for the first time found.
enum Visit {
    /// Its finish is free: a solution (which ends the search unless it refines).
    Done(Box<Trajectory>),
    /// It used the last of the budget.
    Exhausted,
    /// Its finish is blocked (or was not tried): it stays in the search.
    Open,
}

impl Buffers {
    fn push(&mut self, node: Node, state: State, replaced: usize, f: f64) -> usize {
        let index = self.nodes.len();
        self.nodes.push(node);
        self.states.push(state);
        self.replaced.push(replaced);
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
        self.search.nodes.clear();
        self.search.states.clear();
        self.search.replaced.clear();
        self.search.open.clear();
        self.search.best.clear();
        let (h, state) = if lazy {
            (self.rs.distance(start, goal).unwrap_or(f64::INFINITY), State::Deferred)
        } else {
            (self.cost_of(cost, start), State::Costed)
        };
        self.search.push(Node::root(*start, h), state, NO_PARENT, weight * h);
        self.search.best.insert(cell(&self.config, self.rho, start), 0);
        let mut expansions = 0;
        self.search.ready.clear();
        self.search.solution = None;
        while let Some(Open { node: index, .. }) = self.search.open.pop() {
            let (Some(&node), Some(&state)) =
                (self.search.nodes.get(index), self.search.states.get(index))
            else {
                continue;
            };
            if self.superseded(index, &node) {
                continue;
            }
            match self.pruned(&node, state, goal, expansions) {
                Pruned::No => {}
                Pruned::Beyond => continue,
                Pruned::Done => break,
            }
            if state == State::Ready {
                // Its turn has come: the finish tried in a batch is a solution now.
                if let Some(t) = self.search.ready.remove(&index)
                    && self.solved(t, expansions)
                {
                    break;
                }
                continue;
            }
            if state != State::Tried {
                let mut visit = self.pop_first(checker, start, goal, index, &node, &mut expansions);
                // A deferred node is costed now and goes back in under its true priority,
                // unless nothing else is open (it would come straight back out).
                if matches!(visit, Visit::Open)
                    && state == State::Deferred
                    && !self.search.open.is_empty()
                {
                    visit = self.defer(checker, cost, start, goal, index, &mut expansions);
                    if matches!(visit, Visit::Open) {
                        continue;
                    }
                }
                match visit {
                    Visit::Done(t) => {
                        if self.solved(t, expansions) {
                            break;
                        }
                        continue;
                    }
                    Visit::Exhausted => break,
                    Visit::Open => {}
                }
            }
            self.expand(checker, cost, goal, index, &node, lazy);
        }
        // Where the budget, the open list or the refining ran out, the free finishes found
        // in batches whose turn had not come are solutions too.
        for t in std::mem::take(&mut self.search.ready).into_values() {
            self.keep(t, expansions);
        }
        if let Some(mut t) = self.search.solution.take() {
            t.search_expansions = expansions;
            return Ok(*t);
        }
        Err(PlanError::SearchExhausted { expansions, budget, greedy: greedy.map(Box::new) })
    }

    /// Keeps solution `t` (`keep`) and says whether it ends the search: it does unless the
    /// search refines, and then the free finishes its batches found for later turns are not
    /// its to return.
    fn solved(&mut self, t: Box<Trajectory>, expansions: usize) -> bool {
        self.keep(t, expansions);
        let ends = self.config.search_refine == 0;
        if ends {
            self.search.ready.clear();
        }
        ends
    }

    /// Keeps `t` as the solution if it is better: an exact finish over one within the stop
    /// tolerances, else the shorter. The first solution starts the refining pops.
    fn keep(&mut self, t: Box<Trajectory>, expansions: usize) {
        let better = match &self.search.solution {
            None => {
                self.search.refine_until = expansions.saturating_add(self.config.search_refine);
                true
            }
            Some(b) => match (t.reaches_goal_exactly(), b.reaches_goal_exactly()) {
                (true, false) => true,
                (false, true) => false,
                _ => t.length() < b.length() - 1e-9 * self.rho,
            },
        };
        if better {
            self.search.solution = Some(t);
        }
    }

    /// What becomes of `node`, popped after `expansions` pops, once a solution is known:
    /// passed over where its g plus its RS distance (a lower bound on any way through it),
    /// plus `search_refine_trust` times its cost-to-go's excess over that distance, is no
    /// shorter than the solution, and the end of the search once refining has used its pops.
    fn pruned(&self, node: &Node, state: State, goal: &Pose, expansions: usize) -> Pruned {
        let Some(solution) = &self.search.solution else { return Pruned::No };
        if expansions >= self.search.refine_until {
            return Pruned::Done;
        }
        // A node not yet costed (deferred, or `Ready`) holds its RS distance as its h, the
        // same bits `distance` gives, and is judged by that lower bound alone.
        let rs = match state {
            State::Deferred | State::Ready => node.h,
            State::Costed | State::Tried => {
                self.rs.distance(&node.pose, goal).unwrap_or(f64::INFINITY)
            }
        };
        let trust = self.config.search_refine_trust;
        let trusted = if trust > 0.0 { trust * (node.h - rs).max(0.0) } else { 0.0 };
        let bound = node.g + rs + trusted;
        if bound >= solution.length() - 1e-9 * self.rho { Pruned::Beyond } else { Pruned::No }
    }

    /// Whether a shorter way into the same cell has superseded node `index`.
    fn superseded(&self, index: usize, node: &Node) -> bool {
        self.search.best.get(&cell(&self.config, self.rho, &node.pose)) != Some(&index)
    }

    /// Pops node `index` for the first time: counts it against the budget and tries its
    /// exact Reeds-Shepp finish (under the descent's rule); a node that stays is marked as
    /// tried, so that its next pop expands it.
    fn pop_first(
        &mut self,
        checker: &CollisionChecker,
        start: &Pose,
        goal: &Pose,
        index: usize,
        node: &Node,
        expansions: &mut usize,
    ) -> Visit {
        *expansions += 1;
        let stop_cost = self.config.stop_cost_rho * self.rho;
        let stop_position = self.config.stop_position_rho * self.rho;
        let position_error = node.pose.distance(goal);
        let heading = heading_error(node.pose.theta, goal.theta);
        let near = position_error < stop_position && heading < self.config.stop_heading_rad;
        if near || node.h < stop_cost || self.expands_at(node.depth) {
            chain(&self.search.nodes, index, &mut self.arcs);
            if let Some(mut t) = self.finished(checker, start, goal, &node.pose, node.depth, near) {
                t.search_expansions = *expansions;
                return Visit::Done(Box::new(t));
            }
        }
        if *expansions >= self.config.search_expansions {
            return Visit::Exhausted;
        }
        if let Some(s) = self.search.states.get_mut(index) {
            *s = State::Tried;
        }
        Visit::Open
    }

    /// Costs deferred node `first`, just popped with a blocked finish, together with the
    /// deferred nodes next in line (each popped and its finish tried in turn), up to
    /// `search_lazy_batch` in one call, and puts them back under their true priorities
    /// (`Visit::Open`). A free finish among them was tried ahead of its turn: its node goes
    /// back in as `State::Ready`, under the key it came out with, so that the search ends
    /// where the eager one would. The budget running out stops the batch
    /// (`Visit::Exhausted`); while a solution is known, nodes no shorter way passes through
    /// are dropped, and the batch ends where refining does.
    fn defer<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        start: &Pose,
        goal: &Pose,
        first: usize,
        expansions: &mut usize,
    ) -> Visit {
        self.search.batch.clear();
        self.search.batch.push(first);
        while self.search.batch.len() < self.config.search_lazy_batch {
            let Some(&Open { f, node: next }) = self.search.open.peek() else { break };
            let (Some(&m), Some(&state)) =
                (self.search.nodes.get(next), self.search.states.get(next))
            else {
                self.search.open.pop();
                continue;
            };
            if self.superseded(next, &m) {
                self.search.open.pop();
                continue;
            }
            if state != State::Deferred {
                break;
            }
            match self.pruned(&m, state, goal, *expansions) {
                Pruned::No => {}
                Pruned::Beyond => {
                    self.search.open.pop();
                    continue;
                }
                Pruned::Done => break,
            }
            self.search.open.pop();
            match self.pop_first(checker, start, goal, next, &m, expansions) {
                Visit::Open => self.search.batch.push(next),
                Visit::Done(t) => {
                    self.search.ready.insert(next, t);
                    if let Some(s) = self.search.states.get_mut(next) {
                        *s = State::Ready;
                    }
                    self.search.open.push(Open { f, node: next });
                }
                Visit::Exhausted => return Visit::Exhausted,
            }
        }
        self.cost_batch(cost);
        Visit::Open
    }

    /// Costs the deferred nodes of `search.batch` in one call and puts each back into the
    /// open list under its true priority. One whose cost is infinite is dropped, and its
    /// cell goes back to the node it had replaced there (or to none), as if the eager search
    /// had never opened it.
    fn cost_batch<C: CostToGo + ?Sized>(&mut self, cost: &mut C) {
        let weight = self.config.search_weight;
        let b = &mut self.search;
        b.batch_poses.clear();
        b.batch_poses.extend(b.batch.iter().filter_map(|&i| b.nodes.get(i).map(|n| n.pose)));
        b.batch_costs.clear();
        b.batch_costs.resize(b.batch_poses.len(), f64::INFINITY);
        cost.costs(&b.batch_poses, &mut b.batch_costs);
        self.evaluations += b.batch_poses.len() as u64;
        for (&i, &h) in b.batch.iter().zip(&b.batch_costs) {
            let Some(n) = b.nodes.get_mut(i) else { continue };
            n.h = h;
            if h.is_finite() {
                b.open.push(Open { f: n.g + weight * h, node: i });
                continue;
            }
            let c = cell(&self.config, self.rho, &n.pose);
            if b.best.get(&c) == Some(&i) {
                match b.replaced.get(i).copied().filter(|&r| r != NO_PARENT) {
                    Some(r) => {
                        b.best.insert(c, r);
                    }
                    None => {
                        b.best.remove(&c);
                    }
                }
            }
        }
    }

    /// Rolls out every control from `node` and opens the collision-free children that reach
    /// a new cell or an old one by a shorter way: costed in one batch, or keyed by their
    /// Reeds-Shepp distance to `goal` when `lazy`.
    fn expand<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        goal: &Pose,
        index: usize,
        node: &Node,
        lazy: bool,
    ) {
        let weight = self.config.search_weight;
        // A child replaces a cell's node only when it is shorter by more than rounding.
        let tie = 1e-9 * self.rho;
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
            rs_distances(&self.rs, &self.candidates, goal, &mut self.costs);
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
            let replaced = match self.search.best.get_mut(&c) {
                Some(b) => {
                    if self.search.nodes.get(*b).is_some_and(|old| old.g <= g + tie) {
                        continue;
                    }
                    std::mem::replace(b, child)
                }
                None => {
                    self.search.best.insert(c, child);
                    NO_PARENT
                }
            };
            let child = Node {
                pose: *q,
                g,
                h,
                parent: index,
                curvature: u.curvature,
                length: u.length,
                depth: node.depth + 1,
            };
            self.search.push(child, state, replaced, g + weight * h);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{PlannerConfig, RsCost};

    /// The RS distance, infinite on thin stripes: far finer than the search's cells, so
    /// that some of a cell's children are refused and others are not.
    struct Striped(RsCost);

    impl CostToGo for Striped {
        fn name(&self) -> &str {
            "striped"
        }
        fn rho(&self) -> Option<f64> {
            self.0.rho()
        }
        fn set_goal(&mut self, goal: &Pose) {
            self.0.set_goal(goal);
        }
        fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
            self.0.costs(configs, out);
            for (q, c) in configs.iter().zip(out.iter_mut()) {
                if (7.3 * q.x + 3.1 * q.y).rem_euclid(1.0) < 0.3 {
                    *c = f64::INFINITY;
                }
            }
        }
    }

    #[test]
    fn a_node_costed_infinite_gives_its_cell_back() {
        // The eager search never enters a child of infinite cost in its cell table; the lazy
        // one enters it under its RS key and must take it out again once costed.
        let p = world::Problem::from_json_str(world::BOXES5_JSON).unwrap();
        let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
        for batch in [1, 8] {
            let config = PlannerConfig {
                search_first: true,
                search_expansions: 400,
                search_lazy_batch: batch,
                ..PlannerConfig::default()
            };
            let mut planner = Planner::new(config, p.rho).unwrap();
            let mut cost = Striped(RsCost::new(p.rho).unwrap());
            // Solved or not, the table must hold no refused node.
            let _ = planner.plan(&checker, &mut cost, &p.start, &p.goal);
            let b = &planner.search;
            let costed_infinite = b
                .states
                .iter()
                .zip(&b.nodes)
                .filter(|(s, n)| **s == State::Tried && !n.h.is_finite())
                .count();
            assert!(costed_infinite > 10, "batch {batch}: {costed_infinite} refused nodes");
            for (c, &i) in &b.best {
                let n = b.nodes.get(i).unwrap();
                assert!(n.h.is_finite(), "batch {batch}: cell {c:?} held by refused node {i}");
                assert_eq!(cell(&planner.config, planner.rho, &n.pose), *c);
            }
        }
    }
}
