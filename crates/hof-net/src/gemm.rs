//! Bounds-checked wrappers around `matrixmultiply::sgemm`, the one place where hof-net calls
//! unsafe code.
//!
//! Matrices are strided views into slices. Every wrapper checks that the largest index
//! the product touches lies inside its slice before calling the kernel, so a shape bug is a
//! panic with the dimensions rather than undefined behaviour. Callers size their buffers
//! from validated configurations, so these checks never fire on user input.

#![allow(unsafe_code)]

/// A read-only strided matrix: element `(i, j)` is `data[i * rs + j * cs]`.
#[derive(Clone, Copy)]
pub(crate) struct Mat<'a> {
    pub data: &'a [f32],
    pub rows: usize,
    pub cols: usize,
    pub rs: usize,
    pub cs: usize,
}

impl<'a> Mat<'a> {
    /// A row-major `rows × cols` matrix with row stride `ld`.
    pub fn rows(data: &'a [f32], rows: usize, cols: usize, ld: usize) -> Mat<'a> {
        Mat { data, rows, cols, rs: ld, cs: 1 }
    }

    /// The transpose of a row-major `rows × cols` matrix with row stride `ld`, that is a
    /// `cols × rows` view.
    pub fn rows_t(data: &'a [f32], rows: usize, cols: usize, ld: usize) -> Mat<'a> {
        Mat { data, rows: cols, cols: rows, rs: 1, cs: ld }
    }

    fn check(&self, what: &str) {
        if self.rows == 0 || self.cols == 0 {
            return;
        }
        let last = (self.rows - 1) * self.rs + (self.cols - 1) * self.cs;
        assert!(
            last < self.data.len(),
            "gemm: {what} view {}x{} (rs {}, cs {}) needs {} elements, slice has {}",
            self.rows,
            self.cols,
            self.rs,
            self.cs,
            last + 1,
            self.data.len()
        );
    }
}

/// `C ← α·A·B + β·C` with `C` row-major (`m × n`, row stride `ldc`). With `β = 0`, `C` is
/// only written.
pub(crate) fn gemm(alpha: f32, a: Mat<'_>, b: Mat<'_>, beta: f32, c: &mut [f32], ldc: usize) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(b.rows, k, "gemm: inner dimensions {k} and {} differ", b.rows);
    if m == 0 || n == 0 {
        return;
    }
    assert!(ldc >= n, "gemm: output row stride {ldc} below its width {n}");
    let needed = (m - 1) * ldc + n;
    assert!(needed <= c.len(), "gemm: output {m}x{n} (ld {ldc}) needs {needed}, has {}", c.len());
    if k == 0 {
        for i in 0..m {
            for v in &mut c[i * ldc..i * ldc + n] {
                *v = if beta == 0.0 { 0.0 } else { *v * beta };
            }
        }
        return;
    }
    a.check("A");
    b.check("B");
    let st = |s: usize| isize::try_from(s).unwrap_or(isize::MAX);
    // SAFETY: the checks above prove that every element the kernel reads from `a` and `b`
    // and writes to `c` lies inside its slice, `c` is borrowed mutably so it aliases
    // neither input, and its strides (ldc ≥ n, 1) make distinct elements distinct.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            alpha,
            a.data.as_ptr(),
            st(a.rs),
            st(a.cs),
            b.data.as_ptr(),
            st(b.rs),
            st(b.cs),
            beta,
            c.as_mut_ptr(),
            st(ldc),
            1,
        );
    }
}

/// Dot product with sixteen independent accumulators, summed in a fixed order: fast (the
/// compiler vectorises it) and the same bits on every run.
#[must_use]
#[inline]
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    const L: usize = 16;
    let n = a.len().min(b.len());
    let mut acc = [0.0f32; L];
    let (ac, bc) = (a[..n].chunks_exact(L), b[..n].chunks_exact(L));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for l in 0..L {
            acc[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0f32;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    let mut s = 0.0f32;
    for v in acc {
        s += v;
    }
    s + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &Mat<'_>, b: &Mat<'_>) -> Vec<f32> {
        let mut c = vec![0.0f32; a.rows * b.cols];
        for i in 0..a.rows {
            for j in 0..b.cols {
                let mut s = 0.0f64;
                for k in 0..a.cols {
                    s += f64::from(a.data[i * a.rs + k * a.cs])
                        * f64::from(b.data[k * b.rs + j * b.cs]);
                }
                c[i * b.cols + j] = s as f32;
            }
        }
        c
    }

    #[test]
    fn products_of_transposed_views_match_a_naive_loop() {
        let a: Vec<f32> = (0..35).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..42).map(|i| (i as f32 * 0.11).cos()).collect();
        for (av, bv) in [
            (Mat::rows(&a, 5, 7, 7), Mat::rows(&b, 7, 6, 6)),
            (Mat::rows_t(&a, 7, 5, 5), Mat::rows(&b, 7, 6, 6)),
            (Mat::rows(&a, 5, 7, 7), Mat::rows_t(&b, 6, 7, 7)),
        ] {
            let want = naive(&av, &bv);
            let mut got = vec![1.0f32; 30];
            gemm(1.0, av, bv, 0.0, &mut got, 6);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-5, "{g} vs {w}");
            }
        }
    }

    #[test]
    fn dot_matches_a_plain_sum() {
        let a: Vec<f32> = (0..37).map(|i| i as f32 * 0.5).collect();
        let b: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.01).collect();
        let want: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - want).abs() < 1e-3);
    }
}
