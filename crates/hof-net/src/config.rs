//! The model and training configurations (profile sections `model` and `train`), with
//! documented defaults and validation that names the field at fault.

use serde::{Deserialize, Serialize};

use crate::NetError;

/// How the generated MLP's output becomes a cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum HeadKind {
    /// The paper's form: the output is the (scaled) cost.
    #[default]
    Plain,
    /// `cost = RS(s, t) · (1 + softplus(output))`: never below the obstacle-free
    /// Reeds-Shepp distance, exact in free space as the output goes to −∞.
    LowerBound,
}

/// What the generated c2g MLP sees of a (start, goal) pair.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum Inputs {
    /// The paper's input: each pose's `(x, y)` normalised to [0, 1] and `(cos θ, sin θ)`,
    /// 8 numbers. The generated MLP must then infer every detour from the weights alone.
    #[default]
    Poses,
    /// The poses and five numbers from the workspace's holonomic distance field to the
    /// goal (`world::HolonomicGrid`, cells of `resolution` metres): the holonomic distance
    /// `D` and the obstacle-free Reeds-Shepp distance `RS` (both scaled like costs), the
    /// detour ratio `max(D / RS − 1, 0)` (capped at 4), and the direction in which `D`
    /// falls fastest, as its cosine and sine relative to the start's heading. 13 numbers.
    /// The field costs one 2-D Dijkstra per goal (beyond the paper).
    Geodesic {
        /// Grid cell size, metres (> 0).
        resolution: f64,
    },
    /// The geodesic inputs and one more number: 1 when the pair's obstacle-free
    /// Reeds-Shepp curve (start to goal) hits an obstacle or leaves the bounds, else 0.
    /// Where it is 0 the RS distance is the true cost; where it is 1 the cost is longer.
    /// A model that cannot tell the two apart hedges between them, which pulls its
    /// detour costs down. 14 numbers; costs one RS curve and an exact collision check per
    /// evaluated configuration (beyond the paper).
    GeodesicBlocked {
        /// Grid cell size, metres (> 0).
        resolution: f64,
    },
}

impl Inputs {
    /// Inputs of the generated MLP.
    #[must_use]
    pub fn pair_features(&self) -> usize {
        match self {
            Inputs::Poses => crate::features::PAIR_FEATURES,
            Inputs::Geodesic { .. } => {
                crate::features::PAIR_FEATURES + crate::features::GEODESIC_FEATURES
            }
            Inputs::GeodesicBlocked { .. } => {
                crate::features::PAIR_FEATURES
                    + crate::features::GEODESIC_FEATURES
                    + crate::features::BLOCKED_FEATURES
            }
        }
    }

    /// The holonomic grid's cell size, for the inputs that have one.
    #[must_use]
    pub fn resolution(&self) -> Option<f64> {
        match *self {
            Inputs::Poses => None,
            Inputs::Geodesic { resolution } | Inputs::GeodesicBlocked { resolution } => {
                Some(resolution)
            }
        }
    }

    /// Whether the inputs include the blocked-curve flag.
    #[must_use]
    pub fn blocked(&self) -> bool {
        matches!(self, Inputs::GeodesicBlocked { .. })
    }

    /// The paper's input.
    #[must_use]
    pub fn is_poses(&self) -> bool {
        *self == Inputs::Poses
    }

    /// The holonomic grid these inputs need for `workspace`: `None` for the paper's.
    pub(crate) fn grid(
        &self,
        workspace: &world::Workspace,
    ) -> Result<Option<world::HolonomicGrid>, NetError> {
        self.grid_with(workspace, world::HolonomicGrid::new)
    }

    /// [`Inputs::grid`] with the grid built by `build`.
    pub(crate) fn grid_with(
        &self,
        workspace: &world::Workspace,
        build: fn(&world::Workspace, f64) -> Result<world::HolonomicGrid, world::WorldError>,
    ) -> Result<Option<world::HolonomicGrid>, NetError> {
        match self.resolution() {
            None => Ok(None),
            Some(resolution) => {
                build(workspace, resolution).map(Some).map_err(|e| NetError::InvalidConfig {
                    field: "model.inputs.resolution",
                    value: format!("{resolution} ({e})"),
                    reason: "the workspace's holonomic grid cannot be built",
                })
            }
        }
    }

    /// The exact collision checker the blocked-curve flag needs for `workspace` (`None` for
    /// inputs without it).
    pub(crate) fn checker(
        &self,
        workspace: &world::Workspace,
        rho: f64,
    ) -> Result<Option<world::CollisionChecker>, NetError> {
        if !self.blocked() {
            return Ok(None);
        }
        world::CollisionChecker::new(workspace, rho).map(Some).map_err(|e| {
            NetError::InvalidConfig {
                field: "model.inputs",
                value: format!("GeodesicBlocked ({e})"),
                reason: "the workspace's collision checker cannot be built",
            }
        })
    }
}

/// The training loss over a step's pairs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum Loss {
    /// Mean squared error of the scaled costs, the paper's loss.
    #[default]
    Mse,
    /// Mean squared relative error, `((prediction − cost) / max(cost, floor))²` with
    /// `floor` in metres. Every pair counts by its relative error, so the short pairs, whose
    /// costs are small and whose absolute errors MSE barely sees, get the same attention as
    /// the long ones; `floor` keeps pairs next to the goal (cost → 0) from dominating.
    Relative {
        /// Costs below this many metres are weighted as if they were this long.
        floor: f64,
    },
    /// Squared error with an overestimate weighted `over` times an underestimate of the same
    /// size (expectile regression): the network learns the `1 / (1 + over)` expectile of
    /// the costs, below their mean for `over > 1`. The tree costs are upper bounds on the
    /// true ones, and a search heuristic that overestimates passes by shorter paths, so a
    /// model that leans low suits both.
    Expectile {
        /// Weight of an overestimate; finite and >= 1 (1 is the mean squared error).
        over: f64,
    },
}

/// The architecture: PointNet encoder, linear higher-order-function head and the generated
/// c2g MLP `d → W → W → W → 1` (ReLU), `d` = 8 or 13 by [`ModelConfig::inputs`].
///
/// The encoder runs a shared per-point MLP (`point_layers`) over the obstacle point cloud
/// and max-pools it. With `global_layers` non-empty it then concatenates, for every point,
/// the output of the last-but-one point layer with the pooled code, runs a second per-point
/// MLP and max-pools again (the authors' two-stage PointNet). `pool_layers` are fully
/// connected layers on the pooled code. Every layer is followed by a leaky ReLU. The last
/// layer's size is the latent size; the head maps the latent code linearly to all
/// `2W² + (d + 4)W + 1` weights and biases of the generated MLP.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// Width W of the generated MLP's three hidden layers. Default 256 (the paper's).
    pub width: usize,
    /// Per-point layer sizes of the first PointNet stage. Default `[128, 128, 256]`.
    pub point_layers: Vec<usize>,
    /// Per-point layer sizes of the second stage (empty: single stage). Default
    /// `[256, 256, 256]`.
    pub global_layers: Vec<usize>,
    /// Fully connected layers after the last max pool. Default `[]`.
    pub pool_layers: Vec<usize>,
    /// Negative slope of the encoder's leaky ReLU. Default 0.01.
    pub leaky_slope: f64,
    /// Points in the obstacle cloud the encoder sees. Clouds with another count are resampled
    /// cyclically to it. Default 512.
    pub points_per_cloud: usize,
    /// Seed of the point cloud drawn from a workspace at inference
    /// ([`crate::Model::function`]). Default 0.
    pub cloud_seed: u64,
    /// How the output becomes a cost. Default [`HeadKind::Plain`].
    pub head: HeadKind,
    /// Standard deviation of the workspace-dependent part of the generated weights at
    /// initialisation, relative to each generated layer's He scale. Default 0.5.
    pub head_init_scale: f64,
    /// What the generated MLP sees. Default [`Inputs::Poses`], the paper's; left out of the
    /// serialised form when it is the default.
    #[serde(skip_serializing_if = "Inputs::is_poses")]
    pub inputs: Inputs,
}

impl Default for ModelConfig {
    fn default() -> Self {
        ModelConfig {
            width: 256,
            point_layers: vec![128, 128, 256],
            global_layers: vec![256, 256, 256],
            pool_layers: Vec::new(),
            leaky_slope: 0.01,
            points_per_cloud: 512,
            cloud_seed: 0,
            head: HeadKind::Plain,
            head_init_scale: 0.5,
            inputs: Inputs::Poses,
        }
    }
}

impl ModelConfig {
    /// The latent size: the last encoder layer's width.
    #[must_use]
    pub fn latent(&self) -> usize {
        self.pool_layers
            .last()
            .or(self.global_layers.last())
            .or(self.point_layers.last())
            .copied()
            .unwrap_or(0)
    }

    /// Number of weights and biases of the generated MLP: `2W² + (d + 4)W + 1`.
    #[must_use]
    pub fn generated_params(&self) -> usize {
        self.layout().params()
    }

    /// Inputs of the generated MLP, `d`.
    #[must_use]
    pub fn pair_features(&self) -> usize {
        self.inputs.pair_features()
    }

    pub(crate) fn layout(&self) -> crate::mlp::Layout {
        crate::mlp::Layout::new(self.width, self.pair_features())
    }

    /// Checks every size; the error names the field and its value.
    pub fn validate(&self) -> Result<(), NetError> {
        let bad =
            |field, value: String, reason| Err(NetError::InvalidConfig { field, value, reason });
        if self.width == 0 || self.width > 4096 {
            return bad("model.width", self.width.to_string(), "must be in 1..=4096");
        }
        if self.point_layers.is_empty() {
            return bad("model.point_layers", "[]".into(), "the encoder needs at least one layer");
        }
        if !self.global_layers.is_empty() && self.point_layers.len() < 2 {
            return bad(
                "model.point_layers",
                format!("{:?}", self.point_layers),
                "a second stage concatenates the last-but-one point layer: give at least two",
            );
        }
        for (field, layers) in [
            ("model.point_layers", &self.point_layers),
            ("model.global_layers", &self.global_layers),
            ("model.pool_layers", &self.pool_layers),
        ] {
            if layers.iter().any(|&s| s == 0 || s > 8192) {
                return bad(field, format!("{layers:?}"), "every layer size must be in 1..=8192");
            }
        }
        if !(self.leaky_slope.is_finite() && (0.0..1.0).contains(&self.leaky_slope)) {
            return bad("model.leaky_slope", self.leaky_slope.to_string(), "must be in [0, 1)");
        }
        if self.points_per_cloud == 0 || self.points_per_cloud > 1 << 20 {
            return bad(
                "model.points_per_cloud",
                self.points_per_cloud.to_string(),
                "must be in 1..=1048576",
            );
        }
        if !(self.head_init_scale.is_finite() && self.head_init_scale >= 0.0) {
            return bad(
                "model.head_init_scale",
                self.head_init_scale.to_string(),
                "must be finite and ≥ 0",
            );
        }
        if let Some(resolution) = self.inputs.resolution()
            && !(resolution.is_finite() && resolution > 0.0)
        {
            return bad(
                "model.inputs.resolution",
                resolution.to_string(),
                "the grid cell size must be finite and > 0",
            );
        }
        let head = self.latent().saturating_mul(self.generated_params());
        if head > 1 << 31 {
            return bad(
                "model.width",
                self.width.to_string(),
                "latent × generated parameters exceeds 2³¹ head weights",
            );
        }
        Ok(())
    }
}

/// The learning-rate schedule, as a factor of [`TrainConfig::lr`] by step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LrSchedule {
    /// The same rate every step.
    Constant,
    /// Linear warm-up over `warmup_steps`, then cosine decay to `final_fraction · lr` at
    /// [`TrainConfig::steps`].
    Cosine {
        /// Steps of linear warm-up from `lr / warmup_steps`.
        warmup_steps: u64,
        /// Fraction of `lr` reached at the last step.
        final_fraction: f64,
    },
    /// Multiply the rate by `factor` every `every` steps.
    Step {
        /// Interval in steps.
        every: u64,
        /// Factor, in (0, 1].
        factor: f64,
    },
}

impl LrSchedule {
    /// The learning-rate factor at 0-based `step` of `total`.
    #[must_use]
    pub fn factor(&self, step: u64, total: u64) -> f64 {
        match *self {
            LrSchedule::Constant => 1.0,
            LrSchedule::Cosine { warmup_steps, final_fraction } => {
                if step < warmup_steps {
                    return (step + 1) as f64 / warmup_steps as f64;
                }
                let span = total.saturating_sub(warmup_steps).max(1) as f64;
                let t = ((step - warmup_steps) as f64 / span).min(1.0);
                final_fraction
                    + (1.0 - final_fraction) * 0.5 * (1.0 + (std::f64::consts::PI * t).cos())
            }
            LrSchedule::Step { every, factor } => {
                let k = step.checked_div(every).unwrap_or(0);
                factor.powi(i32::try_from(k).unwrap_or(i32::MAX))
            }
        }
    }
}

/// The training loop: optimiser, batches, schedule, validation, early stopping,
/// checkpoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Optimiser steps at most. Default 2000.
    pub steps: u64,
    /// Stop after this many seconds of training even if `steps` are not done (`None`: no
    /// limit). The steps taken are still deterministic; only where it stops depends on the
    /// clock. Default `None`.
    pub time_limit_s: Option<f64>,
    /// Workspaces per step (each with its own generated MLP). Default 4.
    pub workspaces_per_step: usize,
    /// Pairs drawn from each workspace per step (all of them when it has fewer). Default
    /// 4096.
    pub pairs_per_workspace: usize,
    /// The loss. Default [`Loss::Mse`]; validation, early stopping and the best checkpoint
    /// use the same loss.
    pub loss: Loss,
    /// Peak learning rate of Adam for the plain head. Default 1e-3.
    pub lr: f64,
    /// Peak learning rate of Adam when the model has the lower-bound head (`None`: `lr`).
    /// That head is steeper: at the plain head's 1e-3 its validation loss can stop falling
    /// after a hundred steps, at 3e-4 it trains to the end (measured on `quick`). Default
    /// `Some(3e-4)`.
    pub lower_bound_lr: Option<f64>,
    /// Learning-rate schedule. Default cosine with 100 warm-up steps down to 5 %.
    pub schedule: LrSchedule,
    /// Adam's β₁. Default 0.9.
    pub beta1: f64,
    /// Adam's β₂. Default 0.999.
    pub beta2: f64,
    /// Adam's ε. Default 1e-8.
    pub eps: f64,
    /// Decoupled weight decay (AdamW; 0 is plain Adam). Default 0.
    pub weight_decay: f64,
    /// Clip the gradient at the generated weights to this L2 norm per step (`None`: no
    /// clipping). Every other gradient is linear in it, so this clips the whole step.
    /// Default `None`.
    pub grad_clip: Option<f64>,
    /// Penalty `λ · o²` per pair on the raw output `o` of the lower-bound head (ignored by the
    /// plain head). Pairs whose cost equals the Reeds-Shepp bound push `o` down without
    /// end, and below about −10 softplus' gradient vanishes and the head stops learning;
    /// the penalty holds `o` near −7 for such pairs (softplus ≈ 0.1 % of RS). Default 1e-8.
    pub lower_bound_penalty: f64,
    /// With `Some(c)`, the lower-bound penalty is a hinge, `λ · min(0, o + c)²`: it leaves
    /// `o` free above −c (softplus(−c) of RS is the error it allows where cost = RS, 0.09 %
    /// at c = 7) and holds it there firmly, so that λ can be large enough to stop the
    /// collapse towards −∞ without pulling the obstacle-free pairs up. `None`, the default,
    /// is the quadratic `λ · o²`. Finite and > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_bound_margin: Option<f64>,
    /// Validate every this many steps (and at the end). Default 200.
    pub val_every: u64,
    /// Pairs per validation workspace (a fixed seeded subset). Default 4096.
    pub val_pairs_per_workspace: usize,
    /// Fraction of the training workspaces held out for validation when the dataset has no
    /// separate validation split. Default 0.1.
    pub val_fraction: f64,
    /// Stop after this many validations without a relative improvement of
    /// `min_improvement` (0: never stop early). Default 10.
    pub patience: u64,
    /// Relative improvement of the validation loss that counts. Default 0.001.
    pub min_improvement: f64,
    /// Write a checkpoint every this many steps (and at the end). Default 500.
    pub checkpoint_every: u64,
    /// Write a row of the loss curve every this many steps. Default 10.
    pub log_every: u64,
    /// Prepared training data kept in memory, MiB. Default 4096.
    pub cache_mib: usize,
    /// Train on each workspace's reflections too (`hof_net::Mirrored`: left–right,
    /// top–bottom and both, the pairs reflected with it and the costs the same), four
    /// workspaces for each one generated at no cost in trees. Validation stays on the
    /// workspaces as drawn. Default false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirrors: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            steps: 2000,
            time_limit_s: None,
            workspaces_per_step: 4,
            pairs_per_workspace: 4096,
            loss: Loss::Mse,
            lr: 1e-3,
            lower_bound_lr: Some(3e-4),
            schedule: LrSchedule::Cosine { warmup_steps: 100, final_fraction: 0.05 },
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
            grad_clip: None,
            lower_bound_penalty: 1e-8,
            lower_bound_margin: None,
            val_every: 200,
            val_pairs_per_workspace: 4096,
            val_fraction: 0.1,
            patience: 10,
            min_improvement: 0.001,
            checkpoint_every: 500,
            log_every: 10,
            cache_mib: 4096,
            mirrors: false,
        }
    }
}

impl TrainConfig {
    /// Checks every field; the error names the field and its value.
    pub fn validate(&self) -> Result<(), NetError> {
        let bad =
            |field, value: String, reason| Err(NetError::InvalidConfig { field, value, reason });
        for (field, v) in [
            ("train.steps", self.steps),
            ("train.val_every", self.val_every),
            ("train.checkpoint_every", self.checkpoint_every),
            ("train.log_every", self.log_every),
        ] {
            if v == 0 {
                return bad(field, "0".into(), "must be at least 1");
            }
        }
        for (field, v) in [
            ("train.workspaces_per_step", self.workspaces_per_step),
            ("train.pairs_per_workspace", self.pairs_per_workspace),
            ("train.val_pairs_per_workspace", self.val_pairs_per_workspace),
        ] {
            if v == 0 || v > 1 << 24 {
                return bad(field, v.to_string(), "must be in 1..=16777216");
            }
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return bad("train.lr", self.lr.to_string(), "must be finite and > 0");
        }
        if let Loss::Relative { floor } = self.loss
            && !(floor.is_finite() && floor > 0.0)
        {
            return bad("train.loss.floor", floor.to_string(), "must be finite and > 0 metres");
        }
        if let Loss::Expectile { over } = self.loss
            && !(over.is_finite() && over >= 1.0)
        {
            return bad("train.loss.over", over.to_string(), "must be finite and >= 1");
        }
        if let Some(lr) = self.lower_bound_lr
            && !(lr.is_finite() && lr > 0.0)
        {
            return bad("train.lower_bound_lr", lr.to_string(), "must be finite and > 0 (or None)");
        }
        for (field, v) in [("train.beta1", self.beta1), ("train.beta2", self.beta2)] {
            if !(0.0..1.0).contains(&v) {
                return bad(field, v.to_string(), "must be in [0, 1)");
            }
        }
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return bad("train.eps", self.eps.to_string(), "must be finite and > 0");
        }
        if !(self.lower_bound_penalty.is_finite() && self.lower_bound_penalty >= 0.0) {
            return bad(
                "train.lower_bound_penalty",
                self.lower_bound_penalty.to_string(),
                "must be finite and ≥ 0",
            );
        }
        if let Some(c) = self.lower_bound_margin
            && !(c.is_finite() && c > 0.0)
        {
            return bad(
                "train.lower_bound_margin",
                c.to_string(),
                "must be finite and > 0 (or None)",
            );
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return bad(
                "train.weight_decay",
                self.weight_decay.to_string(),
                "must be finite and ≥ 0",
            );
        }
        if let Some(c) = self.grad_clip
            && !(c.is_finite() && c > 0.0)
        {
            return bad("train.grad_clip", c.to_string(), "must be finite and > 0 (or None)");
        }
        if let Some(t) = self.time_limit_s
            && !(t.is_finite() && t > 0.0)
        {
            return bad("train.time_limit_s", t.to_string(), "must be finite and > 0 (or None)");
        }
        if !(self.val_fraction.is_finite() && (0.0..1.0).contains(&self.val_fraction)) {
            return bad("train.val_fraction", self.val_fraction.to_string(), "must be in [0, 1)");
        }
        if !(self.min_improvement.is_finite() && self.min_improvement >= 0.0) {
            return bad(
                "train.min_improvement",
                self.min_improvement.to_string(),
                "must be finite and ≥ 0",
            );
        }
        match self.schedule {
            LrSchedule::Constant => {}
            LrSchedule::Cosine { final_fraction, .. } => {
                if !(final_fraction.is_finite() && (0.0..=1.0).contains(&final_fraction)) {
                    return bad(
                        "train.schedule.final_fraction",
                        final_fraction.to_string(),
                        "must be in [0, 1]",
                    );
                }
            }
            LrSchedule::Step { every, factor } => {
                if every == 0 {
                    return bad("train.schedule.every", "0".into(), "must be at least 1");
                }
                if !(factor.is_finite() && factor > 0.0 && factor <= 1.0) {
                    return bad("train.schedule.factor", factor.to_string(), "must be in (0, 1]");
                }
            }
        }
        Ok(())
    }

    /// The peak learning rate for a model with `head`.
    #[must_use]
    pub fn peak_lr(&self, head: HeadKind) -> f64 {
        match head {
            HeadKind::Plain => self.lr,
            HeadKind::LowerBound => self.lower_bound_lr.unwrap_or(self.lr),
        }
    }

    /// The learning rate of 0-based `step` for a model with `head`.
    #[must_use]
    pub fn lr_at(&self, step: u64, head: HeadKind) -> f64 {
        self.peak_lr(head) * self.schedule.factor(step, self.steps)
    }
}
