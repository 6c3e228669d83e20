//! The head's weights stored for inference: column blocks, each contiguous, so that
//! [`BlockedHead::forward`] reads the whole `latent × P` matrix as long sequential streams
//! (at W = 256 it is 139 MB, far beyond the caches, and the product is bound by the memory's
//! read bandwidth). Row-major `[latent, P]` rows of a block's columns are 8 KB apart pieces
//! of a 540 KB stride, where the hardware prefetcher restarts at every page.

use rayon::prelude::*;

/// Columns per block, the same as training's `step::head_forward`.
pub(crate) const HEAD_COLS: usize = 2048;

/// `H` (`latent × P`) as column blocks of [`HEAD_COLS`]: block `k` holds columns
/// `s = k · HEAD_COLS .. s + n` as `latent` rows of `n`, starting at `s · latent`.
#[derive(Clone, Debug)]
pub(crate) struct BlockedHead {
    latent: usize,
    generated: usize,
    data: Vec<f32>,
}

impl BlockedHead {
    /// From the row-major `[latent, generated]` weights.
    pub fn from_rows(rows: &[f32], latent: usize, generated: usize) -> BlockedHead {
        let mut data = vec![0.0f32; latent * generated];
        for (s, block) in blocks(latent, generated, &mut data) {
            let n = block.len() / latent.max(1);
            for (i, dst) in block.chunks_exact_mut(n.max(1)).enumerate() {
                dst.copy_from_slice(&rows[i * generated + s..i * generated + s + n]);
            }
        }
        BlockedHead { latent, generated, data }
    }

    /// Back to the row-major `[latent, generated]` weights, the same values.
    pub fn to_rows(&self) -> Vec<f32> {
        let (latent, p) = (self.latent, self.generated);
        let mut rows = vec![0.0f32; latent * p];
        let mut s = 0;
        while s < p {
            let n = HEAD_COLS.min(p - s);
            let block = &self.data[s * latent..(s + n) * latent];
            for (i, src) in block.chunks_exact(n).enumerate() {
                rows[i * p + s..i * p + s + n].copy_from_slice(src);
            }
            s += n;
        }
        rows
    }

    /// `Θ = bias + Z · H` for `nb` latent codes (`nb × latent`), `nb × P` row-major, in
    /// parallel over the blocks. Every weight is `bias_j`, then `+ z_i · h_ij` for `i` in
    /// order, each product rounded before its sum: the arithmetic of training's
    /// `step::head_forward`, so the same bits.
    pub fn forward(&self, bias: &[f32], z: &[f32], nb: usize) -> Vec<f32> {
        self.forward_with(bias, z, nb, accumulate)
    }

    /// [`BlockedHead::forward`] with the loop it had before [`accumulate`]: one product at
    /// a time into every output, compiled for the baseline CPU. The same bits, for
    /// side-by-side benches and tests.
    pub fn forward_one_by_one(&self, bias: &[f32], z: &[f32], nb: usize) -> Vec<f32> {
        self.forward_with(bias, z, nb, accumulate_one_by_one)
    }

    fn forward_with(
        &self,
        bias: &[f32],
        z: &[f32],
        nb: usize,
        accumulate: fn(&mut [f32], &[f32], &[f32], usize, usize),
    ) -> Vec<f32> {
        let (latent, p) = (self.latent, self.generated);
        let starts: Vec<usize> = (0..p).step_by(HEAD_COLS).collect();
        let one = |s: usize, out: &mut [f32]| {
            let n = HEAD_COLS.min(p - s);
            let block = &self.data[s * latent..(s + n) * latent];
            for row in out.chunks_exact_mut(n) {
                row.copy_from_slice(&bias[s..s + n]);
            }
            accumulate(out, z, block, n, latent);
        };
        if nb == 1 {
            let mut theta = vec![0.0f32; p];
            theta.par_chunks_mut(HEAD_COLS).zip(&starts).for_each(|(out, &s)| one(s, out));
            return theta;
        }
        let parts: Vec<Vec<f32>> = starts
            .par_iter()
            .map(|&s| {
                let mut out = vec![0.0f32; nb * HEAD_COLS.min(p - s)];
                one(s, &mut out);
                out
            })
            .collect();
        let mut theta = vec![0.0f32; nb * p];
        for (&s, part) in starts.iter().zip(&parts) {
            let n = HEAD_COLS.min(p - s);
            for (b, src) in part.chunks_exact(n).enumerate() {
                theta[b * p + s..b * p + s + n].copy_from_slice(src);
            }
        }
        theta
    }
}

/// `out[b][j] += z[b][i] · block[i][j]` for `i` in order, each product rounded and then
/// added (no fused multiply-add), for the `nb` codes of `z` (`nb × latent`) and one block
/// (`latent` rows of `n`, `out` `nb` rows of `n`). The AVX build of the same loops where the
/// CPU has it (wider registers; the IEEE products and sums, so the same bits).
fn accumulate(out: &mut [f32], z: &[f32], block: &[f32], n: usize, latent: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the only requirement of `accumulate_avx`.
        #[allow(unsafe_code)]
        unsafe {
            accumulate_avx(out, z, block, n, latent);
        }
        return;
    }
    accumulate_body(out, z, block, n, latent);
}

/// [`accumulate_body`] compiled for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn accumulate_avx(out: &mut [f32], z: &[f32], block: &[f32], n: usize, latent: usize) {
    accumulate_body(out, z, block, n, latent);
}

/// Latent rows folded into the outputs per pass over them: each output is loaded and
/// stored once per four products instead of once per product.
const FOLD: usize = 4;

/// The loops of [`accumulate`]: per group of [`FOLD`] rows of the block, each code's
/// outputs take the group's products in order of the latent index, so every output is
/// `((o + z_i h_i) + z_{i+1} h_{i+1}) + …` exactly as one product at a time gives it.
#[inline(always)]
fn accumulate_body(out: &mut [f32], z: &[f32], block: &[f32], n: usize, latent: usize) {
    if n == 0 || latent == 0 {
        return;
    }
    let mut groups = block.chunks_exact(FOLD * n);
    let mut i = 0;
    for g in groups.by_ref() {
        let (h0, rest) = g.split_at(n);
        let (h1, rest) = rest.split_at(n);
        let (h2, h3) = rest.split_at(n);
        for (row, zb) in out.chunks_exact_mut(n).zip(z.chunks_exact(latent)) {
            let Some(&[z0, z1, z2, z3]) = zb.get(i..i + FOLD) else { continue };
            for ((((o, a), b), c), d) in row.iter_mut().zip(h0).zip(h1).zip(h2).zip(h3) {
                *o = (((*o + z0 * a) + z1 * b) + z2 * c) + z3 * d;
            }
        }
        i += FOLD;
    }
    for h in groups.remainder().chunks_exact(n) {
        for (row, zb) in out.chunks_exact_mut(n).zip(z.chunks_exact(latent)) {
            let zi = zb.get(i).copied().unwrap_or(0.0);
            for (o, hv) in row.iter_mut().zip(h) {
                *o += zi * hv;
            }
        }
        i += 1;
    }
}

/// [`accumulate`] one latent row at a time, the loop [`BlockedHead::forward`] had before.
fn accumulate_one_by_one(out: &mut [f32], z: &[f32], block: &[f32], n: usize, latent: usize) {
    if n == 0 || latent == 0 {
        return;
    }
    for (i, h) in block.chunks_exact(n).enumerate() {
        for (row, zb) in out.chunks_exact_mut(n).zip(z.chunks_exact(latent)) {
            let zi = zb.get(i).copied().unwrap_or(0.0);
            for (o, hv) in row.iter_mut().zip(h) {
                *o += zi * hv;
            }
        }
    }
}

/// The blocks of `data` (`latent × generated`) with their first columns.
fn blocks(latent: usize, generated: usize, data: &mut [f32]) -> Vec<(usize, &mut [f32])> {
    let mut out = Vec::new();
    let mut rest = data;
    let mut s = 0;
    while s < generated {
        let n = HEAD_COLS.min(generated - s);
        let (block, tail) = rest.split_at_mut(n * latent);
        out.push((s, block));
        rest = tail;
        s += n;
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::ModelConfig;
    use crate::params::Params;

    #[test]
    fn blocked_head_gives_the_training_heads_bits_and_round_trips() {
        // Latent codes of 24 (whole groups of four rows) and 27 (three rows left over).
        for latent in [24, 27] {
            check_head(latent);
        }
    }

    fn check_head(latent_size: usize) {
        // P = 2W² + 13W + 1 with W = 40: 3,721 columns, one full block and a partial one.
        let cfg = ModelConfig {
            width: 40,
            point_layers: vec![8, latent_size],
            global_layers: Vec::new(),
            ..ModelConfig::default()
        };
        let params = Params::init(&cfg, 11);
        let (latent, p) = (params.latent, params.generated);
        assert!(p > HEAD_COLS && !p.is_multiple_of(HEAD_COLS));
        let head = BlockedHead::from_rows(&params.head_w, latent, p);
        assert_eq!(head.to_rows(), params.head_w);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for nb in [1usize, 3] {
            let z: Vec<f32> =
                (0..nb * latent).map(|i| ((i * 37 % 101) as f32 - 50.0) / 17.0).collect();
            let want = crate::step::head_forward(&params, &z, nb);
            let got = head.forward(&params.head_b, &z, nb);
            assert_eq!(bits(&got), bits(&want), "{nb} codes");
            let before = head.forward_one_by_one(&params.head_b, &z, nb);
            assert_eq!(bits(&got), bits(&before), "{nb} codes, one by one");
            // And the plain loop: bias, then each product in order of the latent index.
            for b in 0..nb {
                for j in [0, 1, HEAD_COLS - 1, HEAD_COLS, p - 1] {
                    let mut o = params.head_b[j];
                    for i in 0..latent {
                        o += z[b * latent + i] * params.head_w[i * p + j];
                    }
                    assert_eq!(got[b * p + j].to_bits(), o.to_bits(), "code {b} weight {j}");
                }
            }
        }
    }
}
