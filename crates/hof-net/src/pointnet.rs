//! The PointNet encoder's training path, written with `sgemm`: forward with the
//! activations kept, and backward from dL/dz to every encoder parameter.
//!
//! It computes exactly what the candle layers of the `encoder` module compute (the gradient
//! check compares both against candle's autograd), about fifteen times faster than
//! candle's CPU autograd on these shapes, and with a fixed reduction order: one task per
//! point cloud, partial gradients summed in cloud order, so the bits do not depend on the
//! thread count.

use rayon::prelude::*;

use crate::ModelConfig;
use crate::gemm::{Mat, gemm};
use crate::params::Named;

/// One fully connected layer's place: its input and output widths and its tensors'
/// positions in the encoder's tensor list (weight `2j`, bias `2j + 1`).
#[derive(Clone, Copy, Debug)]
struct Dense {
    fan_in: usize,
    out: usize,
    j: usize,
}

/// The encoder's layers by stage.
#[derive(Clone, Debug)]
pub(crate) struct Plan {
    point: Vec<Dense>,
    global: Vec<Dense>,
    pool: Vec<Dense>,
    slope: f32,
}

impl Plan {
    pub fn new(cfg: &ModelConfig) -> Plan {
        let mut j = 0;
        let mut mk = |sizes: &[usize], mut fan_in: usize| -> (Vec<Dense>, usize) {
            let mut v = Vec::new();
            for &out in sizes {
                v.push(Dense { fan_in, out, j });
                j += 1;
                fan_in = out;
            }
            (v, fan_in)
        };
        let (point, mut width) = mk(&cfg.point_layers, 2);
        let before_last = point.last().map_or(2, |d| d.fan_in);
        let mut global = Vec::new();
        if !cfg.global_layers.is_empty() {
            let (g, w) = mk(&cfg.global_layers, width + before_last);
            global = g;
            width = w;
        }
        let (pool, _) = mk(&cfg.pool_layers, width);
        Plan { point, global, pool, slope: cfg.leaky_slope as f32 }
    }
}

/// Forward activations of one cloud (post-activation outputs of every layer).
pub(crate) struct Acts {
    n: usize,
    x: Vec<f32>,
    point: Vec<Vec<f32>>,
    arg1: Vec<usize>,
    concat: Vec<f32>,
    global: Vec<Vec<f32>>,
    arg2: Vec<usize>,
    pooled: Vec<f32>,
    pool: Vec<Vec<f32>>,
}

impl Acts {
    /// The latent code.
    pub fn z(&self) -> &[f32] {
        self.pool.last().unwrap_or(&self.pooled)
    }
}

/// `leaky(x · Wᵀ + b)` for `rows` rows; `w` is `[out, in]`.
fn dense_fwd(d: Dense, enc: &[Named], x: &[f32], rows: usize, slope: f32) -> Vec<f32> {
    let (w, b) = (&enc[2 * d.j].data, &enc[2 * d.j + 1].data);
    let mut h = vec![0.0f32; rows * d.out];
    gemm(
        1.0,
        Mat::rows(x, rows, d.fan_in, d.fan_in),
        Mat::rows_t(w, d.out, d.fan_in, d.fan_in),
        0.0,
        &mut h,
        d.out,
    );
    for row in h.chunks_exact_mut(d.out) {
        for (v, bj) in row.iter_mut().zip(b) {
            let a = *v + bj;
            *v = if a > 0.0 { a } else { a * slope };
        }
    }
    h
}

/// Backward of [`dense_fwd`]: `dh` is dL/dh (overwritten with dL/da); writes dL/dW and
/// dL/db into `g` and returns dL/dx when `want_dx`.
#[allow(clippy::too_many_arguments)]
fn dense_bwd(
    d: Dense,
    enc: &[Named],
    x: &[f32],
    h: &[f32],
    dh: &mut [f32],
    rows: usize,
    slope: f32,
    g: &mut [Vec<f32>],
    want_dx: bool,
) -> Option<Vec<f32>> {
    for (dv, &hv) in dh.iter_mut().zip(h) {
        if hv <= 0.0 {
            *dv *= slope;
        }
    }
    gemm(
        1.0,
        Mat::rows_t(dh, rows, d.out, d.out),
        Mat::rows(x, rows, d.fan_in, d.fan_in),
        0.0,
        &mut g[2 * d.j],
        d.fan_in,
    );
    let gb = &mut g[2 * d.j + 1];
    gb.fill(0.0);
    for row in dh.chunks_exact(d.out) {
        for (a, v) in gb.iter_mut().zip(row) {
            *a += v;
        }
    }
    want_dx.then(|| {
        let mut dx = vec![0.0f32; rows * d.fan_in];
        let w = &enc[2 * d.j].data;
        gemm(
            1.0,
            Mat::rows(dh, rows, d.out, d.out),
            Mat::rows(w, d.out, d.fan_in, d.fan_in),
            0.0,
            &mut dx,
            d.fan_in,
        );
        dx
    })
}

/// Max over the `n` rows of a row-major `n × c` matrix, with the first row attaining it.
fn max_pool(h: &[f32], n: usize, c: usize) -> (Vec<f32>, Vec<usize>) {
    let mut m = h[..c].to_vec();
    let mut arg = vec![0usize; c];
    for r in 1..n {
        for ((mv, av), &v) in m.iter_mut().zip(arg.iter_mut()).zip(&h[r * c..(r + 1) * c]) {
            if v > *mv {
                *mv = v;
                *av = r;
            }
        }
    }
    (m, arg)
}

/// Forward pass of one cloud (`n × 2` points).
pub(crate) fn forward(plan: &Plan, enc: &[Named], cloud: &[f32], n: usize) -> Acts {
    let s = plan.slope;
    let mut point: Vec<Vec<f32>> = Vec::with_capacity(plan.point.len());
    for (k, &d) in plan.point.iter().enumerate() {
        let x: &[f32] = if k == 0 { cloud } else { &point[k - 1] };
        let h = dense_fwd(d, enc, x, n, s);
        point.push(h);
    }
    let last = point.last().map_or(&[][..], Vec::as_slice);
    let c1 = plan.point.last().map_or(2, |d| d.out);
    let (mut pooled, arg1) = max_pool(last, n, c1);
    let (mut concat, mut global, mut arg2): (Vec<f32>, Vec<Vec<f32>>, Vec<usize>) =
        (Vec::new(), Vec::new(), Vec::new());
    if !plan.global.is_empty() {
        let before: &[f32] = if point.len() >= 2 { &point[point.len() - 2] } else { cloud };
        let cp = before.len() / n;
        concat = Vec::with_capacity(n * (cp + c1));
        for r in 0..n {
            concat.extend_from_slice(&before[r * cp..(r + 1) * cp]);
            concat.extend_from_slice(&pooled);
        }
        for (k, &d) in plan.global.iter().enumerate() {
            let x: &[f32] = if k == 0 { &concat } else { &global[k - 1] };
            let h = dense_fwd(d, enc, x, n, s);
            global.push(h);
        }
        let c2 = plan.global.last().map_or(0, |d| d.out);
        let (p2, a2) = max_pool(global.last().map_or(&[][..], Vec::as_slice), n, c2);
        pooled = p2;
        arg2 = a2;
    }
    let mut pool: Vec<Vec<f32>> = Vec::with_capacity(plan.pool.len());
    for (k, &d) in plan.pool.iter().enumerate() {
        let x: &[f32] = if k == 0 { &pooled } else { &pool[k - 1] };
        let h = dense_fwd(d, enc, x, 1, s);
        pool.push(h);
    }
    Acts { n, x: cloud.to_vec(), point, arg1, concat, global, arg2, pooled, pool }
}

/// Points per task of [`encode`]'s per-point stages. Every task's products go through the
/// same kernels as a whole cloud's (`matrixmultiply`, or the small kernel that gives its
/// bits), and each output row depends on its own input row only, so the split changes no
/// bit.
const ENCODE_ROWS: usize = 256;

/// The latent code of one cloud (`n × 2` points): [`forward`]`(..).z()`, bit for bit, without
/// keeping the activations, and with the per-point stages split into rayon tasks of
/// [`ENCODE_ROWS`] points. This is the inference path ([`crate::Model::function`]).
pub(crate) fn encode(plan: &Plan, enc: &[Named], cloud: &[f32], n: usize) -> Vec<f32> {
    let s = plan.slope;
    let chunks: Vec<(usize, usize)> =
        (0..n).step_by(ENCODE_ROWS).map(|r| (r, ENCODE_ROWS.min(n - r))).collect();
    let c1 = plan.point.last().map_or(2, |d| d.out);
    // The first stage per task: the last-but-one layer's output (the second stage's input)
    // and the task's max pool of the last.
    let first: Vec<(Vec<f32>, Vec<f32>)> = chunks
        .par_iter()
        .map(|&(r0, rows)| {
            let mut before = cloud[2 * r0..2 * (r0 + rows)].to_vec();
            let mut h = before.clone();
            for (k, &d) in plan.point.iter().enumerate() {
                let next = dense_fwd(d, enc, &h, rows, s);
                if k + 1 == plan.point.len() {
                    before = std::mem::replace(&mut h, next);
                } else {
                    h = next;
                }
            }
            (before, max_pool(&h, rows, c1).0)
        })
        .collect();
    let mut pooled = merge_max(first.iter().map(|(_, m)| m.as_slice()));
    if !plan.global.is_empty() {
        let c2 = plan.global.last().map_or(0, |d| d.out);
        let second: Vec<Vec<f32>> = first
            .par_iter()
            .zip(&chunks)
            .map(|((before, _), &(_, rows))| {
                let cp = before.len() / rows.max(1);
                let mut h = Vec::with_capacity(rows * (cp + c1));
                for row in before.chunks_exact(cp.max(1)) {
                    h.extend_from_slice(row);
                    h.extend_from_slice(&pooled);
                }
                for &d in &plan.global {
                    h = dense_fwd(d, enc, &h, rows, s);
                }
                max_pool(&h, rows, c2).0
            })
            .collect();
        pooled = merge_max(second.iter().map(Vec::as_slice));
    }
    for &d in &plan.pool {
        pooled = dense_fwd(d, enc, &pooled, 1, s);
    }
    pooled
}

/// The element-wise maximum of per-task max pools, earlier tasks winning ties as
/// [`max_pool`]'s earlier rows do.
fn merge_max<'a>(mut parts: impl Iterator<Item = &'a [f32]>) -> Vec<f32> {
    let mut m = parts.next().map(<[f32]>::to_vec).unwrap_or_default();
    for p in parts {
        for (mv, &v) in m.iter_mut().zip(p) {
            if v > *mv {
                *mv = v;
            }
        }
    }
    m
}

/// Backward pass of one cloud from dL/dz; returns dL/d(every encoder tensor).
pub(crate) fn backward(plan: &Plan, enc: &[Named], a: &Acts, dz: &[f32]) -> Vec<Vec<f32>> {
    let s = plan.slope;
    let n = a.n;
    let mut g: Vec<Vec<f32>> = enc.iter().map(|t| vec![0.0; t.data.len()]).collect();
    // Fully connected layers after the pool.
    let mut d = dz.to_vec();
    for k in (0..plan.pool.len()).rev() {
        let x: &[f32] = if k == 0 { &a.pooled } else { &a.pool[k - 1] };
        d = dense_bwd(plan.pool[k], enc, x, &a.pool[k], &mut d, 1, s, &mut g, true)
            .unwrap_or_default();
    }
    let c1 = plan.point.last().map_or(2, |d| d.out);
    let np = plan.point.len();
    // dL/d(last point layer's output) and dL/d(last-but-one's output, via the concat).
    let mut d_last = vec![0.0f32; n * c1];
    let mut d_before: Option<Vec<f32>> = None;
    if plan.global.is_empty() {
        for (c, (&r, &v)) in a.arg1.iter().zip(&d).enumerate() {
            d_last[r * c1 + c] += v;
        }
    } else {
        let c2 = plan.global.last().map_or(0, |d| d.out);
        let mut dg = vec![0.0f32; n * c2];
        for (c, (&r, &v)) in a.arg2.iter().zip(&d).enumerate() {
            dg[r * c2 + c] += v;
        }
        for k in (0..plan.global.len()).rev() {
            let x: &[f32] = if k == 0 { &a.concat } else { &a.global[k - 1] };
            dg = dense_bwd(plan.global[k], enc, x, &a.global[k], &mut dg, n, s, &mut g, true)
                .unwrap_or_default();
        }
        // Split dL/dconcat into the point features and the broadcast pooled code.
        let width = plan.global[0].fan_in;
        let cp = width - c1;
        let mut db = vec![0.0f32; n * cp];
        let mut dcode = vec![0.0f32; c1];
        for r in 0..n {
            let row = &dg[r * width..(r + 1) * width];
            db[r * cp..(r + 1) * cp].copy_from_slice(&row[..cp]);
            for (acc, v) in dcode.iter_mut().zip(&row[cp..]) {
                *acc += v;
            }
        }
        for (c, (&r, &v)) in a.arg1.iter().zip(&dcode).enumerate() {
            d_last[r * c1 + c] += v;
        }
        d_before = Some(db);
    }
    // The per-point layers, adding the concat's share at the last-but-one output.
    let mut dh = d_last;
    for k in (0..np).rev() {
        let x: &[f32] = if k == 0 { &a.x } else { &a.point[k - 1] };
        let dx = dense_bwd(plan.point[k], enc, x, &a.point[k], &mut dh, n, s, &mut g, k > 0);
        if let Some(mut dx) = dx {
            if k + 1 == np
                && let Some(db) = d_before.take()
            {
                for (v, w) in dx.iter_mut().zip(&db) {
                    *v += w;
                }
            }
            dh = dx;
        }
    }
    g
}

/// Forward passes of `nb` clouds in parallel: their activations and latent codes
/// (`nb × latent`).
pub(crate) fn forward_batch(
    plan: &Plan,
    enc: &[Named],
    clouds: &[f32],
    nb: usize,
    n: usize,
) -> (Vec<Acts>, Vec<f32>) {
    let acts: Vec<Acts> = (0..nb)
        .into_par_iter()
        .map(|b| forward(plan, enc, &clouds[b * n * 2..(b + 1) * n * 2], n))
        .collect();
    let z = acts.iter().flat_map(|a| a.z().iter().copied()).collect();
    (acts, z)
}

/// Backward passes of a batch in parallel, summed in cloud order.
pub(crate) fn backward_batch(
    plan: &Plan,
    enc: &[Named],
    acts: &[Acts],
    dz: &[f32],
    latent: usize,
) -> Vec<Vec<f32>> {
    let parts: Vec<Vec<Vec<f32>>> = acts
        .par_iter()
        .enumerate()
        .map(|(b, a)| backward(plan, enc, a, &dz[b * latent..(b + 1) * latent]))
        .collect();
    let mut it = parts.into_iter();
    let mut sum =
        it.next().unwrap_or_else(|| enc.iter().map(|t| vec![0.0; t.data.len()]).collect());
    for p in it {
        for (s, t) in sum.iter_mut().zip(p) {
            for (a, b) in s.iter_mut().zip(t) {
                *a += b;
            }
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::params::Params;

    #[test]
    fn encode_gives_the_training_forwards_bits() {
        // A second stage whose first layer's inner dimension (16 + 272) is beyond the small
        // kernel's, so that both kernels run; clouds of one task, of two, and of a full task
        // and a remainder of 44 points (the small kernel's size).
        let cfg = ModelConfig {
            width: 8,
            point_layers: vec![16, 272],
            global_layers: vec![32, 48],
            pool_layers: vec![24],
            points_per_cloud: 300,
            ..ModelConfig::default()
        };
        let params = Params::init(&cfg, 5);
        let plan = Plan::new(&cfg);
        for n in [40usize, 300, 512] {
            let cloud: Vec<f32> = (0..2 * n).map(|i| ((i * 7919) % 1000) as f32 / 1000.0).collect();
            let want = forward(&plan, &params.encoder, &cloud, n);
            let got = encode(&plan, &params.encoder, &cloud, n);
            assert_eq!(got.len(), 24);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(want.z()), "{n} points");
        }
    }
}
