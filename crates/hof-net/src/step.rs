//! One training step: encoder → head → the generated MLPs of all workspaces (hand-written
//! forward and backward over fixed blocks of pairs, in parallel) → fused Adam of the head,
//! which also yields dL/dz → encoder backward and its Adam update. The encoder's training
//! path is the `pointnet` module; the candle layers of `encoder` are its reference (the
//! gradient check runs candle's autograd over the whole network) and run at inference.
//!
//! Every parallel loop splits its work into pieces whose size does not depend on the thread
//! count and reduces them in a fixed order, so a step gives the same bits on 1 or 16 threads.

use rayon::prelude::*;

use crate::adam::{AdamStep, fused_head_update, update};
use crate::head::HEAD_COLS;
use crate::mlp::{self, BLOCK_ROWS, Layout, Scratch};
use crate::params::Params;
use crate::pointnet::{Acts, Plan, backward_batch, forward_batch};
use crate::{HeadKind, ModelConfig, NetError, TrainConfig};

/// The pairs of one workspace in a step: features (`n × d`), scaled target costs, and the
/// scaled Reeds-Shepp distances (lower-bound head only; empty otherwise).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct WorkItem {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub rs: Vec<f32>,
    /// The relative loss's floor as a scaled cost; 0 for the mean squared error.
    pub floor: f32,
    /// The expectile loss's weight of an overestimate, less 1; 0 for a symmetric loss.
    pub over: f32,
}

impl WorkItem {
    pub fn len(&self) -> usize {
        self.y.len()
    }
}

/// The input of one step: B point clouds (`B × N × 2`) and each workspace's pairs.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct StepBatch {
    pub clouds: Vec<f32>,
    pub points: usize,
    pub items: Vec<WorkItem>,
}

/// Adam's first and second moments of every parameter, and the update count.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct AdamState {
    pub t: u64,
    pub m: Params,
    pub v: Params,
}

impl AdamState {
    pub fn zeros(p: &Params) -> AdamState {
        let mut z = p.clone();
        for t in &mut z.encoder {
            t.data.fill(0.0);
        }
        z.head_w.fill(0.0);
        z.head_b.fill(0.0);
        AdamState { t: 0, m: z.clone(), v: z }
    }
}

/// What a step reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StepStats {
    /// Mean squared error of the scaled costs before the update.
    pub loss: f64,
    /// L2 norm of dL/dΘ before clipping.
    pub grad_norm: f64,
    /// Pairs in the step.
    pub pairs: usize,
}

/// A model being trained: parameters and Adam state.
pub(crate) struct Trainable {
    pub cfg: ModelConfig,
    pub lay: Layout,
    pub params: Params,
    pub adam: AdamState,
    plan: Plan,
}

impl Trainable {
    pub fn new(cfg: &ModelConfig, params: Params, adam: AdamState) -> Result<Trainable, NetError> {
        Ok(Trainable { cfg: cfg.clone(), lay: cfg.layout(), plan: Plan::new(cfg), params, adam })
    }

    /// Runs the encoder on `nb` clouds of `points` points: activations (for the backward
    /// pass) and latent codes (`nb × latent`).
    fn encode(
        &self,
        clouds: &[f32],
        nb: usize,
        points: usize,
    ) -> Result<(Vec<Acts>, Vec<f32>), NetError> {
        if clouds.len() != nb * points * 2 {
            return Err(NetError::NoData {
                what: "point clouds",
                reason: format!("{} numbers for {nb} clouds of {points} points", clouds.len()),
            });
        }
        Ok(forward_batch(&self.plan, &self.params.encoder, clouds, nb, points))
    }

    /// Predicted scaled costs of every pair of every item (forward only).
    pub fn predict(&self, batch: &StepBatch) -> Result<Vec<Vec<f32>>, NetError> {
        let nb = batch.items.len();
        let (_, z) = self.encode(&batch.clouds, nb, batch.points)?;
        let theta = head_forward(&self.params, &z, nb);
        Ok(predict_items(self.cfg.head, self.lay, &theta, &batch.items))
    }

    /// Loss and dL/dΘ at the current parameters, without an update: the latent codes, the
    /// generated weights and their gradient (`nb × P`).
    pub fn loss_and_dtheta(
        &self,
        batch: &StepBatch,
    ) -> Result<(f64, Vec<f32>, Vec<f32>), NetError> {
        let nb = batch.items.len();
        let (_, z) = self.encode(&batch.clouds, nb, batch.points)?;
        let theta = head_forward(&self.params, &z, nb);
        let (loss, dtheta) =
            mlp_loss_grads(self.cfg.head, self.lay, &theta, &batch.items, Penalty::default());
        Ok((loss, z, dtheta))
    }

    /// Gradients of every parameter (materialised, for tests): encoder tensors, head bias,
    /// head weight, in the order of [`Params`].
    pub fn gradients(&self, batch: &StepBatch) -> Result<(f64, Params), NetError> {
        let nb = batch.items.len();
        let (acts, z) = self.encode(&batch.clouds, nb, batch.points)?;
        let theta = head_forward(&self.params, &z, nb);
        let (loss, dtheta) =
            mlp_loss_grads(self.cfg.head, self.lay, &theta, &batch.items, Penalty::default());
        let (latent, p) = (self.params.latent, self.params.generated);
        let mut g = self.params.clone();
        g.head_b.fill(0.0);
        g.head_w.fill(0.0);
        let mut dz = vec![0.0f32; nb * latent];
        for b in 0..nb {
            for j in 0..p {
                g.head_b[j] += dtheta[b * p + j];
            }
            for i in 0..latent {
                for j in 0..p {
                    g.head_w[i * p + j] += z[b * latent + i] * dtheta[b * p + j];
                    dz[b * latent + i] += dtheta[b * p + j] * self.params.head_w[i * p + j];
                }
            }
        }
        let enc = self.encoder_grads(&acts, &dz);
        for (t, e) in g.encoder.iter_mut().zip(enc) {
            t.data = e;
        }
        Ok((loss, g))
    }

    /// dL/d(encoder parameters) from dL/dz.
    fn encoder_grads(&self, acts: &[Acts], dz: &[f32]) -> Vec<Vec<f32>> {
        backward_batch(&self.plan, &self.params.encoder, acts, dz, self.params.latent)
    }

    /// One optimiser step at learning rate `lr`. A non-finite loss is returned without
    /// touching any parameter.
    pub fn step(
        &mut self,
        batch: &StepBatch,
        tc: &TrainConfig,
        lr: f64,
    ) -> Result<StepStats, NetError> {
        let nb = batch.items.len();
        let pairs = batch.items.iter().map(WorkItem::len).sum();
        let mut prof = Prof::new();
        let (acts, z) = self.encode(&batch.clouds, nb, batch.points)?;
        prof.mark("encode");
        let theta = head_forward(&self.params, &z, nb);
        prof.mark("head_fwd");
        let penalty = Penalty {
            weight: tc.lower_bound_penalty as f32,
            margin: tc.lower_bound_margin.map(|c| c as f32),
        };
        let (loss, dtheta) = mlp_loss_grads(self.cfg.head, self.lay, &theta, &batch.items, penalty);
        prof.mark("mlp");
        let grad_norm = l2(&dtheta);
        if !loss.is_finite() || !grad_norm.is_finite() {
            return Ok(StepStats {
                loss: if loss.is_finite() { f64::NAN } else { loss },
                grad_norm,
                pairs,
            });
        }
        let scale = match tc.grad_clip {
            Some(c) if grad_norm > c => (c / grad_norm) as f32,
            _ => 1.0,
        };
        self.adam.t += 1;
        let st = AdamStep::new(lr, tc.beta1, tc.beta2, tc.eps, tc.weight_decay, self.adam.t, scale);
        let (latent, p) = (self.params.latent, self.params.generated);
        // Head bias: dL/dbias = Σ_b dL/dθ_b, summed in workspace order.
        let mut gb = vec![0.0f32; p];
        for row in dtheta.chunks_exact(p) {
            for (g, d) in gb.iter_mut().zip(row) {
                *g += d;
            }
        }
        update(&st, &mut self.params.head_b, &mut self.adam.m.head_b, &mut self.adam.v.head_b, &gb);
        let dz = fused_head_update(
            &st,
            (&mut self.params.head_w, &mut self.adam.m.head_w, &mut self.adam.v.head_w),
            &z,
            &dtheta,
            latent,
            p,
        );
        prof.mark("fused");
        let grads = self.encoder_grads(&acts, &dz);
        prof.mark("enc_bwd");
        for (k, g) in grads.iter().enumerate() {
            let (t, m, v) = (
                &mut self.params.encoder[k],
                &mut self.adam.m.encoder[k],
                &mut self.adam.v.encoder[k],
            );
            update(&st, &mut t.data, &mut m.data, &mut v.data, g);
        }
        prof.mark("enc_adam");
        prof.done();
        Ok(StepStats { loss, grad_norm, pairs })
    }
}

/// Timing of a step's phases (wall and process CPU seconds), logged at debug level under
/// the target `hof_net::profile` (e.g. `RUST_LOG=hof_net::profile=debug`).
struct Prof {
    on: bool,
    t: std::time::Instant,
    cpu: f64,
    parts: Vec<(&'static str, f64, f64)>,
}

/// CPU seconds (user + system) this process has used, from `/proc/self/stat` (0 where
/// that file does not exist).
pub(crate) fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    let f: Vec<&str> = s.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

impl Prof {
    fn new() -> Prof {
        let on = tracing::enabled!(target: "hof_net::profile", tracing::Level::DEBUG);
        Prof {
            on,
            t: std::time::Instant::now(),
            cpu: if on { cpu_seconds() } else { 0.0 },
            parts: Vec::new(),
        }
    }
    fn mark(&mut self, name: &'static str) {
        if self.on {
            let c = cpu_seconds();
            self.parts.push((name, self.t.elapsed().as_secs_f64(), c - self.cpu));
            self.t = std::time::Instant::now();
            self.cpu = c;
        }
    }
    fn done(&self) {
        if self.on {
            let s: Vec<String> =
                self.parts.iter().map(|(n, w, c)| format!("{n} {w:.3}s/{c:.2}cpu")).collect();
            tracing::debug!(target: "hof_net::profile", "step phases: {}", s.join("  "));
        }
    }
}

/// L2 norm, accumulated in f64 in a fixed order.
fn l2(v: &[f32]) -> f64 {
    let mut s = 0.0f64;
    for c in v.chunks(4096) {
        let mut part = 0.0f32;
        for x in c {
            part += x * x;
        }
        s += f64::from(part);
    }
    s.sqrt()
}

/// `Θ = bias + Z · H` for `nb` latent codes (`nb × latent`), in parallel over fixed column
/// blocks. Each block streams its rows of `H` once and accumulates into all `nb` outputs
/// (a general sgemm would first copy `H` into packed panels, doubling the memory traffic
/// of what is a matrix-vector product for small `nb`). Returns `nb × P`, row-major.
pub(crate) fn head_forward(params: &Params, z: &[f32], nb: usize) -> Vec<f32> {
    let (latent, p) = (params.latent, params.generated);
    let blocks: Vec<usize> = (0..p).step_by(HEAD_COLS).collect();
    let parts: Vec<Vec<f32>> = blocks
        .par_iter()
        .map(|&start| {
            let n = HEAD_COLS.min(p - start);
            let mut out = vec![0.0f32; nb * n];
            for row in out.chunks_exact_mut(n) {
                row.copy_from_slice(&params.head_b[start..start + n]);
            }
            for i in 0..latent {
                let h = &params.head_w[i * p + start..i * p + start + n];
                for (b, row) in out.chunks_exact_mut(n).enumerate() {
                    let zb = z[b * latent + i];
                    for (o, hv) in row.iter_mut().zip(h) {
                        *o += zb * hv;
                    }
                }
            }
            out
        })
        .collect();
    let mut theta = vec![0.0f32; nb * p];
    for (&start, part) in blocks.iter().zip(&parts) {
        let n = HEAD_COLS.min(p - start);
        for b in 0..nb {
            theta[b * p + start..b * p + start + n].copy_from_slice(&part[b * n..(b + 1) * n]);
        }
    }
    theta
}

/// The (workspace, first row, rows) pieces of a step, in a fixed order.
fn tasks(items: &[WorkItem]) -> Vec<(usize, usize, usize)> {
    let mut t = Vec::new();
    for (b, it) in items.iter().enumerate() {
        let mut start = 0;
        while start < it.len() {
            let rows = BLOCK_ROWS.min(it.len() - start);
            t.push((b, start, rows));
            start += rows;
        }
    }
    t
}

/// The lower-bound head's penalty on its raw output `o`: `weight · o²`, or with a margin c
/// the hinge `weight · min(0, o + c)²` (`TrainConfig::lower_bound_margin`).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Penalty {
    pub(crate) weight: f32,
    pub(crate) margin: Option<f32>,
}

impl Penalty {
    /// d(penalty)/do, halved (the caller doubles the whole gradient).
    fn half_grad(self, o: f32) -> f32 {
        match self.margin {
            None => self.weight * o,
            Some(c) => self.weight * (o + c).min(0.0),
        }
    }
}

/// Mean squared error over all pairs of all items and its gradient with respect to every
/// workspace's generated weights (`nb × P`). `penalty` adds its term per pair on the
/// lower-bound head's raw output `o` to the gradient (not to the returned loss): without
/// it, pairs whose cost equals the Reeds-Shepp bound drive `o` towards −∞, where
/// softplus' gradient vanishes (and underflows into slow subnormal arithmetic).
pub(crate) fn mlp_loss_grads(
    head: HeadKind,
    lay: Layout,
    theta: &[f32],
    items: &[WorkItem],
    penalty: Penalty,
) -> (f64, Vec<f32>) {
    let penalty = if head == HeadKind::LowerBound { penalty } else { Penalty::default() };
    let p = lay.params();
    let total: usize = items.iter().map(WorkItem::len).sum();
    let inv = 1.0 / total.max(1) as f32;
    let tasks = tasks(items);
    let parts: Vec<(f64, Vec<f32>)> = tasks
        .par_iter()
        .map_init(
            || Scratch::new(BLOCK_ROWS, lay.w),
            |s, &(b, start, rows)| {
                let it = &items[b];
                let th = &theta[b * p..(b + 1) * p];
                let x = &it.x[start * lay.d..(start + rows) * lay.d];
                mlp::forward(lay, th, x, rows, s);
                let mut dout = vec![0.0f32; rows];
                let mut loss = 0.0f64;
                for (r, d) in dout.iter_mut().enumerate() {
                    let o = s.out[r];
                    let rs = it.rs.get(start + r).copied().unwrap_or(0.0);
                    let y = it.y[start + r];
                    let e = mlp::predict(head, o, rs) - y;
                    let w = pair_weight(y, it.floor) * side_weight(e, it.over);
                    loss += f64::from(w) * f64::from(e) * f64::from(e);
                    *d =
                        2.0 * inv * (w * e * mlp::predict_grad(head, o, rs) + penalty.half_grad(o));
                }
                let mut g = vec![0.0f32; p];
                mlp::backward(lay, th, x, rows, &dout, s, &mut g);
                (loss, g)
            },
        )
        .collect();
    let mut dtheta = vec![0.0f32; items.len() * p];
    let mut loss = 0.0f64;
    for (&(b, _, _), (l, g)) in tasks.iter().zip(&parts) {
        loss += l;
        for (d, v) in dtheta[b * p..(b + 1) * p].iter_mut().zip(g) {
            *d += v;
        }
    }
    (loss / total.max(1) as f64, dtheta)
}

/// The expectile loss's factor for an error `e` (prediction less cost): `1 + over` for an
/// overestimate, 1 otherwise.
pub(crate) fn side_weight(e: f32, over: f32) -> f32 {
    if e > 0.0 { 1.0 + over } else { 1.0 }
}

/// The loss weight of a pair with scaled cost `y`: 1 for the mean squared error
/// (`floor` 0), `1 / max(y, floor)²` for the relative loss.
pub(crate) fn pair_weight(y: f32, floor: f32) -> f32 {
    if floor > 0.0 {
        let d = y.max(floor);
        1.0 / (d * d)
    } else {
        1.0
    }
}

/// Predicted scaled costs of every item's pairs with their generated weights.
pub(crate) fn predict_items(
    head: HeadKind,
    lay: Layout,
    theta: &[f32],
    items: &[WorkItem],
) -> Vec<Vec<f32>> {
    let p = lay.params();
    let tasks = tasks(items);
    let parts: Vec<Vec<f32>> = tasks
        .par_iter()
        .map_init(
            || Scratch::new(BLOCK_ROWS, lay.w),
            |s, &(b, start, rows)| {
                let it = &items[b];
                let x = &it.x[start * lay.d..(start + rows) * lay.d];
                mlp::forward(lay, &theta[b * p..(b + 1) * p], x, rows, s);
                (0..rows)
                    .map(|r| {
                        mlp::predict(head, s.out[r], it.rs.get(start + r).copied().unwrap_or(0.0))
                    })
                    .collect()
            },
        )
        .collect();
    let mut out: Vec<Vec<f32>> = items.iter().map(|it| Vec::with_capacity(it.len())).collect();
    for (&(b, _, _), part) in tasks.iter().zip(parts) {
        out[b].extend(part);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::Penalty;

    #[test]
    fn the_hinge_penalty_only_pulls_up_below_its_margin() {
        let quadratic = Penalty { weight: 0.5, margin: None };
        assert_eq!(quadratic.half_grad(-4.0), -2.0);
        assert_eq!(quadratic.half_grad(3.0), 1.5);
        let hinge = Penalty { weight: 0.5, margin: Some(5.0) };
        // Free above −5, in either direction; below it, a gradient that raises o.
        assert_eq!(hinge.half_grad(-4.0), 0.0);
        assert_eq!(hinge.half_grad(3.0), 0.0);
        assert_eq!(hinge.half_grad(-7.0), -1.0);
        assert_eq!(Penalty::default().half_grad(-100.0), 0.0);
    }
}
