//! Gradient check: the hand-written training gradients (generated MLP backward, rank-B head
//! gradient, surrogate-loss encoder gradient) against central finite differences and
//! against candle's autograd run on the whole network as one graph.

use candle_core::{D, Device, Module, Tensor, Var};
use candle_nn::VarBuilder;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

use crate::data::{Prepared, choose, loss_floor, loss_over};
use crate::encoder::{HofHead, PointNetEncoder};
use crate::features::CostScale;
use crate::params::Params;
use crate::step::{AdamState, StepBatch, Trainable, pair_weight};
use crate::{HeadKind, Loss, ModelConfig, NetError, WorkspaceSamples};

/// How well the training gradients agree with two independent references.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GradientCheck {
    /// The loss at the checked parameters.
    pub loss: f64,
    /// Parameters probed by finite differences.
    pub probes: usize,
    /// Largest `|analytic − finite difference| / (|analytic| + |finite difference| + 0.05·g)`,
    /// with `g` the largest analytic gradient of the probed tensor (the finite differences
    /// are taken in f32, step 3e-3).
    pub max_fd_error: f64,
    /// Largest `max |analytic − autograd| / max |autograd|` over the tensors.
    pub max_autograd_error: f64,
}

/// Compares the gradients of `loss` for a model initialised from `seed` on all pairs of
/// `samples` (one workspace each) with finite differences at `probes` seeded parameters and
/// with candle's autograd. Meant for small configurations: it rebuilds the model for every
/// probe.
pub fn check_gradients(
    cfg: &ModelConfig,
    seed: u64,
    samples: &[WorkspaceSamples],
    probes: usize,
    loss: Loss,
) -> Result<GradientCheck, NetError> {
    cfg.validate()?;
    let params = Params::init(cfg, seed);
    let mut batch =
        StepBatch { clouds: Vec::new(), points: cfg.points_per_cloud, items: Vec::new() };
    for ws in samples {
        let p = Prepared::new(ws, None, cfg, CostScale::WorkspaceDiagonal, "check")?;
        batch.clouds.extend_from_slice(&p.cloud);
        let mut item = p.item;
        item.floor = loss_floor(loss, &p.enc);
        item.over = loss_over(loss);
        batch.items.push(item);
    }
    let t = Trainable::new(cfg, params.clone(), AdamState::zeros(&params))?;
    let (loss, grads) = t.gradients(&batch)?;

    // Finite differences at seeded coordinates of every tensor in turn.
    let loss_at = |p: &Params| -> Result<f64, NetError> {
        Ok(Trainable::new(cfg, p.clone(), AdamState::zeros(p))?.loss_and_dtheta(&batch)?.0)
    };
    let flat_len = |p: &Params, k: usize| -> usize {
        if k < p.encoder.len() {
            p.encoder[k].data.len()
        } else if k == p.encoder.len() {
            p.head_b.len()
        } else {
            p.head_w.len()
        }
    };
    let tensors = params.encoder.len() + 2;
    let mut max_fd: f64 = 0.0;
    for probe in 0..probes {
        let k = probe % tensors;
        let i = choose(flat_len(&params, k), 1, crate::data::mix(seed, 5, probe as u64))
            .first()
            .copied()
            .unwrap_or(0);
        let h = 3e-3f32;
        let mut plus = params.clone();
        let mut minus = params.clone();
        {
            let (a, b) = (coord(&mut plus, k, i), coord(&mut minus, k, i));
            *a += h;
            *b -= h;
        }
        let fd = (loss_at(&plus)? - loss_at(&minus)?) / (2.0 * f64::from(h));
        let mut g = grads.clone();
        let an = f64::from(*coord(&mut g, k, i));
        let gmax = f64::from(grads.views()[k].2.iter().fold(0.0f32, |m, v| m.max(v.abs())));
        let err = (an - fd).abs() / (an.abs() + fd.abs() + 0.05 * gmax + 1e-12);
        tracing::debug!(
            "probe {probe}: tensor {k} index {i}: analytic {an:e}, finite difference {fd:e}"
        );
        max_fd = max_fd.max(err);
    }

    let auto = autograd(cfg, &params, &batch)?;
    let mut max_auto: f64 = 0.0;
    let ours = grads.views();
    for ((name, _, a), c) in ours.iter().zip(&auto) {
        let scale = c.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        if scale == 0.0 {
            continue;
        }
        let diff = a.iter().zip(c).fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
        tracing::debug!("{name}: max diff {diff:e}, scale {scale:e}");
        max_auto = max_auto.max(f64::from(diff / scale));
    }
    Ok(GradientCheck { loss, probes, max_fd_error: max_fd, max_autograd_error: max_auto })
}

/// Coordinate `i` of tensor `k` (encoder tensors, then head bias, then head weight).
fn coord(p: &mut Params, k: usize, i: usize) -> &mut f32 {
    let n = p.encoder.len();
    if k < n {
        &mut p.encoder[k].data[i]
    } else if k == n {
        &mut p.head_b[i]
    } else {
        &mut p.head_w[i]
    }
}

/// The gradient of every parameter by candle's autograd over the whole network, in the
/// order of [`Params::views`].
fn autograd(
    cfg: &ModelConfig,
    params: &Params,
    batch: &StepBatch,
) -> Result<Vec<Vec<f32>>, NetError> {
    let dev = Device::Cpu;
    let mut vars = Vec::new();
    let mut map = HashMap::new();
    for (name, shape, data) in params.views() {
        let v = Var::from_slice(data, shape.as_slice(), &dev)?;
        map.insert(name.to_string(), v.as_tensor().clone());
        vars.push(v);
    }
    let vb = VarBuilder::from_tensors(map, candle_core::DType::F32, &dev);
    let encoder = PointNetEncoder::new(cfg, vb.pp("encoder"))?;
    let head = HofHead::new(cfg, vb.pp("head"))?;
    let nb = batch.items.len();
    let clouds = Tensor::from_slice(&batch.clouds, (nb, batch.points, 2), &dev)?;
    let theta = head.forward(&encoder.forward(&clouds)?)?;
    let lay = cfg.layout();
    let w = cfg.width;
    let total: usize = batch.items.iter().map(|i| i.len()).sum();
    let mut loss = Tensor::zeros((), candle_core::DType::F32, &dev)?;
    for (b, it) in batch.items.iter().enumerate() {
        let th = theta.get(b)?;
        let part = |off: usize, shape: (usize, usize)| {
            th.narrow(0, off, shape.0 * shape.1)?.reshape(shape)
        };
        let x = Tensor::from_slice(&it.x, (it.len(), lay.d), &dev)?;
        let h1 = x
            .matmul(&part(lay.w1(), (lay.d, w))?)?
            .broadcast_add(&part(lay.b1(), (1, w))?)?
            .relu()?;
        let h2 =
            h1.matmul(&part(lay.w2(), (w, w))?)?.broadcast_add(&part(lay.b2(), (1, w))?)?.relu()?;
        let h3 =
            h2.matmul(&part(lay.w3(), (w, w))?)?.broadcast_add(&part(lay.b3(), (1, w))?)?.relu()?;
        let o = h3
            .matmul(&part(lay.w4(), (w, 1))?)?
            .broadcast_add(&part(lay.b4(), (1, 1))?)?
            .squeeze(D::Minus1)?;
        let pred = match cfg.head {
            HeadKind::Plain => o,
            HeadKind::LowerBound => {
                let rs = Tensor::from_slice(&it.rs, it.len(), &dev)?;
                ((o.exp()? + 1.0)?.log()? + 1.0)?.mul(&rs)?
            }
        };
        let y = Tensor::from_slice(&it.y, it.len(), &dev)?;
        let w: Vec<f32> = it.y.iter().map(|&y| pair_weight(y, it.floor)).collect();
        let w = Tensor::from_slice(&w, it.len(), &dev)?;
        let e = (pred - y)?;
        // The expectile loss's side weight, a constant where e is not 0.
        let side = ((e.gt(0.0)?.to_dtype(candle_core::DType::F32)? * f64::from(it.over))? + 1.0)?;
        loss = (loss + e.sqr()?.mul(&w)?.mul(&side)?.sum_all()?)?;
    }
    let loss = (loss / total.max(1) as f64)?;
    let grads = loss.backward()?;
    let mut out = Vec::new();
    for v in &vars {
        out.push(match grads.get(v.as_tensor()) {
            Some(g) => g.flatten_all()?.to_vec1::<f32>()?,
            None => vec![0.0; v.as_tensor().elem_count()],
        });
    }
    Ok(out)
}
