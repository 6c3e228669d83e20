//! The generated c2g MLP `8 → W → W → W → 1` (ReLU): where each weight sits in the flat
//! vector the head writes, and its forward and backward passes over a block of pairs,
//! written with `sgemm` because its weights change with every workspace.

use crate::HeadKind;
use crate::gemm::{Mat, dot, gemm};

/// Offsets of the generated MLP's tensors in its flat parameter vector θ.
///
/// Order: `W1 [d, W]`, `b1 [W]`, `W2 [W, W]`, `b2 [W]`, `W3 [W, W]`, `b3 [W]`, `w4 [W]`,
/// `b4 [1]`; matrices are row-major with the input index first, so a layer is
/// `h_out = relu(h_in · W + b)`. `d` is the input width (8 for the paper's inputs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub w: usize,
    pub d: usize,
}

impl Layout {
    pub fn new(w: usize, d: usize) -> Layout {
        Layout { w, d }
    }
    pub fn params(&self) -> usize {
        2 * self.w * self.w + (self.d + 4) * self.w + 1
    }
    pub fn w1(&self) -> usize {
        0
    }
    pub fn b1(&self) -> usize {
        self.d * self.w
    }
    pub fn w2(&self) -> usize {
        (self.d + 1) * self.w
    }
    pub fn b2(&self) -> usize {
        (self.d + 1) * self.w + self.w * self.w
    }
    pub fn w3(&self) -> usize {
        (self.d + 2) * self.w + self.w * self.w
    }
    pub fn b3(&self) -> usize {
        (self.d + 2) * self.w + 2 * self.w * self.w
    }
    pub fn w4(&self) -> usize {
        (self.d + 3) * self.w + 2 * self.w * self.w
    }
    pub fn b4(&self) -> usize {
        (self.d + 4) * self.w + 2 * self.w * self.w
    }

    /// Fan-in of the generated layer that parameter `j` belongs to, and whether it is a bias.
    pub fn fan_in(&self, j: usize) -> (usize, bool) {
        if j < self.b1() {
            (self.d, false)
        } else if j < self.w2() {
            (self.d, true)
        } else if j < self.b2() {
            (self.w, false)
        } else if j < self.w3() {
            (self.w, true)
        } else if j < self.b3() {
            (self.w, false)
        } else if j < self.w4() {
            (self.w, true)
        } else if j < self.b4() {
            (self.w, false)
        } else {
            (self.w, true)
        }
    }
}

/// Rows of pairs processed together by one task of a training step. Fixed, so that the
/// reduction order (and so every bit of the result) does not depend on the thread count.
pub(crate) const BLOCK_ROWS: usize = 1024;

/// Activations of one block: `h1`, `h2`, `h3` and one gradient buffer, each `rows × W`.
pub(crate) struct Scratch {
    pub h1: Vec<f32>,
    pub h2: Vec<f32>,
    pub h3: Vec<f32>,
    pub d: Vec<f32>,
    pub out: Vec<f32>,
}

impl Scratch {
    pub fn new(rows: usize, w: usize) -> Scratch {
        Scratch {
            h1: vec![0.0; rows * w],
            h2: vec![0.0; rows * w],
            h3: vec![0.0; rows * w],
            d: vec![0.0; rows * w],
            out: vec![0.0; rows],
        }
    }
}

/// `h ← relu(h + b)` for every row of a row-major `rows × W` matrix.
fn bias_relu(h: &mut [f32], b: &[f32], w: usize) {
    for row in h.chunks_exact_mut(w) {
        for (v, bj) in row.iter_mut().zip(b) {
            *v = (*v + bj).max(0.0);
        }
    }
}

/// Adds the rows of `d` (`rows × W`) into `g` in row order.
fn col_sums(d: &[f32], w: usize, g: &mut [f32]) {
    g.fill(0.0);
    for row in d.chunks_exact(w) {
        for (gj, v) in g.iter_mut().zip(row) {
            *gj += v;
        }
    }
}

/// Forward pass of `rows` pairs (`x` is `rows × d`): fills the activations and
/// `s.out[..rows]` with the raw outputs.
pub(crate) fn forward(lay: Layout, theta: &[f32], x: &[f32], rows: usize, s: &mut Scratch) {
    let w = lay.w;
    let n = rows * w;
    gemm(
        1.0,
        Mat::rows(x, rows, lay.d, lay.d),
        Mat::rows(&theta[lay.w1()..], lay.d, w, w),
        0.0,
        &mut s.h1[..n],
        w,
    );
    bias_relu(&mut s.h1[..n], &theta[lay.b1()..lay.b1() + w], w);
    gemm(
        1.0,
        Mat::rows(&s.h1, rows, w, w),
        Mat::rows(&theta[lay.w2()..], w, w, w),
        0.0,
        &mut s.h2[..n],
        w,
    );
    bias_relu(&mut s.h2[..n], &theta[lay.b2()..lay.b2() + w], w);
    gemm(
        1.0,
        Mat::rows(&s.h2, rows, w, w),
        Mat::rows(&theta[lay.w3()..], w, w, w),
        0.0,
        &mut s.h3[..n],
        w,
    );
    bias_relu(&mut s.h3[..n], &theta[lay.b3()..lay.b3() + w], w);
    let w4 = &theta[lay.w4()..lay.w4() + w];
    let b4 = theta[lay.b4()];
    for (o, row) in s.out[..rows].iter_mut().zip(s.h3[..n].chunks_exact(w)) {
        *o = dot(row, w4) + b4;
    }
}

/// Backward pass after [`forward`]: `dout` holds dL/d(raw output) per row; writes
/// dL/dθ of these rows into `g` (length `lay.params()`, overwritten). Destroys the
/// activations.
pub(crate) fn backward(
    lay: Layout,
    theta: &[f32],
    x: &[f32],
    rows: usize,
    dout: &[f32],
    s: &mut Scratch,
    g: &mut [f32],
) {
    let w = lay.w;
    let n = rows * w;
    let Scratch { h1, h2, h3, d, .. } = s;
    let (h1, h2, h3, d) = (&mut h1[..n], &mut h2[..n], &mut h3[..n], &mut d[..n]);
    // Output layer.
    gemm(
        1.0,
        Mat::rows_t(h3, rows, w, w),
        Mat::rows(dout, rows, 1, 1),
        0.0,
        &mut g[lay.w4()..lay.w4() + w],
        1,
    );
    let mut db4 = 0.0f32;
    for v in &dout[..rows] {
        db4 += v;
    }
    g[lay.b4()] = db4;
    // Third hidden layer: d3 = dout ⊗ w4 ⊙ [h3 > 0], in `d`.
    let w4 = &theta[lay.w4()..lay.w4() + w];
    for ((drow, hrow), &dy) in d.chunks_exact_mut(w).zip(h3.chunks_exact(w)).zip(dout) {
        for ((dv, &hv), &wv) in drow.iter_mut().zip(hrow).zip(w4) {
            *dv = if hv > 0.0 { dy * wv } else { 0.0 };
        }
    }
    gemm(
        1.0,
        Mat::rows_t(h2, rows, w, w),
        Mat::rows(d, rows, w, w),
        0.0,
        &mut g[lay.w3()..lay.b3()],
        w,
    );
    col_sums(d, w, &mut g[lay.b3()..lay.w4()]);
    // Second hidden layer: d2 = d3 · W3ᵀ ⊙ [h2 > 0], in `h3` (no longer needed).
    gemm(1.0, Mat::rows(d, rows, w, w), Mat::rows_t(&theta[lay.w3()..], w, w, w), 0.0, h3, w);
    mask(h3, h2);
    gemm(
        1.0,
        Mat::rows_t(h1, rows, w, w),
        Mat::rows(h3, rows, w, w),
        0.0,
        &mut g[lay.w2()..lay.b2()],
        w,
    );
    col_sums(h3, w, &mut g[lay.b2()..lay.w3()]);
    // First hidden layer: d1 = d2 · W2ᵀ ⊙ [h1 > 0], in `d`.
    gemm(1.0, Mat::rows(h3, rows, w, w), Mat::rows_t(&theta[lay.w2()..], w, w, w), 0.0, d, w);
    mask(d, h1);
    gemm(
        1.0,
        Mat::rows_t(x, rows, lay.d, lay.d),
        Mat::rows(d, rows, w, w),
        0.0,
        &mut g[lay.w1()..lay.b1()],
        w,
    );
    col_sums(d, w, &mut g[lay.b1()..lay.w2()]);
}

/// `d ← d ⊙ [h > 0]`.
fn mask(d: &mut [f32], h: &[f32]) {
    for (dv, &hv) in d.iter_mut().zip(h) {
        if hv <= 0.0 {
            *dv = 0.0;
        }
    }
}

/// Numerically stable `ln(1 + eˣ)`.
#[inline]
pub(crate) fn softplus(x: f32) -> f32 {
    if x > 20.0 {
        x
    } else if x < -20.0 {
        x.exp()
    } else {
        x.exp().ln_1p()
    }
}

/// `1 / (1 + e⁻ˣ)`.
#[inline]
pub(crate) fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// The predicted scaled cost from the raw output `o` (and the scaled RS distance for the
/// lower-bound head).
#[inline]
pub(crate) fn predict(head: HeadKind, o: f32, rs: f32) -> f32 {
    match head {
        HeadKind::Plain => o,
        HeadKind::LowerBound => rs * (1.0 + softplus(o)),
    }
}

/// d(prediction)/d(raw output).
#[inline]
pub(crate) fn predict_grad(head: HeadKind, o: f32, rs: f32) -> f32 {
    match head {
        HeadKind::Plain => 1.0,
        HeadKind::LowerBound => rs * sigmoid(o),
    }
}
