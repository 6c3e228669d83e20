//! Adam / AdamW over flat f32 buffers, including the fused update of the linear head that
//! never materialises its gradient.
//!
//! The head computes `θ_b = bias + z_b · H` for the B workspaces of a step, so its weight
//! gradient is the rank-B matrix `dL/dH = Zᵀ · dL/dΘ` (`latent × generated`, 34 M numbers
//! at the paper's sizes). [`fused_head_row`] forms each row of it on the fly from the B
//! latent values of that row and dL/dΘ, applies Adam to it, and in the same pass over the
//! old weights accumulates `dL/dZ = dL/dΘ · Hᵀ`: one read and one write of the weights and
//! both moment buffers per step, which is what bounds the step time.

use rayon::prelude::*;

/// The per-step Adam constants, with the bias corrections folded into the step size and
/// ε: `p ← p − lr_t · m / (√v + ε_t) − decay · p`, with
/// `lr_t = lr · √(1 − β₂ᵗ) / (1 − β₁ᵗ)` and `ε_t = ε · √(1 − β₂ᵗ)` (the same update as
/// `m̂ / (√v̂ + ε)`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct AdamStep {
    pub lr_t: f32,
    pub eps_t: f32,
    pub b1: f32,
    pub b2: f32,
    /// `lr · weight_decay` (decoupled, AdamW).
    pub decay: f32,
    /// Factor the raw gradient is multiplied by (gradient clipping).
    pub grad_scale: f32,
}

impl AdamStep {
    /// The constants of the `t`-th update (1-based).
    pub fn new(
        lr: f64,
        beta1: f64,
        beta2: f64,
        eps: f64,
        weight_decay: f64,
        t: u64,
        grad_scale: f32,
    ) -> Self {
        let ti = i32::try_from(t).unwrap_or(i32::MAX);
        let c1 = 1.0 - beta1.powi(ti);
        let c2 = (1.0 - beta2.powi(ti)).sqrt();
        AdamStep {
            lr_t: (lr * c2 / c1) as f32,
            eps_t: (eps * c2) as f32,
            b1: beta1 as f32,
            b2: beta2 as f32,
            decay: (lr * weight_decay) as f32,
            grad_scale,
        }
    }

    #[inline(always)]
    fn apply(&self, p: &mut f32, m: &mut f32, v: &mut f32, g: f32) {
        let g = g * self.grad_scale;
        *m = self.b1 * *m + (1.0 - self.b1) * g;
        *v = self.b2 * *v + (1.0 - self.b2) * g * g;
        *p -= self.lr_t * *m / (v.sqrt() + self.eps_t) + self.decay * *p;
    }
}

/// One Adam update of `p` with gradient `g`.
pub(crate) fn update(h: &AdamStep, p: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32]) {
    for (((p, m), v), &g) in p.iter_mut().zip(m.iter_mut()).zip(v.iter_mut()).zip(g) {
        h.apply(p, m, v, g);
    }
}

/// Columns processed per inner block of the fused update.
const COLS: usize = 64;

/// The fused update of one head row `i`: `h`, `m`, `v` are row `i` of the weight and its
/// moments (length P), `z` holds `z_b[i]` for the B workspaces, `dtheta` is dL/dΘ (B × P,
/// row-major). Returns `Σ_j dΘ[b, j] · H_old[i, j]` for every b (the row's contribution
/// to dL/dZ, taken before the update).
pub(crate) fn fused_head_row(
    h: &AdamStep,
    row: (&mut [f32], &mut [f32], &mut [f32]),
    z: &[f32],
    dtheta: &[f32],
    p: usize,
) -> Vec<f32> {
    let (w, m, v) = row;
    let nb = z.len();
    let mut acc = vec![[0.0f32; COLS]; nb];
    let mut g = [0.0f32; COLS];
    let mut start = 0;
    while start < p {
        let len = COLS.min(p - start);
        let (w, m, v) =
            (&mut w[start..start + len], &mut m[start..start + len], &mut v[start..start + len]);
        g[..len].fill(0.0);
        for (b, (&zb, a)) in z.iter().zip(acc.iter_mut()).enumerate() {
            let d = &dtheta[b * p + start..b * p + start + len];
            for k in 0..len {
                g[k] += zb * d[k];
                a[k] += d[k] * w[k];
            }
        }
        for k in 0..len {
            h.apply(&mut w[k], &mut m[k], &mut v[k], g[k]);
        }
        start += len;
    }
    acc.iter()
        .map(|a| {
            let mut s = 0.0f32;
            for x in a {
                s += x;
            }
            s
        })
        .collect()
}

/// The fused update of the whole head weight (`latent × P`, row-major) in parallel over
/// rows; returns dL/dZ (B × latent, row-major) computed with the weights before the update.
/// `z` is B × latent. Every row is independent, so the result does not depend on the
/// thread count.
pub(crate) fn fused_head_update(
    h: &AdamStep,
    (weight, m, v): (&mut [f32], &mut [f32], &mut [f32]),
    z: &[f32],
    dtheta: &[f32],
    latent: usize,
    p: usize,
) -> Vec<f32> {
    let nb = z.len() / latent.max(1);
    let rows: Vec<Vec<f32>> = weight
        .par_chunks_mut(p)
        .zip(m.par_chunks_mut(p))
        .zip(v.par_chunks_mut(p))
        .enumerate()
        .map(|(i, ((w, m), v))| {
            let zi: Vec<f32> = (0..nb).map(|b| z[b * latent + i]).collect();
            fused_head_row(h, (w, m, v), &zi, dtheta, p)
        })
        .collect();
    let mut dz = vec![0.0f32; nb * latent];
    for (i, r) in rows.iter().enumerate() {
        for (b, &x) in r.iter().enumerate() {
            dz[b * latent + i] = x;
        }
    }
    dz
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_update_equals_materialised_gradient_then_adam() {
        let (latent, p, nb) = (3, 150, 2);
        let z: Vec<f32> = (0..nb * latent).map(|i| (i as f32 * 0.7).sin()).collect();
        let dt: Vec<f32> = (0..nb * p).map(|i| (i as f32 * 0.13).cos() * 0.01).collect();
        let w0: Vec<f32> = (0..latent * p).map(|i| (i as f32 * 0.31).sin()).collect();
        let m0: Vec<f32> = (0..latent * p).map(|i| (i as f32 * 0.05).cos() * 1e-3).collect();
        let v0: Vec<f32> = (0..latent * p).map(|i| (i as f32 * 0.02).sin().abs() * 1e-5).collect();
        let st = AdamStep::new(1e-3, 0.9, 0.999, 1e-8, 0.01, 7, 0.5);
        let (mut w1, mut m1, mut v1) = (w0.clone(), m0.clone(), v0.clone());
        let dz = fused_head_update(&st, (&mut w1, &mut m1, &mut v1), &z, &dt, latent, p);
        let mut g = vec![0.0f32; latent * p];
        let mut dz_want = vec![0.0f32; nb * latent];
        for i in 0..latent {
            for j in 0..p {
                for b in 0..nb {
                    g[i * p + j] += z[b * latent + i] * dt[b * p + j];
                    dz_want[b * latent + i] += dt[b * p + j] * w0[i * p + j];
                }
            }
        }
        let (mut w2, mut m2, mut v2) = (w0, m0, v0);
        update(&st, &mut w2, &mut m2, &mut v2, &g);
        for (a, b) in w1.iter().zip(&w2).chain(m1.iter().zip(&m2)).chain(v1.iter().zip(&v2)) {
            assert!((a - b).abs() <= 1e-6 * b.abs().max(1e-3), "{a} vs {b}");
        }
        for (a, b) in dz.iter().zip(&dz_want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }
}
