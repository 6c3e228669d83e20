//! `PlannerConfig`: the control set, stopping rules, oscillation guard and output density.

use serde::{Deserialize, Serialize};

use crate::PlanError;

/// Upper bound of `PlannerConfig::search_expansions`: each expansion can store up to K
/// nodes, so this bounds the search's memory.
const MAX_SEARCH_EXPANSIONS: usize = 1_000_000;

/// Settings of the c2g planner. Lengths are in units of the turning radius ρ, so one config
/// fits every car; every field has a documented default.
///
/// The control set has `curvature_levels × (1 + reverse) × step_lengths_rho.len()` members
/// (K = 9 × 2 × 2 = 36 by default); every step evaluates the cost-to-go of all the
/// collision-free ones in one batch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerConfig {
    /// Number of steering curvatures, evenly spaced over `[-1/ρ, 1/ρ]`; must be odd (so that
    /// straight driving is one of them) and at least 3 (so that full left and right turns,
    /// the Reeds-Shepp arcs, are). Default 9.
    pub curvature_levels: usize,
    /// Arc lengths of one step, in units of ρ, each in `(0, 10]`. Longer steps first break
    /// ties toward progress. Default `[0.5, 0.25]`.
    pub step_lengths_rho: Vec<f64>,
    /// Whether reverse gear is sampled too (a Reeds-Shepp car; false gives a Dubins car).
    /// Default true.
    pub reverse: bool,
    /// Score a control by `|step length| + c2g(next pose)` (the paper's
    /// argmin l(q,u) + L*(q')) instead of by `c2g(next pose)` alone. With exact costs the sum
    /// is what makes mixed step lengths optimal. Default true.
    pub add_step_length: bool,
    /// Stop stepping and try the exact Reeds-Shepp finish once the predicted cost-to-go of
    /// the current pose is below this, in units of ρ. Default 1.0.
    pub stop_cost_rho: f64,
    /// Stop once the position is within this distance of the goal's (units of ρ) and the
    /// heading within `stop_heading_rad`. Default 0.1.
    pub stop_position_rho: f64,
    /// Heading tolerance of that stop rule, radians. Default 0.1.
    pub stop_heading_rad: f64,
    /// Try the exact Reeds-Shepp finish (analytic expansion, as in Hybrid A*) before every
    /// `expand_every`-th step, the first included; 0 tries it only when a stop rule fires.
    /// One attempt (an RS path and its swept check, a few µs) costs far less than a network
    /// step, and a collision-free RS path is the shortest way from where the car is, so the
    /// default tries it before every step. Default 1.
    pub expand_every: usize,
    /// Cap on the number of steps. Default 400.
    pub max_steps: usize,
    /// Side of the position cells of the revisit guard, in units of ρ. Default 0.25.
    pub revisit_cell_rho: f64,
    /// Heading bins of the revisit guard over a full turn. Default 16.
    pub revisit_heading_bins: u32,
    /// Score penalty per earlier visit of a candidate's cell, in units of ρ; it pushes the
    /// car out of cycles. Default 0.5.
    pub revisit_penalty_rho: f64,
    /// Fail with an oscillation once the car enters one cell more often than this.
    /// Default 3.
    pub max_revisits: u32,
    /// Fail as stalled when this many steps in a row bring the cost-to-go no lower than the
    /// lowest seen so far (a local minimum the revisit penalty does not get out of); 0
    /// turns the check off. Default 100.
    pub stall_steps: usize,
    /// Spacing of the dense trajectory samples, in units of ρ (5 cm at ρ = 1 m).
    /// Default 0.05.
    pub sample_step_rho: f64,
    /// Budget of the best-first search fallback (beyond the paper), in node expansions;
    /// 0 switches it off, so that the planner is the paper's greedy descent. When the greedy
    /// descent fails with `Stalled`, `Oscillation`, `StepCap` or `NoFeasibleControl`, a
    /// weighted A* search runs from the start over the same control lattice (the K controls,
    /// every arc checked exactly), ordered by `g + search_weight · c2g` with g the length
    /// driven, duplicates merged on the revisit guard's cells (the lowest g kept), the exact
    /// Reeds-Shepp finish tried at every node it pops (with `expand_every = 0` only where a
    /// stop rule fires), and at most this many nodes popped. At most 1,000,000. Default 0.
    pub search_expansions: usize,
    /// Weight of the cost-to-go in the search's priority `g + weight · c2g` (weighted A*:
    /// 1 is plain A*, larger trades length for fewer expansions); finite and >= 1.
    /// Default 1.5.
    pub search_weight: f64,
    /// Run the search from the start at once instead of as the greedy descent's fallback:
    /// a Hybrid-A*-like planner over the same lattice with the cost-to-go as its heuristic.
    /// It costs more network calls than a greedy run that succeeds, and it avoids the long,
    /// gear-switching paths a greedy run can end with along a wall. Needs
    /// `search_expansions > 0`. Default false.
    pub search_first: bool,
    /// Defer an expensive cost-to-go in the search (lazy evaluation; beyond the paper): a
    /// child enters the open list keyed by `g + search_weight · RS`, the Reeds-Shepp
    /// distance to the goal (a lower bound on any true cost-to-go, and on the lower-bound
    /// head's estimate), and is costed only when it first reaches the top. There it tries
    /// the exact Reeds-Shepp finish, and where that is blocked it is costed (with the
    /// deferred nodes next in line, `search_lazy_batch`) and goes back in under its true
    /// priority. A child the search never reaches is never costed,
    /// and a goal reached by a free Reeds-Shepp finish from a child needs no network call
    /// at all. Costs-to-go that say they are cheap (`CostToGo::is_cheap`: RS, Euclidean,
    /// classical) are always costed at once. Default true.
    pub search_lazy: bool,
    /// How many deferred nodes a lazy search costs in one call: the first popped with a
    /// blocked finish, and the deferred nodes next in the open list, each popped and its
    /// finish tried in turn, up to this many. A batch of a few costs a network little more
    /// than one pose does (a network call has a fixed part, and its matrix products run
    /// faster on several rows); 1 costs each node alone. A free finish found in a batch waits
    /// for its node's turn, so the batch size changes the calls, not the trajectory. 1 to
    /// 256. Default 8.
    pub search_lazy_batch: usize,
    /// How many more nodes the search pops after its first solution, looking for a shorter
    /// one: each popped node tries its finish as before, the shortest trajectory found is
    /// kept, and a node no shorter way can pass through (its g plus its Reeds-Shepp
    /// distance, a lower bound, at least the best length; see `search_refine_trust`) is
    /// passed over. Pops count as for the budget, which still holds (a lazy search ends the
    /// batch of deferred nodes it is popping). 0 ends the search at its first solution
    /// (weighted A*). At most 1,000,000. Default 0.
    pub search_refine: usize,
    /// How far refining (`search_refine`) trusts the cost-to-go over the Reeds-Shepp
    /// distance when it passes nodes over: a node is passed over once
    /// `g + RS + trust · max(0, c2g − RS)` is at least the best length. 0 passes over only
    /// the nodes that no shorter way can pass through (g + RS, a lower bound); 1 trusts the
    /// estimate, floored at RS; a node not yet costed (a lazy search's) is judged by its RS
    /// distance. With a cost-to-go that estimates detours, a little trust passes over the
    /// nodes behind obstacles and leaves the refining pops to those that can still shorten
    /// the trajectory; full trust also passes over the shorter ways it overestimates. A cost
    /// never above RS (the RS cost itself, the Euclidean one) refines the same at any trust.
    /// In `[0, 1]`. Default 0.
    pub search_refine_trust: f64,
    /// Settings to plan again with, from the start, when these fail to plan (a planning
    /// failure: stalled, oscillation, step cap, no feasible control, search exhausted); its
    /// own `fallback` may name a third, up to `MAX_FALLBACKS` deep. The typical chain is a
    /// search on a coarse lattice, which is fast where it gets through, then one on the fine
    /// lattice for the tight places the coarse arcs cannot enter (see
    /// [`PlannerConfig::coarse_to_fine`]). An invalid input fails at once, without a
    /// fallback. Default none.
    pub fallback: Option<Box<PlannerConfig>>,
    /// Cut a planned trajectory's detours short (beyond the paper, as a path smoother
    /// would): the shortest chain from start to goal whose pieces are arcs as driven or
    /// collision-free Reeds-Shepp curves between waypoints along it (the poses where arcs
    /// meet, and see `shortcut_spacing_rho`), with at most this many collision checks per
    /// waypoint (the cheapest candidate curves first). A greedy descent that loops or
    /// zig-zags along a wall comes out as the curves it circled round; a trajectory with
    /// nothing to cut costs a few RS lengths per waypoint. 0 keeps
    /// the trajectory as planned (the paper's planner). Applied once, by the configuration
    /// that planned the trajectory; at most 1,024. Default 64.
    pub shortcut_checks: usize,
    /// Where the shortcuts may leave the trajectory, besides the poses where arcs meet:
    /// every arc longer than this (in units of ρ) is cut into equal parts no longer than
    /// it (at most 64 parts an arc, so parts of an arc over 64 times this are longer), so
    /// that a shortcut may leave a long Reeds-Shepp finish part way. No pair of waypoints
    /// on the exact finish is tried: a part of a shortest path is one. 0 keeps to the
    /// poses where arcs meet (the shortcuts before session 16); otherwise finite and in
    /// [0.05, 100]. Default 0.5.
    pub shortcut_spacing_rho: f64,
}

/// The `search_refine` of [`PlannerConfig::coarse_to_fine`]'s two searches.
const COARSE_TO_FINE_REFINE: usize = 32;

/// How many fallbacks a `PlannerConfig` may chain.
pub const MAX_FALLBACKS: usize = 4;

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            curvature_levels: 9,
            step_lengths_rho: vec![0.5, 0.25],
            reverse: true,
            add_step_length: true,
            stop_cost_rho: 1.0,
            stop_position_rho: 0.1,
            stop_heading_rad: 0.1,
            expand_every: 1,
            max_steps: 400,
            revisit_cell_rho: 0.25,
            revisit_heading_bins: 16,
            revisit_penalty_rho: 0.5,
            max_revisits: 3,
            stall_steps: 100,
            sample_step_rho: 0.05,
            search_expansions: 0,
            search_weight: 1.5,
            search_first: false,
            search_lazy: true,
            search_lazy_batch: 8,
            search_refine: 0,
            search_refine_trust: 0.0,
            fallback: None,
            shortcut_checks: 64,
            shortcut_spacing_rho: 0.5,
        }
    }
}

impl PlannerConfig {
    /// A fast planner beyond the paper: the best-first search run first on a coarse lattice
    /// (steps of 1ρ at 5 curvatures, K = 10), which reaches most goals in a few dozen network
    /// calls, with the default fine-lattice search (K = 36) as its fallback for the tight
    /// places the coarse arcs cannot enter. Each popped node tries the exact Reeds-Shepp
    /// finish, as in Hybrid A*, and each search pops 32 more nodes after its first solution
    /// (`search_refine`): on session 11's 96 + 96 problems that halved the length it gives
    /// away to Hybrid A* (2.3 → 1.0 % on five obstacles, 2.1 → 1.1 % in clutter) for
    /// about 0.1 ms more on five obstacles and nothing in clutter. `expansions` is the
    /// budget of each of the two searches.
    #[must_use]
    pub fn coarse_to_fine(expansions: usize) -> PlannerConfig {
        PlannerConfig { search_expansions: expansions, search_first: true, ..Self::default() }
            .refined_coarse_first(expansions)
    }

    /// This configuration as the fine end of [`PlannerConfig::coarse_to_fine`]'s chain:
    /// [`PlannerConfig::coarse_first`] with both searches refining their first solution by
    /// the preset's 32 pops.
    #[must_use]
    pub fn refined_coarse_first(self, expansions: usize) -> PlannerConfig {
        PlannerConfig { search_refine: COARSE_TO_FINE_REFINE, ..self }.coarse_first(expansions)
    }

    /// This configuration behind a coarse-lattice search: the returned one searches from
    /// the start, with at most `expansions` expansions, on 1ρ steps at 5 curvatures (K = 10
    /// with both gears, 5 without `reverse`), with this one's other settings, and falls back
    /// to `self` where that search fails.
    #[must_use]
    pub fn coarse_first(self, expansions: usize) -> PlannerConfig {
        PlannerConfig {
            curvature_levels: 5,
            step_lengths_rho: vec![1.0],
            search_expansions: expansions,
            search_first: true,
            fallback: Some(Box::new(self.clone())),
            ..self
        }
    }

    /// This configuration and its fallbacks, in the order they are tried.
    pub fn chain(&self) -> impl Iterator<Item = &PlannerConfig> {
        std::iter::successors(Some(self), |c| c.fallback.as_deref())
    }

    /// Applies `f` to this configuration and to each of its fallbacks, in order.
    pub fn for_each_in_chain(&mut self, mut f: impl FnMut(&mut PlannerConfig)) {
        let mut link = Some(self);
        while let Some(c) = link {
            f(c);
            link = c.fallback.as_deref_mut();
        }
    }

    /// Number of controls sampled per step (K).
    #[must_use]
    pub fn controls_per_step(&self) -> usize {
        self.curvature_levels * if self.reverse { 2 } else { 1 } * self.step_lengths_rho.len()
    }

    /// Checks every field of this configuration and of its fallbacks, naming the first one
    /// out of range (inside `PlanError::InvalidFallback` where it lies in a fallback).
    pub fn validate(&self) -> Result<(), PlanError> {
        let fallbacks = self.chain().take(MAX_FALLBACKS + 2).count() - 1;
        if fallbacks > MAX_FALLBACKS {
            return Err(PlanError::InvalidConfig {
                field: "fallback",
                value: format!("{fallbacks} or more chained"),
                reason: "at most 4 fallbacks may be chained",
            });
        }
        for (depth, c) in self.chain().enumerate() {
            c.validate_fields().map_err(|e| match depth {
                0 => e,
                _ => PlanError::InvalidFallback { depth, source: Box::new(e) },
            })?;
        }
        Ok(())
    }

    /// `validate` for the fields of this configuration alone.
    fn validate_fields(&self) -> Result<(), PlanError> {
        fn bad(field: &'static str, value: impl ToString, reason: &'static str) -> PlanError {
            PlanError::InvalidConfig { field, value: value.to_string(), reason }
        }
        if self.curvature_levels < 3 || self.curvature_levels.is_multiple_of(2) {
            return Err(bad("curvature_levels", self.curvature_levels, "must be odd and >= 3"));
        }
        if self.curvature_levels > 1001 {
            return Err(bad("curvature_levels", self.curvature_levels, "must be <= 1001"));
        }
        if self.step_lengths_rho.is_empty() || self.step_lengths_rho.len() > 16 {
            return Err(bad("step_lengths_rho", "[]", "needs 1 to 16 lengths"));
        }
        for &l in &self.step_lengths_rho {
            if !(l.is_finite() && l > 0.0 && l <= 10.0) {
                return Err(bad("step_lengths_rho", l, "each length must be in (0, 10]"));
            }
        }
        let positive = [
            ("stop_cost_rho", self.stop_cost_rho),
            ("stop_position_rho", self.stop_position_rho),
            ("stop_heading_rad", self.stop_heading_rad),
            ("revisit_cell_rho", self.revisit_cell_rho),
            ("sample_step_rho", self.sample_step_rho),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v, "must be finite and > 0"));
            }
        }
        if !(self.revisit_penalty_rho.is_finite() && self.revisit_penalty_rho >= 0.0) {
            return Err(bad(
                "revisit_penalty_rho",
                self.revisit_penalty_rho,
                "must be finite and >= 0",
            ));
        }
        if self.max_steps == 0 || self.max_steps > 1_000_000 {
            return Err(bad("max_steps", self.max_steps, "must be in 1..=1000000"));
        }
        if self.revisit_heading_bins == 0 || self.revisit_heading_bins > 3600 {
            return Err(bad(
                "revisit_heading_bins",
                self.revisit_heading_bins,
                "must be in 1..=3600",
            ));
        }
        if self.max_revisits == 0 {
            return Err(bad("max_revisits", self.max_revisits, "must be >= 1"));
        }
        if self.search_expansions > MAX_SEARCH_EXPANSIONS {
            return Err(bad("search_expansions", self.search_expansions, "must be <= 1000000"));
        }
        crate::trajectory::validate_shortcuts(self.shortcut_checks, self.shortcut_spacing_rho)?;
        if self.search_refine > MAX_SEARCH_EXPANSIONS {
            return Err(bad("search_refine", self.search_refine, "must be <= 1000000"));
        }
        if !(0.0..=1.0).contains(&self.search_refine_trust) {
            return Err(bad("search_refine_trust", self.search_refine_trust, "must be in [0, 1]"));
        }
        if !(1..=256).contains(&self.search_lazy_batch) {
            return Err(bad("search_lazy_batch", self.search_lazy_batch, "must be in 1..=256"));
        }
        if !(self.search_weight.is_finite() && self.search_weight >= 1.0) {
            return Err(bad("search_weight", self.search_weight, "must be finite and >= 1"));
        }
        Ok(())
    }
}
