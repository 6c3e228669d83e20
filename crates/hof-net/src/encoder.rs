//! The PointNet encoder and the higher-order-function head as candle layers: each is a
//! struct with private tensors, `impl Module`, and a builder `new(cfg, vb)` that names its
//! weights with `vb.pp(..)`.
//!
//! Training runs the encoder through candle's autograd; the head and the generated MLP are
//! too large for a general-purpose optimiser and run through the fused kernels of
//! `crate::step` instead. [`HofHead`] is the same linear map as a candle layer, for reference
//! computations and tests.

use candle_core::{Module, Result, Tensor};
use candle_nn::{Linear, VarBuilder};

use crate::ModelConfig;

/// `max(x, a·x)`: the leaky ReLU for `0 ≤ a < 1`.
fn leaky(x: &Tensor, slope: f64) -> Result<Tensor> {
    if slope == 0.0 { x.relu() } else { x.maximum(&(x * slope)?) }
}

/// A fully connected layer whose weight `[out, in]` and bias `[out]` must already exist in
/// the var builder (hof-net initialises every weight from its own seeded generator).
fn linear(in_dim: usize, out_dim: usize, vb: VarBuilder) -> Result<Linear> {
    for name in ["weight", "bias"] {
        if !vb.contains_tensor(name) {
            return Err(candle_core::Error::CannotFindTensor {
                path: format!("{}.{name}", vb.prefix()),
            });
        }
    }
    let w = vb.get((out_dim, in_dim), "weight")?;
    let b = vb.get(out_dim, "bias")?;
    Ok(Linear::new(w, Some(b)))
}

/// The names and shapes of every encoder tensor, in the fixed order hof-net initialises,
/// stores and optimises them. Names are relative to the `encoder` prefix.
#[must_use]
pub(crate) fn encoder_tensors(cfg: &ModelConfig) -> Vec<(String, Vec<usize>)> {
    let mut out = Vec::new();
    let mut push = |stage: &str, i: usize, fan_in: usize, size: usize| {
        out.push((format!("{stage}.{i}.weight"), vec![size, fan_in]));
        out.push((format!("{stage}.{i}.bias"), vec![size]));
    };
    let mut fan_in = 2;
    let mut prev = 2;
    for (i, &s) in cfg.point_layers.iter().enumerate() {
        push("point", i, fan_in, s);
        prev = fan_in;
        fan_in = s;
    }
    if !cfg.global_layers.is_empty() {
        // The second stage sees the last-but-one point features next to the pooled code.
        fan_in += prev;
        for (i, &s) in cfg.global_layers.iter().enumerate() {
            push("global", i, fan_in, s);
            fan_in = s;
        }
    }
    for (i, &s) in cfg.pool_layers.iter().enumerate() {
        push("pool", i, fan_in, s);
        fan_in = s;
    }
    out
}

/// PointNet over an obstacle point cloud: shared per-point layers, max pool, optionally a
/// second per-point stage on `[point features, pooled code]` and a second max pool, then
/// fully connected layers. Input `[B, N, 2]` (points in [0, 1]²), output `[B, latent]`.
#[derive(Clone, Debug)]
pub struct PointNetEncoder {
    point: Vec<Linear>,
    global: Vec<Linear>,
    pool: Vec<Linear>,
    slope: f64,
}

impl PointNetEncoder {
    /// Builds the encoder from `vb` (tensors `point.{i}.weight`, `point.{i}.bias`,
    /// `global.{i}.*`, `pool.{i}.*`), which must hold every tensor with the shapes `cfg`
    /// implies.
    pub fn new(cfg: &ModelConfig, vb: VarBuilder) -> Result<PointNetEncoder> {
        let shapes = encoder_tensors(cfg);
        let fan_in = |name: &str| {
            shapes.iter().find(|(n, _)| n == name).and_then(|(_, s)| s.get(1).copied()).unwrap_or(0)
        };
        let build = |stage: &str, sizes: &[usize]| -> Result<Vec<Linear>> {
            let vbs = vb.pp(stage);
            sizes
                .iter()
                .enumerate()
                .map(|(i, &s)| linear(fan_in(&format!("{stage}.{i}.weight")), s, vbs.pp(i)))
                .collect()
        };
        Ok(PointNetEncoder {
            point: build("point", &cfg.point_layers)?,
            global: build("global", &cfg.global_layers)?,
            pool: build("pool", &cfg.pool_layers)?,
            slope: cfg.leaky_slope,
        })
    }
}

impl Module for PointNetEncoder {
    fn forward(&self, clouds: &Tensor) -> Result<Tensor> {
        let (b, n, _) = clouds.dims3()?;
        let mut h = clouds.reshape((b * n, 2))?;
        let mut before_last = h.clone();
        for (i, l) in self.point.iter().enumerate() {
            if i + 1 == self.point.len() {
                before_last = h.clone();
            }
            h = leaky(&l.forward(&h)?, self.slope)?;
        }
        let c = h.dim(1)?;
        let mut code = h.reshape((b, n, c))?.max(1)?;
        if !self.global.is_empty() {
            let pooled =
                code.unsqueeze(1)?.broadcast_as((b, n, c))?.contiguous()?.reshape((b * n, c))?;
            h = Tensor::cat(&[&before_last, &pooled], 1)?;
            for l in &self.global {
                h = leaky(&l.forward(&h)?, self.slope)?;
            }
            let c = h.dim(1)?;
            code = h.reshape((b, n, c))?.max(1)?;
        }
        for l in &self.pool {
            code = leaky(&l.forward(&code)?, self.slope)?;
        }
        Ok(code)
    }
}

/// The higher-order-function head as a candle layer: `θ = z · weight + bias`, mapping the
/// latent code `[B, latent]` to all generated weights `[B, 2W² + 12W + 1]`. Note the
/// weight's layout `[latent, generated]` (input first), unlike [`candle_nn::Linear`].
#[derive(Clone, Debug)]
pub struct HofHead {
    weight: Tensor,
    bias: Tensor,
}

impl HofHead {
    /// Builds the head from `vb` (tensors `weight [latent, generated]` and `bias
    /// [generated]`).
    pub fn new(cfg: &ModelConfig, vb: VarBuilder) -> Result<HofHead> {
        let p = cfg.generated_params();
        let weight = vb.get((cfg.latent(), p), "weight")?;
        let bias = vb.get(p, "bias")?;
        Ok(HofHead { weight, bias })
    }
}

impl Module for HofHead {
    fn forward(&self, z: &Tensor) -> Result<Tensor> {
        z.matmul(&self.weight)?.broadcast_add(&self.bias)
    }
}
