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
    gemm_with(alpha, a, b, beta, c, ldc, true);
}

/// `c ← a · b` (`c` row-major, row stride `ldc`), the same bits as `gemm(1.0, a, b, 0.0, c,
/// ldc)` where `b` is finite, faster where `a` has many zeros (the ReLU activations of the
/// generated MLP): for each group of six rows it multiplies only the inner indices where
/// one of the six is not zero.
///
/// Why the bits are the same: both kernels accumulate each element from +0 with fused
/// multiply-adds in order of the inner index (see the `small` module), and a step whose
/// `a` value is ±0 adds `±0 · b`, a zero, which leaves a non-zero sum unchanged and a +0
/// sum +0 (the sum starts at +0, and a fused multiply-add that rounds to zero gives +0
/// unless both its terms are -0, so it is never -0). Skipping the step changes nothing.
/// `NaN` values of `a` are not skipped. With an infinite or `NaN` value in `b`, `0 · b` is
/// `NaN`, and the caller must use [`gemm`].
pub(crate) fn gemm_sparse_a(a: Mat<'_>, b: Mat<'_>, c: &mut [f32], ldc: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        let (m, k, n) = (a.rows, a.cols, b.cols);
        let fits = b.rows == k && m > 0 && n > 0 && ldc >= n && (m - 1) * ldc + n <= c.len();
        if fits && small::applies_any_rows(&a, &b) {
            a.check("A");
            b.check("B");
            // SAFETY: `applies_any_rows` checked the CPU, the views' layout and the inner
            // dimension; `fits` and the checks above bound every index of `a`, `b` and `c`.
            unsafe { small::gemm_skip(a, b, c, ldc) };
            return;
        }
    }
    gemm(1.0, a, b, 0.0, c, ldc);
}

/// `gemm`, with the small kernel allowed (`small_ok`) or not (only `matrixmultiply`).
fn gemm_with(
    alpha: f32,
    a: Mat<'_>,
    b: Mat<'_>,
    beta: f32,
    c: &mut [f32],
    ldc: usize,
    small_ok: bool,
) {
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
    #[cfg(target_arch = "x86_64")]
    if small_ok && alpha == 1.0 && beta == 0.0 && small::applies(&a, &b) {
        // SAFETY: `applies` checked that the CPU has AVX2 and FMA and that both views are
        // row-major with `n` a multiple of 16, and the checks above bound every index of
        // `a`, `b` and `c` that the kernel reads or writes.
        unsafe { small::gemm(a, b, c, ldc) };
        return;
    }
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

/// A kernel for the planner's small products (a few dozen rows times a W × W layer), where
/// `matrixmultiply` spends more time packing its operands than multiplying them.
///
/// It computes each output element exactly as `matrixmultiply`'s AVX2/FMA kernel does when
/// the inner dimension fits in one of its blocks (≤ 256): products accumulated with fused
/// multiply-adds from zero, in order of the inner index. So which of the two runs never
/// changes a bit (`small_kernel_gives_matrixmultiplys_bits` checks it), and the choice can
/// follow the shape alone.
#[cfg(target_arch = "x86_64")]
mod small {
    use std::arch::x86_64::{
        __m256, _CMP_NEQ_UQ, _mm256_broadcast_ss, _mm256_cmp_ps, _mm256_fmadd_ps, _mm256_loadu_ps,
        _mm256_movemask_ps, _mm256_setzero_ps, _mm256_storeu_ps,
    };

    use super::Mat;

    /// Most rows it takes; above, `matrixmultiply`'s packing pays for itself.
    pub(super) const MAX_ROWS: usize = 64;
    /// Longest inner dimension for which its sums match `matrixmultiply`'s bit for bit.
    pub(super) const MAX_INNER: usize = 256;
    /// Output columns per pass: two AVX registers.
    const COLS: usize = 16;
    /// Rows per pass: 6 × 2 accumulators, 2 registers of B and a broadcast of A fill 15 of
    /// the 16 AVX registers.
    const ROWS: usize = 6;

    /// Whether the kernel takes `a · b`: an AVX2 and FMA CPU, both operands row-major, a
    /// width that is a multiple of 16 and shapes within `MAX_ROWS` and `MAX_INNER`.
    pub(super) fn applies(a: &Mat<'_>, b: &Mat<'_>) -> bool {
        a.cs == 1
            && b.cs == 1
            && a.rows <= MAX_ROWS
            && a.cols <= MAX_INNER
            && b.cols.is_multiple_of(COLS)
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    }

    /// [`applies`] without the bound on the rows: the kernel gives `matrixmultiply`'s bits
    /// for any number of rows when the inner dimension is within `MAX_INNER`.
    pub(super) fn applies_any_rows(a: &Mat<'_>, b: &Mat<'_>) -> bool {
        a.cs == 1
            && b.cs == 1
            && a.cols <= MAX_INNER
            && b.cols.is_multiple_of(COLS)
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    }

    /// `c ← a · b` as [`gemm`] computes it, skipping for each group of rows the inner
    /// indices where every row of the group is zero (see `super::gemm_sparse_a`).
    ///
    /// # Safety
    /// `applies_any_rows(&a, &b)` must hold, and `c` must hold `(a.rows - 1) * ldc +
    /// b.cols` elements with `ldc >= b.cols`; `a.data` and `b.data` must hold every element
    /// of their views (what `Mat::check` asserts).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn gemm_skip(a: Mat<'_>, b: Mat<'_>, c: &mut [f32], ldc: usize) {
        let (m, k, n) = (a.rows, a.cols.min(MAX_INNER), b.cols);
        // The group's non-zero inner indices and its rows' values there, index-major.
        let mut idx = [0usize; MAX_INNER];
        let mut packed = [[0.0f32; ROWS]; MAX_INNER];
        let mut r0 = 0;
        while r0 < m {
            let rows = (m - r0).min(ROWS);
            // Which inner indices any row of the group has non-zero (`NaN` counts), eight
            // at a time.
            let mut mask = [0u32; MAX_INNER / 8];
            let full = k / 8;
            for r in 0..rows {
                let row = &a.data[(r0 + r) * a.rs..(r0 + r) * a.rs + k];
                for (m, v8) in mask.iter_mut().zip(row.chunks_exact(8)) {
                    // SAFETY: `v8` holds eight elements.
                    let v = unsafe { _mm256_loadu_ps(v8.as_ptr()) };
                    let nz = _mm256_cmp_ps::<_CMP_NEQ_UQ>(v, _mm256_setzero_ps());
                    *m |= _mm256_movemask_ps(nz).cast_unsigned();
                }
                if let Some(m) = mask.get_mut(full) {
                    for (b, v) in row[8 * full..].iter().enumerate() {
                        if *v != 0.0 {
                            *m |= 1 << b;
                        }
                    }
                }
            }
            let mut nnz = 0;
            for (c8, &m) in mask.iter().enumerate() {
                let mut m = m;
                while m != 0 {
                    let i = 8 * c8 + m.trailing_zeros() as usize;
                    m &= m - 1;
                    if let (Some(slot), Some(dst)) = (idx.get_mut(nnz), packed.get_mut(nnz)) {
                        *slot = i;
                        for (r, v) in dst.iter_mut().enumerate() {
                            *v = if r < rows { a.data[(r0 + r) * a.rs + i] } else { 0.0 };
                        }
                        nnz += 1;
                    }
                }
            }
            let (ix, pk) = (&idx[..nnz], &packed[..nnz]);
            let mut j = 0;
            while j < n {
                // SAFETY: rows r0..r0 + rows < m and columns j..j + 16 <= n lie inside `c`,
                // and every index in `ix` is below k, a row of `b`, as the caller
                // guarantees.
                unsafe {
                    match rows {
                        6 => skip_block::<6>(ix, pk, &b, c, ldc, r0, j),
                        5 => skip_block::<5>(ix, pk, &b, c, ldc, r0, j),
                        4 => skip_block::<4>(ix, pk, &b, c, ldc, r0, j),
                        3 => skip_block::<3>(ix, pk, &b, c, ldc, r0, j),
                        2 => skip_block::<2>(ix, pk, &b, c, ldc, r0, j),
                        _ => skip_block::<1>(ix, pk, &b, c, ldc, r0, j),
                    }
                }
                j += COLS;
            }
            r0 += rows;
        }
    }

    /// Rows `r0..r0 + R` and columns `j..j + 16` of `c ← a · b` from the group's packed
    /// values `pk` (one array of `ROWS` per index in `ix`).
    ///
    /// # Safety
    /// As for [`gemm_skip`], with `r0 + R <= a.rows`, `j + 16 <= b.cols`, every index in
    /// `ix` below `b.rows` and `pk.len() == ix.len()`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn skip_block<const R: usize>(
        ix: &[usize],
        pk: &[[f32; ROWS]],
        b: &Mat<'_>,
        c: &mut [f32],
        ldc: usize,
        r0: usize,
        j: usize,
    ) {
        let mut acc: [[__m256; 2]; R] = [[_mm256_setzero_ps(); 2]; R];
        let bp = b.data.as_ptr();
        for (&i, vals) in ix.iter().zip(pk) {
            // SAFETY: element (i, j..j + 16) of b lies inside its slice by the contract.
            unsafe {
                let b0 = _mm256_loadu_ps(bp.add(i * b.rs + j));
                let b1 = _mm256_loadu_ps(bp.add(i * b.rs + j + 8));
                for (r, acc) in acc.iter_mut().enumerate() {
                    let x = _mm256_broadcast_ss(&vals[r]);
                    acc[0] = _mm256_fmadd_ps(x, b0, acc[0]);
                    acc[1] = _mm256_fmadd_ps(x, b1, acc[1]);
                }
            }
        }
        let cp = c.as_mut_ptr();
        for (r, acc) in acc.iter().enumerate() {
            // SAFETY: row r0 + r < m, columns j..j + 16 <= n: inside `c` by the contract.
            unsafe {
                let out = cp.add((r0 + r) * ldc + j);
                _mm256_storeu_ps(out, acc[0]);
                _mm256_storeu_ps(out.add(8), acc[1]);
            }
        }
    }

    /// `c ← a · b`, `c` row-major with row stride `ldc`.
    ///
    /// # Safety
    /// `applies(&a, &b)` must hold, and `c` must hold `(a.rows - 1) * ldc + b.cols`
    /// elements with `ldc >= b.cols`; `a.data` and `b.data` must hold every element of
    /// their views (what `Mat::check` asserts).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn gemm(a: Mat<'_>, b: Mat<'_>, c: &mut [f32], ldc: usize) {
        let (m, n) = (a.rows, b.cols);
        let mut r0 = 0;
        while r0 < m {
            let rows = (m - r0).min(ROWS);
            let mut j = 0;
            while j < n {
                // SAFETY: rows r0..r0 + rows < m and columns j..j + 16 <= n lie inside the
                // views and `c`, as the caller guarantees.
                unsafe {
                    match rows {
                        6 => block::<6>(&a, &b, c, ldc, r0, j),
                        5 => block::<5>(&a, &b, c, ldc, r0, j),
                        4 => block::<4>(&a, &b, c, ldc, r0, j),
                        3 => block::<3>(&a, &b, c, ldc, r0, j),
                        2 => block::<2>(&a, &b, c, ldc, r0, j),
                        _ => block::<1>(&a, &b, c, ldc, r0, j),
                    }
                }
                j += COLS;
            }
            r0 += rows;
        }
    }

    /// Rows `r0..r0 + R` and columns `j..j + 16` of `c ← a · b`.
    ///
    /// # Safety
    /// As for [`gemm`], with `r0 + R <= a.rows` and `j + 16 <= b.cols`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn block<const R: usize>(
        a: &Mat<'_>,
        b: &Mat<'_>,
        c: &mut [f32],
        ldc: usize,
        r0: usize,
        j: usize,
    ) {
        let mut acc: [[__m256; 2]; R] = [[_mm256_setzero_ps(); 2]; R];
        let (ap, bp) = (a.data.as_ptr(), b.data.as_ptr());
        for i in 0..a.cols {
            // SAFETY: element (i, j..j + 16) of b and (r0 + r, i) of a lie inside their
            // slices by the caller's contract.
            unsafe {
                let b0 = _mm256_loadu_ps(bp.add(i * b.rs + j));
                let b1 = _mm256_loadu_ps(bp.add(i * b.rs + j + 8));
                for (r, acc) in acc.iter_mut().enumerate() {
                    let x = _mm256_broadcast_ss(&*ap.add((r0 + r) * a.rs + i));
                    acc[0] = _mm256_fmadd_ps(x, b0, acc[0]);
                    acc[1] = _mm256_fmadd_ps(x, b1, acc[1]);
                }
            }
        }
        let cp = c.as_mut_ptr();
        for (r, acc) in acc.iter().enumerate() {
            // SAFETY: row r0 + r < m, columns j..j + 16 <= n: inside `c` by the contract.
            unsafe {
                let out = cp.add((r0 + r) * ldc + j);
                _mm256_storeu_ps(out, acc[0]);
                _mm256_storeu_ps(out.add(8), acc[1]);
            }
        }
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

    /// `c ← a · b` through `matrixmultiply` alone, for comparison with the small kernel.
    fn with_matrixmultiply(a: &Mat<'_>, b: &Mat<'_>) -> Vec<f32> {
        let mut c = vec![0.0f32; a.rows * b.cols];
        gemm_with(1.0, *a, *b, 0.0, &mut c, b.cols, false);
        c
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn small_kernel_gives_matrixmultiplys_bits() {
        if !small::applies(&Mat::rows(&[0.0; 16], 1, 1, 1), &Mat::rows(&[0.0; 16], 1, 16, 16)) {
            eprintln!("no AVX2/FMA: the small kernel never runs here");
            return;
        }
        // Values with a sign and many mantissa bits, so that a different order of the sums
        // or a multiply rounded apart from its add shows.
        let fill = |len: usize, seed: u32| -> Vec<f32> {
            (0..len)
                .map(|i| {
                    let h = (i as u32).wrapping_mul(2_654_435_761).wrapping_add(seed);
                    (h >> 8) as f32 / (1u32 << 24) as f32 - 0.5
                })
                .collect()
        };
        let mut taken = 0;
        for (k, n) in [(4, 16), (8, 64), (64, 64), (128, 128), (256, 256), (8, 256), (256, 48)] {
            for m in [1, 2, 5, 6, 7, 13, 36, 64] {
                // Row strides wider than the rows, in all three matrices.
                let (lda, ldb, ldc) = (k + 3, n + 5, n + 16);
                let (a, b) = (fill(m * lda, 1), fill(k * ldb, 2));
                let (av, bv) = (Mat::rows(&a, m, k, lda), Mat::rows(&b, k, n, ldb));
                assert!(small::applies(&av, &bv));
                taken += 1;
                let mut got = vec![f32::NAN; m * ldc];
                gemm(1.0, av, bv, 0.0, &mut got, ldc);
                let want = with_matrixmultiply(&av, &bv);
                for (i, row) in got.chunks(ldc).enumerate() {
                    for (j, (g, w)) in row[..n].iter().zip(&want[i * n..(i + 1) * n]).enumerate() {
                        assert_eq!(g.to_bits(), w.to_bits(), "m {m} k {k} n {n} at ({i}, {j})");
                    }
                    // The padding between rows is left alone.
                    assert!(row[n..].iter().all(|v| v.is_nan()), "m {m} k {k} n {n} row {i}");
                }
            }
        }
        assert_eq!(taken, 56);
        // Shapes it leaves to matrixmultiply.
        let x = fill(65 * 256, 3);
        assert!(!small::applies(&Mat::rows(&x, 65, 256, 256), &Mat::rows(&x, 256, 64, 64)));
        assert!(!small::applies(&Mat::rows(&x, 8, 257, 257), &Mat::rows(&x, 257, 16, 16)));
        assert!(!small::applies(&Mat::rows(&x, 8, 64, 64), &Mat::rows(&x, 64, 40, 40)));
        assert!(!small::applies(&Mat::rows_t(&x, 64, 8, 8), &Mat::rows(&x, 64, 64, 64)));
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn skipping_zeros_of_a_gives_the_dense_products_bits() {
        let probe = (Mat::rows(&[0.0; 16], 1, 1, 1), Mat::rows(&[0.0; 16], 1, 16, 16));
        if !small::applies(&probe.0, &probe.1) {
            eprintln!("no AVX2/FMA: the skipping kernel never runs here");
            return;
        }
        let fill = |len: usize, seed: u32| -> Vec<f32> {
            (0..len)
                .map(|i| {
                    let h = (i as u32).wrapping_mul(2_654_435_761).wrapping_add(seed);
                    (h >> 8) as f32 / (1u32 << 24) as f32 - 0.5
                })
                .collect()
        };
        for (k, n) in [(9, 64), (64, 64), (256, 256), (200, 48)] {
            for m in [1, 5, 6, 13, 36, 64, 100, 256] {
                let (lda, ldc) = (k + 3, n + 16);
                // ReLU'd values: about half are zero, some of them -0; a few rows and
                // columns are zero throughout, and one group of rows is all zero.
                let mut a = fill(m * lda, 7);
                for (t, v) in a.iter_mut().enumerate() {
                    let (r, i) = (t / lda, t % lda);
                    if *v < 0.0 || r % 11 == 3 || i % 17 == 5 || (6..12).contains(&r) {
                        *v = if t % 3 == 0 { -0.0 } else { 0.0 };
                    }
                }
                let bm = fill(k * n, 9);
                let (av, bv) = (Mat::rows(&a, m, k, lda), Mat::rows(&bm, k, n, n));
                let mut want = vec![f32::NAN; m * ldc];
                gemm(1.0, av, bv, 0.0, &mut want, ldc);
                let mut got = vec![f32::NAN; m * ldc];
                gemm_sparse_a(av, bv, &mut got, ldc);
                for (i, (g, w)) in got.chunks(ldc).zip(want.chunks(ldc)).enumerate() {
                    for (j, (g, w)) in g[..n].iter().zip(&w[..n]).enumerate() {
                        assert_eq!(g.to_bits(), w.to_bits(), "m {m} k {k} n {n} at ({i}, {j})");
                    }
                    assert!(g[n..].iter().all(|v| v.is_nan()), "padding of row {i}");
                }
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
