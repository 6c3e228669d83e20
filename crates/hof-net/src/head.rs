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
        let (latent, p) = (self.latent, self.generated);
        let starts: Vec<usize> = (0..p).step_by(HEAD_COLS).collect();
        let one = |s: usize, out: &mut [f32]| {
            let n = HEAD_COLS.min(p - s);
            let block = &self.data[s * latent..(s + n) * latent];
            for row in out.chunks_exact_mut(n) {
                row.copy_from_slice(&bias[s..s + n]);
            }
            for (i, h) in block.chunks_exact(n).enumerate() {
                for (row, zb) in out.chunks_exact_mut(n).zip(z.chunks_exact(latent)) {
                    let zi = zb[i];
                    for (o, hv) in row.iter_mut().zip(h) {
                        *o += zi * hv;
                    }
                }
            }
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
        // P = 2W² + 13W + 1 with W = 40: 3,721 columns, one full block and a partial one.
        let cfg = ModelConfig {
            width: 40,
            point_layers: vec![8, 24],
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
