//! `Planner`: drives the car one sampled control at a time down a cost-to-go, with an exact
//! Reeds-Shepp finish, a revisit guard against oscillation and a step cap, and an optional
//! best-first search over the same controls where that greedy descent fails (`search`).

mod search;

use std::collections::HashMap;
use std::time::Instant;

use rs_curves::{Pose, ReedsShepp, RsPath, advance};
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, Footprint};

use crate::lattice::Cell;
use crate::trajectory::{Arc, Finish, Trajectory, heading_error, rs_arcs};
use crate::{CostToGo, PlanError, PlannerConfig};

/// One control: drive `length` metres (negative in reverse) at constant `curvature`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Control {
    /// Signed curvature, 1/m, in `[-1/ρ, 1/ρ]`.
    pub curvature: f64,
    /// Signed arc length, m.
    pub length: f64,
}

/// What one planner step chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The chosen control.
    pub control: Control,
    /// The pose it leads to.
    pub pose: Pose,
    /// The cost-to-go of that pose.
    pub cost: f64,
    /// How many of the K controls were collision-free and inside the bounds.
    pub feasible: usize,
}

/// The c2g planner. Holds its control set and every per-step buffer, so that stepping
/// allocates nothing; reuse one `Planner` for many problems with the same ρ. Where the
/// config chains fallbacks, it holds one such planner per link; `config`, `controls` and
/// `step` are those of the first.
#[derive(Debug, Clone)]
pub struct Planner {
    config: PlannerConfig,
    rho: f64,
    rs: ReedsShepp,
    controls: Vec<Control>,
    /// Feasible candidate poses of the current step (compacted).
    candidates: Vec<Pose>,
    /// Index into `controls` of each feasible candidate.
    candidate_controls: Vec<usize>,
    /// Cost-to-go of each feasible candidate.
    costs: Vec<f64>,
    /// Per control, whether the search's expansion skips it (a dominated child).
    skip: Vec<bool>,
    /// Visit counts of the revisit guard.
    visits: HashMap<Cell, u32>,
    /// Arcs driven in the current plan.
    arcs: Vec<Arc>,
    /// Configurations evaluated in the current plan.
    evaluations: u64,
    /// Nodes, open list and cell table of the search fallback, kept between plans.
    search: search::Buffers,
    /// The planner of `config.fallback`, tried when this one fails to plan.
    fallback: Option<Box<Planner>>,
}

impl Planner {
    /// A planner for a car of turning radius `rho`, after checking `config` (and its
    /// fallbacks).
    pub fn new(config: PlannerConfig, rho: f64) -> Result<Planner, PlanError> {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(PlanError::InvalidRadius { rho });
        }
        config.validate()?;
        Planner::build(config, rho)
    }

    /// `new` for a `config` whose whole chain `validate` has passed and a valid `rho`: the
    /// planner of each fallback is built the same way, without checking the chain again.
    fn build(config: PlannerConfig, rho: f64) -> Result<Planner, PlanError> {
        let rs = ReedsShepp::new(rho)?;
        let lengths: Vec<f64> = config.step_lengths_rho.iter().map(|l| l * rho).collect();
        let controls =
            crate::lattice::controls(config.curvature_levels, &lengths, config.reverse, rho);
        let k = controls.len();
        let fallback = match &config.fallback {
            Some(next) => Some(Box::new(Planner::build((**next).clone(), rho)?)),
            None => None,
        };
        Ok(Planner {
            rho,
            rs,
            controls,
            candidates: Vec::with_capacity(k),
            candidate_controls: Vec::with_capacity(k),
            costs: vec![0.0; k],
            skip: vec![false; k],
            visits: HashMap::with_capacity(config.max_steps + 1),
            arcs: Vec::with_capacity(config.max_steps + 8),
            evaluations: 0,
            search: search::Buffers::default(),
            fallback,
            config,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The car's turning radius.
    #[must_use]
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The K controls sampled at every step, longest steps first.
    #[must_use]
    pub fn controls(&self) -> &[Control] {
        &self.controls
    }

    /// Plans from `start` to `goal` in the workspace of `checker`, following `cost`.
    ///
    /// The result is always collision-free under `checker` (every arc and the finish are
    /// checked exactly). Failures are typed: invalid or blocked start and goal, a cost-to-go
    /// for another ρ, no feasible control, oscillation, stall, step cap. Where the greedy
    /// descent fails in one of the last four ways and `PlannerConfig::search_expansions` is
    /// not 0, a best-first search from the start takes over (its trajectory has
    /// `search_expansions > 0`; its failure is `SearchExhausted`, naming the greedy one).
    ///
    /// Where it fails to plan and the config has a `fallback`, the fallback plans again
    /// from the start (and so on down the chain); the trajectory's `fallbacks` then counts
    /// the configurations that failed first, and its time and cost evaluations cover all
    /// the attempts (its `steps` and `search_expansions` are the successful one's). When
    /// every attempt fails, the error is the last one's. An input refused (invalid pose,
    /// blocked start or goal, a cost-to-go for another ρ) is not retried.
    pub fn plan<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        start: &Pose,
        goal: &Pose,
    ) -> Result<Trajectory, PlanError> {
        let t0 = Instant::now();
        let (outcome, evaluations, fallbacks) = self.plan_chain(checker, cost, start, goal);
        let mut traj = outcome?;
        traj.cost_evaluations = evaluations;
        traj.fallbacks = fallbacks;
        traj.planning_time_s = t0.elapsed().as_secs_f64();
        Ok(traj)
    }

    /// `plan_inner` down the fallback chain: the outcome, the cost evaluations of every
    /// attempt and the number of fallbacks that ran.
    fn plan_chain<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        start: &Pose,
        goal: &Pose,
    ) -> (Result<Trajectory, PlanError>, u64, usize) {
        let outcome = self.plan_inner(checker, cost, start, goal).and_then(|t| {
            let step = self.config.sample_step_rho * self.rho;
            let (checks, spacing) = (self.config.shortcut_checks, self.config.shortcut_spacing_rho);
            t.shortcut(&self.rs, checker, checks, spacing * self.rho, step)
        });
        let evaluations = self.evaluations;
        match (outcome, self.fallback.as_deref_mut()) {
            (Err(e), Some(next)) if e.is_planning_failure() => {
                let (outcome, more, fallbacks) = next.plan_chain(checker, cost, start, goal);
                (outcome, evaluations + more, fallbacks + 1)
            }
            (outcome, _) => (outcome, evaluations, 0),
        }
    }

    fn plan_inner<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        start: &Pose,
        goal: &Pose,
    ) -> Result<Trajectory, PlanError> {
        if (checker.rho() - self.rho).abs() > 1e-9 * self.rho.max(1.0) {
            return Err(PlanError::CheckerRhoMismatch {
                checker_rho: checker.rho(),
                planner_rho: self.rho,
            });
        }
        let start = validate_pose("start", start, checker)?;
        let goal = validate_pose("goal", goal, checker)?;
        if let Some(r) = cost.rho()
            && (r - self.rho).abs() > 1e-9 * self.rho.max(1.0)
        {
            return Err(PlanError::RhoMismatch {
                cost: cost.name().to_string(),
                cost_rho: r,
                planner_rho: self.rho,
            });
        }
        self.arcs.clear();
        self.visits.clear();
        self.evaluations = 0;
        let sample_step = self.config.sample_step_rho * self.rho;
        if start.distance(&goal) <= 1e-9 * self.rho
            && heading_error(start.theta, goal.theta) <= 1e-9
        {
            return Ok(Trajectory::from_arcs(
                start,
                goal,
                self.rho,
                Vec::new(),
                sample_step,
                0,
                Finish::AtStart,
            ));
        }
        // A collision-free RS curve from the start is the shortest path there is: try it
        // before the cost-to-go prepares the goal (for a network, its distance field and
        // its half of the first layer), which that plan would not use.
        if self.config.expand_every > 0
            && let Some(t) = self.finished(checker, &start, &goal, &start, 0, false)
        {
            return Ok(t);
        }
        cost.set_goal(&goal);
        if self.config.search_expansions > 0 && self.config.search_first {
            return self.search(checker, cost, &start, &goal, None);
        }
        match self.greedy(checker, cost, &start, &goal) {
            Err(e) if self.config.search_expansions > 0 && search::takes_over(&e) => {
                self.search(checker, cost, &start, &goal, Some(e))
            }
            done => done,
        }
    }

    /// The paper's greedy descent from `start`, once the goal is set on `cost`.
    fn greedy<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        start: &Pose,
        goal: &Pose,
    ) -> Result<Trajectory, PlanError> {
        let (start, goal) = (*start, *goal);
        let mut current = start;
        let mut current_cost = self.cost_of(cost, &current);
        let (mut best_cost, mut since_best) = (current_cost, 0usize);
        self.visit(&current);
        let stop_cost = self.config.stop_cost_rho * self.rho;
        let stop_position = self.config.stop_position_rho * self.rho;
        for step in 0..=self.config.max_steps {
            let position_error = current.distance(&goal);
            let heading = heading_error(current.theta, goal.theta);
            let near = position_error < stop_position && heading < self.config.stop_heading_rad;
            let expand = self.expands_at(step);
            let stop = near || current_cost < stop_cost || expand || step == self.config.max_steps;
            if stop && let Some(t) = self.finished(checker, &start, &goal, &current, step, near) {
                return Ok(t);
            }
            if step == self.config.max_steps {
                return Err(PlanError::StepCap {
                    max_steps: self.config.max_steps,
                    pose: current,
                    position_error,
                    heading_error: heading,
                });
            }
            let chosen = self.choose(checker, cost, &current, true);
            let Some(chosen) = chosen else {
                return Err(PlanError::NoFeasibleControl {
                    step,
                    pose: current,
                    candidates: self.controls.len(),
                });
            };
            self.arcs.push(Arc {
                start: current,
                curvature: chosen.control.curvature,
                length: chosen.control.length,
            });
            current = chosen.pose;
            current_cost = chosen.cost;
            if current_cost < best_cost - 1e-9 * self.rho || !best_cost.is_finite() {
                (best_cost, since_best) = (current_cost, 0);
            } else {
                since_best += 1;
                if self.config.stall_steps > 0 && since_best >= self.config.stall_steps {
                    return Err(PlanError::Stalled {
                        step: step + 1,
                        pose: current,
                        best_cost,
                        stall_steps: self.config.stall_steps,
                    });
                }
            }
            let visits = self.visit(&current);
            if visits > self.config.max_revisits {
                return Err(PlanError::Oscillation {
                    step: step + 1,
                    pose: current,
                    visits,
                    limit: self.config.max_revisits,
                });
            }
        }
        // The loop returns at `step == max_steps` at the latest; this is the same failure.
        Err(PlanError::StepCap {
            max_steps: self.config.max_steps,
            pose: current,
            position_error: current.distance(&goal),
            heading_error: heading_error(current.theta, goal.theta),
        })
    }

    /// One step from `from` toward the goal last given to `cost.set_goal`: roll all K
    /// controls through the exact kinematics, drop those whose arc collides or leaves the
    /// bounds, evaluate the cost-to-go of the rest in one batch and return the best (by
    /// `|length| + c2g` or by c2g alone, see `PlannerConfig::add_step_length`). `None` when
    /// no control is feasible. Allocates nothing; revisit penalties are not applied.
    pub fn step<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        from: &Pose,
    ) -> Option<Step> {
        self.choose(checker, cost, from, false)
    }

    fn choose<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        from: &Pose,
        penalise_revisits: bool,
    ) -> Option<Step> {
        let n = self.roll_out(checker, cost, from, &[]);
        if n == 0 {
            return None;
        }
        let costs = self.costs.get(..n)?;
        let penalty = self.config.revisit_penalty_rho * self.rho;
        let mut best: Option<(f64, usize)> = None;
        for (j, (&c, q)) in costs.iter().zip(&self.candidates).enumerate() {
            if !c.is_finite() {
                continue;
            }
            let u = self.controls.get(self.candidate_controls.get(j).copied()?)?;
            let mut score = c;
            if self.config.add_step_length {
                score += u.length.abs();
            }
            if penalise_revisits && penalty > 0.0 {
                let v = self.visits.get(&cell(&self.config, self.rho, q)).copied().unwrap_or(0);
                score += penalty * f64::from(v);
            }
            // Strictly better by more than rounding: ties keep the earlier (longer) control.
            if best.is_none_or(|(b, _)| score < b - 1e-12 * b.abs().max(1.0)) {
                best = Some((score, j));
            }
        }
        let (_, j) = best?;
        let control = *self.controls.get(self.candidate_controls.get(j).copied()?)?;
        Some(Step {
            control,
            pose: *self.candidates.get(j)?,
            cost: *self.costs.get(j)?,
            feasible: n,
        })
    }

    /// Rolls every control out from `from` but those `skip` marks (a control past its end
    /// is kept) and writes the costs-to-go of the feasible ones ([`Planner::feasible`]),
    /// evaluated in one batch, into `costs[..n]`; returns n. Shared by the greedy step
    /// (which skips nothing) and the search's expansion.
    fn roll_out<C: CostToGo + ?Sized>(
        &mut self,
        checker: &CollisionChecker,
        cost: &mut C,
        from: &Pose,
        skip: &[bool],
    ) -> usize {
        let n = self.feasible(checker, from, skip);
        // `costs` holds one slot per control, so it always has room for the candidates.
        let Some(out) = self.costs.get_mut(..n) else { return 0 };
        if n > 0 {
            cost.costs(&self.candidates, out);
            self.evaluations += n as u64;
        }
        n
    }

    /// Rolls every control out from `from` but those `skip` marks and keeps those whose arc
    /// is collision-free and inside the bounds in `candidates` (their controls' indices in
    /// `candidate_controls`); returns how many.
    fn feasible(&mut self, checker: &CollisionChecker, from: &Pose, skip: &[bool]) -> usize {
        self.candidates.clear();
        self.candidate_controls.clear();
        for (i, u) in self.controls.iter().enumerate() {
            let skipped = skip.get(i).copied().unwrap_or(false);
            if !skipped && checker.arc_free(from, u.curvature, u.length) {
                self.candidates.push(advance(from, u.curvature, u.length));
                self.candidate_controls.push(i);
            }
        }
        self.candidates.len()
    }

    /// Ends a plan at `at`, with `self.arcs` driven from `start` and `steps` planner steps
    /// taken: by the exact RS finish when it is collision-free, else, when `near`, within the
    /// stop tolerances; `None` when neither applies. Shared by the greedy descent and the
    /// search.
    fn finished(
        &self,
        checker: &CollisionChecker,
        start: &Pose,
        goal: &Pose,
        at: &Pose,
        steps: usize,
        near: bool,
    ) -> Option<Trajectory> {
        let sample_step = self.config.sample_step_rho * self.rho;
        let (arcs, finish) = if let Some(path) = self.free_finish(checker, at, goal) {
            let mut arcs = Vec::with_capacity(self.arcs.len() + path.segments().len());
            arcs.extend_from_slice(&self.arcs);
            rs_arcs(at, &path, &mut arcs);
            let word = path.word().to_string();
            (arcs, Finish::ReedsShepp { length: path.length(), word, after_steps: steps })
        } else if near {
            let position_error = at.distance(goal);
            let heading_error = heading_error(at.theta, goal.theta);
            (self.arcs.clone(), Finish::WithinTolerance { position_error, heading_error })
        } else {
            return None;
        };
        Some(Trajectory::from_arcs(*start, *goal, self.rho, arcs, sample_step, steps, finish))
    }

    /// Whether the analytic expansion tries the exact finish after `steps` steps (of the
    /// descent, or at that depth of the search): every `expand_every`-th, except at the
    /// start, where `plan_inner` has tried it before the goal was set.
    fn expands_at(&self, steps: usize) -> bool {
        let every = self.config.expand_every;
        steps > 0 && every > 0 && steps.is_multiple_of(every)
    }

    fn cost_of<C: CostToGo + ?Sized>(&mut self, cost: &mut C, q: &Pose) -> f64 {
        let mut out = [f64::INFINITY];
        cost.costs(std::slice::from_ref(q), &mut out);
        self.evaluations += 1;
        out[0]
    }

    fn free_finish(&self, checker: &CollisionChecker, from: &Pose, goal: &Pose) -> Option<RsPath> {
        let path = self.rs.shortest_path(from, goal).ok()?;
        checker.path_free(from, &path).then_some(path)
    }

    /// Counts a visit of the cell of `q` and returns the new count.
    fn visit(&mut self, q: &Pose) -> u32 {
        let c = cell(&self.config, self.rho, q);
        let v = self.visits.entry(c).or_insert(0);
        *v += 1;
        *v
    }
}

/// The revisit-guard cell of `q`.
fn cell(config: &PlannerConfig, rho: f64, q: &Pose) -> Cell {
    crate::lattice::cell(config.revisit_cell_rho * rho, config.revisit_heading_bins, q)
}

pub(crate) fn validate_pose(
    which: &'static str,
    q: &Pose,
    checker: &CollisionChecker,
) -> Result<Pose, PlanError> {
    for (field, value) in [("x", q.x), ("y", q.y), ("theta", q.theta)] {
        if !value.is_finite() {
            return Err(PlanError::NonFinitePose { which, field, value });
        }
    }
    let q = Pose::new(q.x, q.y, q.theta);
    if !checker.pose_free(&q) {
        if !inside_bounds(checker, &q) {
            return Err(PlanError::OutOfBounds { which, pose: q });
        }
        return Err(PlanError::InCollision { which, pose: q });
    }
    Ok(q)
}

/// Whether the whole footprint at `q` lies inside the closed bounds (obstacles ignored).
fn inside_bounds(checker: &CollisionChecker, q: &Pose) -> bool {
    let b = checker.bounds();
    match *checker.footprint() {
        Footprint::Point => b.contains([q.x, q.y]),
        Footprint::Disc { radius } => {
            q.x - radius >= b.xmin
                && q.x + radius <= b.xmax
                && q.y - radius >= b.ymin
                && q.y + radius <= b.ymax
        }
        fp @ Footprint::Rectangle { .. } => {
            fp.corners(q).is_some_and(|c| c.iter().all(|p| b.contains(*p)))
        }
    }
}
