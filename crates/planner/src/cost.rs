//! The `CostToGo` trait and its implementations: the generated network (`NetworkCost`),
//! the exact Reeds-Shepp distance (the free-space oracle), the Euclidean distance (an
//! ablation) and `Floored`, any cost-to-go raised to at least the Reeds-Shepp distance.

#[cfg(feature = "network")]
use hof_net::{C2gFunction, Model, NetError};
use rs_curves::{Pose, ReedsShepp};
#[cfg(feature = "network")]
use world::Workspace;

use crate::PlanError;

/// A cost-to-go: the predicted length of the shortest collision-free path from each of a
/// batch of configurations to one goal.
///
/// The planner sets the goal once per trajectory and then asks for the costs of the K
/// candidate poses of every step in one call, so that a network can evaluate them as one
/// matrix product.
pub trait CostToGo {
    /// A short name for reports (`"rs"`, `"network"`, ...).
    fn name(&self) -> &str;

    /// The turning radius this cost-to-go was built for, or `None` when it has none (the
    /// Euclidean distance). The planner refuses a cost-to-go built for another ρ.
    fn rho(&self) -> Option<f64>;

    /// Sets the goal of every following [`CostToGo::costs`] call.
    fn set_goal(&mut self, goal: &Pose);

    /// Writes the cost-to-go of `configs[i]` into `out[i]`, for every `i` below the shorter
    /// of the two lengths. A cost that cannot be computed is written as `f64::INFINITY`;
    /// the planner treats non-finite costs as infeasible. Must not allocate once warmed up.
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]);

    /// Whether a batch costs about what the Reeds-Shepp distances of its poses cost (the RS
    /// and Euclidean distances, the classical heuristic). The search then costs every child
    /// it generates; for an expensive cost-to-go (a network) it defers the call to where a
    /// child reaches the top of the open list (`PlannerConfig::search_lazy`). Default false.
    fn is_cheap(&self) -> bool {
        false
    }
}

impl<T: CostToGo + ?Sized> CostToGo for &mut T {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn rho(&self) -> Option<f64> {
        (**self).rho()
    }
    fn set_goal(&mut self, goal: &Pose) {
        (**self).set_goal(goal);
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        (**self).costs(configs, out);
    }
    fn is_cheap(&self) -> bool {
        (**self).is_cheap()
    }
}

impl<T: CostToGo + ?Sized> CostToGo for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn rho(&self) -> Option<f64> {
        (**self).rho()
    }
    fn set_goal(&mut self, goal: &Pose) {
        (**self).set_goal(goal);
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        (**self).costs(configs, out);
    }
    fn is_cheap(&self) -> bool {
        (**self).is_cheap()
    }
}

/// The cost-to-go a trained `hof_net::Model` generated for one workspace: its
/// `C2gFunction`, which evaluates a batch of poses with three matrix products and allocates
/// nothing once warm, together with the turning radius it was generated for. Needs the `network`
/// feature (on by default), which brings in hof-net and candle.
#[cfg(feature = "network")]
#[derive(Debug, Clone)]
pub struct NetworkCost {
    function: C2gFunction,
    rho: f64,
}

#[cfg(feature = "network")]
impl NetworkCost {
    /// Runs the model's encoder and head on `workspace` once and keeps the generated MLP.
    /// A model trained for another ρ is a [`PlanError::RhoMismatch`]; a model trained on
    /// workspaces of another size, or any other refusal, is a [`PlanError::Network`].
    pub fn new(model: &Model, workspace: &Workspace, rho: f64) -> Result<NetworkCost, PlanError> {
        match model.function(workspace, rho) {
            Ok(function) => Ok(NetworkCost { function, rho }),
            Err(NetError::Incompatible { what: "rho", model, asked, .. }) => {
                Err(PlanError::RhoMismatch {
                    cost: "network".into(),
                    cost_rho: model,
                    planner_rho: asked,
                })
            }
            Err(e) => Err(PlanError::Network(e)),
        }
    }

    /// Wraps a function already generated for turning radius `rho`; the planner trusts
    /// `rho` (prefer [`NetworkCost::new`], which lets the model check it).
    #[must_use]
    pub fn from_function(function: C2gFunction, rho: f64) -> NetworkCost {
        NetworkCost { function, rho }
    }

    /// The generated function (its width, parameter count, head).
    #[must_use]
    pub fn function(&self) -> &C2gFunction {
        &self.function
    }

    /// Lets each step's batch of candidates use up to `lanes` threads of the current rayon
    /// pool ([`C2gFunction::set_lanes`]): the same costs, bit for bit, sooner where the
    /// batch is large enough (W = 256). Default 1.
    pub fn set_lanes(&mut self, lanes: usize) {
        self.function.set_lanes(lanes);
    }
}

#[cfg(feature = "network")]
impl CostToGo for NetworkCost {
    fn name(&self) -> &str {
        "network"
    }
    fn rho(&self) -> Option<f64> {
        Some(self.rho)
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.function.set_goal(goal);
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        self.function.costs(configs, out);
    }
}

/// The exact Reeds-Shepp distance: the true cost-to-go in free space and a lower bound on
/// it everywhere else.
#[derive(Debug, Clone)]
pub struct RsCost {
    rs: ReedsShepp,
    goal: Pose,
}

impl RsCost {
    /// The Reeds-Shepp distance for turning radius `rho` (goal at the origin until set).
    pub fn new(rho: f64) -> Result<RsCost, PlanError> {
        let rs = ReedsShepp::new(rho).map_err(|_| PlanError::InvalidRadius { rho })?;
        Ok(RsCost { rs, goal: Pose::new(0.0, 0.0, 0.0) })
    }
}

impl CostToGo for RsCost {
    fn name(&self) -> &str {
        "rs"
    }
    fn rho(&self) -> Option<f64> {
        Some(self.rs.rho())
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.goal = *goal;
    }
    fn is_cheap(&self) -> bool {
        true
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        rs_distances(&self.rs, configs, &self.goal, out);
    }
}

/// The RS distances from `configs` to `goal` into `out` (the shorter length wins), as the
/// RS cost-to-go gives them: the batched query, bit-identical to `distance` per pose; one
/// it cannot take comes back as NaN (a length never is) and is written as infinity. Also
/// the lazy search's keys.
pub(crate) fn rs_distances(rs: &ReedsShepp, configs: &[Pose], goal: &Pose, out: &mut [f64]) {
    let n = configs.len().min(out.len());
    if let (Some(q), Some(c)) = (configs.get(..n), out.get_mut(..n))
        && rs.distances_to(q, goal, c).is_err()
    {
        for c in c.iter_mut().filter(|c| c.is_nan()) {
            *c = f64::INFINITY;
        }
    }
}

/// The Euclidean distance between positions, blind to heading and to the car's turning
/// radius: an ablation that shows what the learned cost-to-go adds.
#[derive(Debug, Clone)]
pub struct EuclideanCost {
    goal: Pose,
}

impl EuclideanCost {
    /// The Euclidean distance (goal at the origin until set).
    #[must_use]
    pub fn new() -> EuclideanCost {
        EuclideanCost { goal: Pose::new(0.0, 0.0, 0.0) }
    }
}

impl Default for EuclideanCost {
    fn default() -> Self {
        EuclideanCost::new()
    }
}

impl CostToGo for EuclideanCost {
    fn name(&self) -> &str {
        "euclid"
    }
    fn rho(&self) -> Option<f64> {
        None
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.goal = *goal;
    }
    fn is_cheap(&self) -> bool {
        true
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        for (q, c) in configs.iter().zip(out.iter_mut()) {
            let d = q.distance(&self.goal);
            *c = if d.is_finite() { d } else { f64::INFINITY };
        }
    }
}

/// `max(inner, Reeds-Shepp distance)`: the true cost-to-go is never below the free-space
/// Reeds-Shepp distance, so flooring a learned estimate by it can only make the estimate
/// better, and near the goal (where obstacles rarely matter) it is nearly exact.
#[derive(Debug, Clone)]
pub struct Floored<C> {
    inner: C,
    rs: RsCost,
    scratch: Vec<f64>,
    name: String,
}

impl<C: CostToGo> Floored<C> {
    /// Floors `inner` by the Reeds-Shepp distance of its turning radius, or of `rho` when
    /// `inner` has none. Fails when `inner` was built for another ρ than `rho`.
    pub fn new(inner: C, rho: f64) -> Result<Floored<C>, PlanError> {
        if let Some(r) = inner.rho()
            && (r - rho).abs() > 1e-9 * rho.abs().max(1.0)
        {
            return Err(PlanError::RhoMismatch {
                cost: inner.name().to_string(),
                cost_rho: r,
                planner_rho: rho,
            });
        }
        let name = format!("floored({})", inner.name());
        Ok(Floored { inner, rs: RsCost::new(rho)?, scratch: Vec::new(), name })
    }

    /// The cost-to-go being floored.
    #[must_use]
    pub fn inner(&self) -> &C {
        &self.inner
    }
}

impl<C: CostToGo> CostToGo for Floored<C> {
    fn name(&self) -> &str {
        &self.name
    }
    fn rho(&self) -> Option<f64> {
        self.rs.rho()
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.inner.set_goal(goal);
        self.rs.set_goal(goal);
    }
    fn is_cheap(&self) -> bool {
        self.inner.is_cheap()
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        let n = configs.len().min(out.len());
        if self.scratch.len() < n {
            // Grows once to the largest batch; later calls reuse it.
            self.scratch.resize(n, 0.0);
        }
        let (configs, out) = (&configs[..n], &mut out[..n]);
        let floor = &mut self.scratch[..n];
        self.inner.costs(configs, out);
        self.rs.costs(configs, floor);
        for (c, &f) in out.iter_mut().zip(floor.iter()) {
            // A NaN from the inner estimate falls back to the floor; an infinite floor
            // (an invalid pose) stays infinite.
            *c = if c.is_nan() { f } else { c.max(f) };
        }
    }
}
