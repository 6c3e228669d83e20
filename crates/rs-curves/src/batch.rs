//! The batched length-only Reeds-Shepp query: four pairs at a time in the lanes of AVX2
//! vectors where the CPU has them (detected at run time), one at a time otherwise.
//!
//! The vector kernel is a lane-wise transcription of the scalar search in `solver` for the
//! length-only sink: the same operations on the same operands in the same order, with every
//! `if … { return None }` turned into a lane mask. Additions, multiplications, divisions and
//! square roots are correctly rounded in both, no multiply-add is fused (the kernel enables
//! AVX2 only, not FMA, and Rust never contracts on its own), and the running bound of each
//! lane prunes exactly the candidates that the scalar search prunes for that pair, so every
//! lane's length is bit-identical to [`crate::ReedsShepp::distance`] of its pair.
//!
//! Only the skipping of work differs. Values never depend on the bound, only masks do, so
//! the kernel may compute a value the scalar search would have skipped: it decides a
//! family's skips with the bound at the start of the family (a superset of the lanes that
//! each image, with its own later bound, needs), packs the `atan2` of a family's four images
//! lane by lane into as few calls as it can, and runs the last, rarely useful formulas
//! (`C|C|C`, `C C C C`) only for a queue of the pairs whose bound they can still beat.
//!
//! The few steps that the scalar search hands to the system library (the `cos` of the
//! `C C C C` formulas, `normalize_angle` of headings or angles beyond ±3π) are done lane by
//! lane with the same library calls. Pairs that the scalar query rejects (non-finite or
//! out-of-range poses), and any lane without a finite length, are recomputed by the scalar
//! query, which then also supplies the error.

use crate::curves::rs_distance;
use crate::{Pose, RsError};

/// Lengths of the pairs into `out` (metres), bit-identical to [`rs_distance`] of each pair.
/// Every pair is computed; failed pairs get NaN, and the first failure is returned.
pub(crate) fn distances(rho: f64, pairs: &[(Pose, Pose)], out: &mut [f64]) -> Result<(), RsError> {
    if pairs.len() != out.len() {
        return Err(RsError::LengthMismatch { pairs: pairs.len(), out: out.len() });
    }
    let mut first: Option<RsError> = None;
    let done = vector(rho, pairs, out, &mut first);
    for (index, ((a, b), d)) in pairs.iter().zip(out.iter_mut()).enumerate().skip(done) {
        *d = scalar_or_nan(rho, a, b, index, &mut first);
    }
    first.map_or(Ok(()), Err)
}

/// [`distances`] from each of `from` to `to`, through a small buffer of pairs.
pub(crate) fn distances_to(
    rho: f64,
    from: &[Pose],
    to: &Pose,
    out: &mut [f64],
) -> Result<(), RsError> {
    if from.len() != out.len() {
        return Err(RsError::LengthMismatch { pairs: from.len(), out: out.len() });
    }
    const CHUNK: usize = 64;
    let mut buf = [(*to, *to); CHUNK];
    let mut first: Option<RsError> = None;
    for (k, (f, o)) in from.chunks(CHUNK).zip(out.chunks_mut(CHUNK)).enumerate() {
        let pairs = &mut buf[..f.len()];
        for (p, a) in pairs.iter_mut().zip(f) {
            p.0 = *a;
        }
        if let Err(e) = distances(rho, pairs, o)
            && first.is_none()
        {
            first = Some(match e {
                RsError::Pair { index, source } => {
                    RsError::Pair { index: index + k * CHUNK, source }
                }
                e => e,
            });
        }
    }
    first.map_or(Ok(()), Err)
}

/// One pair through the scalar query; NaN and the first error recorded on failure.
#[inline]
fn scalar_or_nan(rho: f64, a: &Pose, b: &Pose, index: usize, first: &mut Option<RsError>) -> f64 {
    match rs_distance(a, b, rho) {
        Ok(d) => d,
        Err(e) => {
            // Pairs waiting for the tail finish late: keep the failure of the lowest index.
            if !matches!(first, Some(RsError::Pair { index: j, .. }) if *j < index) {
                *first = Some(RsError::Pair { index, source: Box::new(e) });
            }
            f64::NAN
        }
    }
}

/// The pairs that the vector kernel can take (whole groups of four, on a CPU with AVX2);
/// returns how many it did.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
fn vector(rho: f64, pairs: &[(Pose, Pose)], out: &mut [f64], first: &mut Option<RsError>) -> usize {
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the only requirement of `avx2::distances` is a CPU with AVX2 (and AVX,
        // which AVX2 implies), checked just above.
        unsafe { avx2::distances(rho, pairs, out, first) }
    } else {
        0
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn vector(_: f64, _: &[(Pose, Pose)], _: &mut [f64], _: &mut Option<RsError>) -> usize {
    0
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    #[allow(clippy::wildcard_imports)]
    use std::arch::x86_64::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

    use super::scalar_or_nan;
    use crate::solver::{ATAN_P, COS_P, EPS, FEAS, PIO2_HI, PIO2_LO, SIN_P, TAN_PI_8};
    use crate::{MAX_RANGE, Pose, RsError, normalize_angle};

    /// Four f64 lanes; as a mask, each lane is all ones (true) or all zeros (false).
    type V = __m256d;

    const SIGN: f64 = -0.0;

    #[inline]
    #[target_feature(enable = "avx2")]
    fn splat(a: f64) -> V {
        _mm256_set1_pd(a)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn add(a: V, b: V) -> V {
        _mm256_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sub(a: V, b: V) -> V {
        _mm256_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mul(a: V, b: V) -> V {
        _mm256_mul_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn div(a: V, b: V) -> V {
        _mm256_div_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sqrt(a: V) -> V {
        _mm256_sqrt_pd(a)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn abs(a: V) -> V {
        _mm256_andnot_pd(splat(SIGN), a)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn neg(a: V) -> V {
        _mm256_xor_pd(splat(SIGN), a)
    }
    /// `a.max(b)` for a `b` that is never NaN: `a > b ? a : b` (NaN `a` gives `b`).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn max(a: V, b: V) -> V {
        _mm256_max_pd(a, b)
    }
    /// `a.min(b)` for a `b` that is never NaN: `a < b ? a : b` (NaN `a` gives `b`).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn min(a: V, b: V) -> V {
        _mm256_min_pd(a, b)
    }
    /// `if m { t } else { f }`, lane by lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sel(m: V, t: V, f: V) -> V {
        _mm256_blendv_pd(f, t, m)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn and(a: V, b: V) -> V {
        _mm256_and_pd(a, b)
    }
    /// `a & !b`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn and_not(a: V, b: V) -> V {
        _mm256_andnot_pd(b, a)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn or(a: V, b: V) -> V {
        _mm256_or_pd(a, b)
    }
    /// Whether any lane of the mask is true.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn any(m: V) -> bool {
        _mm256_movemask_pd(m) != 0
    }
    /// `a < b` (false for NaN), likewise the three below.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lt(a: V, b: V) -> V {
        _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn le(a: V, b: V) -> V {
        _mm256_cmp_pd::<_CMP_LE_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn gt(a: V, b: V) -> V {
        _mm256_cmp_pd::<_CMP_GT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn ge(a: V, b: V) -> V {
        _mm256_cmp_pd::<_CMP_GE_OQ>(a, b)
    }
    /// `a != b` (true for NaN).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn ne(a: V, b: V) -> V {
        _mm256_cmp_pd::<_CMP_NEQ_UQ>(a, b)
    }
    /// The four lanes as an array.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lanes(a: V) -> [f64; 4] {
        let lo = _mm256_castpd256_pd128(a);
        let hi = _mm256_extractf128_pd::<1>(a);
        [
            _mm_cvtsd_f64(lo),
            _mm_cvtsd_f64(_mm_unpackhi_pd(lo, lo)),
            _mm_cvtsd_f64(hi),
            _mm_cvtsd_f64(_mm_unpackhi_pd(hi, hi)),
        ]
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn from(a: [f64; 4]) -> V {
        let [a0, a1, a2, a3] = a;
        _mm256_setr_pd(a0, a1, a2, a3)
    }
    /// `f` applied to the lanes of `a` where `m` is true, `a` elsewhere: the rare steps the
    /// scalar search hands to the system library.
    #[cold]
    #[inline(never)]
    #[target_feature(enable = "avx2")]
    fn per_lane(a: V, m: V, f: impl Fn(f64) -> f64) -> V {
        let bits = _mm256_movemask_pd(m);
        let mut l = lanes(a);
        for (i, x) in l.iter_mut().enumerate() {
            if bits & (1 << i) != 0 {
                *x = f(*x);
            }
        }
        from(l)
    }

    /// [`crate::solver::wrap`], lane by lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn wrap(a: V) -> V {
        let (pi, mpi) = (splat(PI), splat(-PI));
        let hi = gt(a, pi);
        let lo = le(a, mpi);
        let am = sub(a, splat(TAU));
        let ap = add(a, splat(TAU));
        let r = sel(hi, am, sel(lo, ap, a));
        let far = or(and(hi, gt(am, pi)), and(lo, le(ap, mpi)));
        if any(far) { sel(far, per_lane(a, far, normalize_angle), r) } else { r }
    }

    /// [`wrap`] for angles known to lie in `(-3π, 3π]` (where the scalar `wrap` never
    /// calls `normalize_angle`), or NaN: for the finite goals the kernel keeps, sums of at
    /// most two angles in `[-π, π]`, or one such plus a multiple of π/2.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn wrap_near(a: V) -> V {
        let hi = gt(a, splat(PI));
        let lo = le(a, splat(-PI));
        sel(hi, sub(a, splat(TAU)), sel(lo, add(a, splat(TAU)), a))
    }

    /// [`crate::solver::sin_cos`], lane by lane, for `|x| ≤ 4` (beyond, and for NaN, the
    /// scalar one calls the system's and this one gives garbage). The kernel only takes the
    /// sines of wrapped angles, within ±π wherever the goal is finite; lanes with non-finite
    /// input are redone by the scalar query.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sin_cos(x: V) -> (V, V) {
        const ROUND: f64 = 6_755_399_441_055_744.0;
        let t = add(mul(x, splat(2.0 / PI)), splat(ROUND));
        let k = sub(t, splat(ROUND));
        let r = sub(sub(x, mul(k, splat(PIO2_HI))), mul(k, splat(PIO2_LO)));
        let w = mul(r, r);
        let mut ps = splat(SIN_P[0]);
        for &c in &SIN_P[1..] {
            ps = add(mul(ps, w), splat(c));
        }
        let mut pc = splat(COS_P[0]);
        for &c in &COS_P[1..] {
            pc = add(mul(pc, w), splat(c));
        }
        let (s, c) = (mul(r, ps), pc);
        // t is 1.5 · 2^52 + k exactly, so its low mantissa bits are k mod 4 = q, as there.
        let tb = _mm256_castpd_si256(t);
        let one = _mm256_set1_epi64x(1);
        let swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(tb, one), one));
        let sin = sel(swap, c, s);
        let cos = sel(swap, s, c);
        // Bit 1 of q (of q + 1) moved to the sign bit.
        let sign = _mm256_set1_epi64x(i64::MIN);
        let fs = _mm256_and_si256(_mm256_slli_epi64::<62>(tb), sign);
        let fc = _mm256_and_si256(_mm256_slli_epi64::<62>(_mm256_add_epi64(tb, one)), sign);
        let sin = _mm256_xor_pd(sin, _mm256_castsi256_pd(fs));
        let cos = _mm256_xor_pd(cos, _mm256_castsi256_pd(fc));
        (sin, cos)
    }

    /// [`crate::solver::atan2`], lane by lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn atan2(y: V, x: V) -> V {
        let ax = abs(x);
        let ay = abs(y);
        let c1 = le(ay, mul(splat(TAN_PI_8), ax));
        let c2 = ge(mul(ay, splat(TAN_PI_8)), ax);
        let num = sel(c1, ay, sel(c2, neg(ax), sub(ay, ax)));
        let den = sel(c1, ax, sel(c2, ay, add(ay, ax)));
        let base = sel(c1, splat(0.0), sel(c2, splat(FRAC_PI_2), splat(FRAC_PI_4)));
        let zero = splat(0.0);
        let r = sel(ne(den, zero), div(num, den), zero);
        let w = mul(r, r);
        let mut p = splat(ATAN_P[0]);
        for &c in &ATAN_P[1..] {
            p = add(mul(p, w), splat(c));
        }
        let a = add(base, add(r, mul(mul(r, w), p)));
        let sign = splat(SIGN);
        // x.is_sign_negative(): the sign bit of x, spread over the lane.
        let xneg =
            _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_setzero_si256(), _mm256_castpd_si256(x)));
        let a = sel(xneg, sub(splat(PI), a), a);
        or(_mm256_andnot_pd(sign, a), and(sign, y))
    }

    /// [`crate::solver`]'s `asin` for `z ∈ [0, 1]`, lane by lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn asin(z: V) -> V {
        let one = splat(1.0);
        atan2(z, sqrt(mul(sub(one, z), add(one, z))))
    }

    /// [`crate::solver::Goal`], four lanes.
    #[derive(Clone, Copy)]
    struct Goal {
        x: V,
        y: V,
        phi: V,
        s: V,
        c: V,
        omc: V,
        turn: V,
    }

    impl Goal {
        #[inline]
        #[target_feature(enable = "avx2")]
        fn new(x: V, y: V, phi: V) -> Goal {
            let phi = wrap_near(phi);
            let (s, c) = sin_cos(phi);
            let one = splat(1.0);
            let omc = sel(gt(c, splat(0.0)), div(mul(s, s), add(one, c)), sub(one, c));
            Goal { x, y, phi, s, c, omc, turn: wrap_near(sub(phi, splat(FRAC_PI_2))) }
        }

        /// `[g, flip, reflect, flip_reflect]`, with the flipped `turn` given.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn images(self, neg_turn: V) -> [Goal; 4] {
            let n = Goal { phi: neg(self.phi), s: neg(self.s), turn: neg_turn, ..self };
            [
                self,
                Goal { x: neg(self.x), ..n },
                Goal { y: neg(self.y), ..n },
                Goal { x: neg(self.x), y: neg(self.y), ..self },
            ]
        }

        #[inline]
        #[target_feature(enable = "avx2")]
        fn same(&self) -> (V, V) {
            (sub(self.x, self.s), sub(self.y, self.omc))
        }

        #[inline]
        #[target_feature(enable = "avx2")]
        fn opposite(&self) -> (V, V) {
            (add(self.x, self.s), sub(add(self.y, self.omc), splat(2.0)))
        }

        #[inline]
        #[target_feature(enable = "avx2")]
        fn opp_d(&self) -> V {
            let xi = add(self.x, self.s);
            let eta_p2 = add(self.y, self.omc);
            add(mul(xi, xi), mul(eta_p2, sub(eta_p2, splat(4.0))))
        }

        #[inline]
        #[target_feature(enable = "avx2")]
        fn backwards(self) -> Goal {
            Goal {
                x: add(mul(self.x, self.c), mul(self.y, self.s)),
                y: sub(mul(self.x, self.s), mul(self.y, self.c)),
                ..self
            }
        }
    }

    /// The solver's `Circles`, four lanes (the `C|C|C` arc is kept outside).
    #[derive(Clone, Copy)]
    struct Circles {
        same_norm2: V,
        same_norm: V,
        same_tangent: V,
        opp_d: V,
        opp_sqrt_d: V,
        opp_rho: V,
    }

    impl Circles {
        #[inline]
        #[target_feature(enable = "avx2")]
        fn new(g: &Goal) -> Circles {
            let (xi, eta) = g.same();
            let same_norm2 = add(mul(xi, xi), mul(eta, eta));
            let opp_d = g.opp_d();
            let zero = splat(0.0);
            Circles {
                same_norm2,
                same_norm: sqrt(same_norm2),
                same_tangent: sqrt(max(sub(same_norm2, splat(4.0)), zero)),
                opp_d,
                opp_sqrt_d: sqrt(max(opp_d, zero)),
                opp_rho: sqrt(add(splat(4.0), opp_d)),
            }
        }

        #[inline]
        fn with_opposite(&self, other: &Circles) -> Circles {
            Circles {
                opp_d: other.opp_d,
                opp_sqrt_d: other.opp_sqrt_d,
                opp_rho: other.opp_rho,
                ..*self
            }
        }
    }

    /// A formula's answer on four lanes: which are feasible (and not pruned), and their
    /// lengths (meaningful in those lanes only).
    type Sol = (V, V);

    /// `((|t| + |u|) + |v|) + fixed`, as `Sol::of`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn len_of(t: V, u: V, v: V, fixed: V) -> V {
        add(add(add(abs(t), abs(u)), abs(v)), fixed)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lsl(g: &Goal, k: &Circles, gate: V, bound: V) -> Sol {
        let (xi, eta) = g.same();
        let u = k.same_norm;
        let phi = g.phi;
        let arcs = sel(lt(phi, splat(-2.0 * EPS)), add(phi, splat(TAU)), abs(phi));
        let lb = add(u, arcs);
        let ok = and_not(all(), ge(lb, gate));
        if !any(ok) {
            return (ok, u);
        }
        let ok = and_not(ok, ge(lb, bound));
        let margin = mul(splat(EPS), u);
        let cross = sub(mul(xi, g.s), mul(eta, g.c));
        let nm = neg(margin);
        let ok = and_not(and_not(ok, lt(eta, nm)), lt(cross, nm));
        let clear = and(gt(eta, margin), gt(cross, margin));
        let zero = splat(0.0);
        let len_c = add(u, sel(gt(phi, zero), phi, add(phi, splat(TAU))));
        let ok_c = and_not(and(ok, clear), ge(len_c, bound));
        let rest = and_not(ok, clear);
        if !any(rest) {
            return (ok_c, len_c);
        }
        let t = atan2(eta, xi);
        let m_eps = splat(-EPS);
        let rest = and_not(rest, lt(t, m_eps));
        let v = wrap_near(sub(phi, t));
        let rest = and_not(rest, lt(v, m_eps));
        (or(ok_c, rest), sel(clear, len_c, len_of(t, u, v, zero)))
    }

    /// `C|C|C` up to its `atan2`, as [`lsr_pre`]; `lrl_u` is the circles'
    /// `-2 asin(|same| / 4)`. Its two lower bounds are kept as `lb` and `lb2`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrl_pre(g: &Goal, k: &Circles, lrl_u: V, gate: V) -> (LrlPre, V, V, V) {
        let (xi, eta) = g.same();
        let u1 = k.same_norm;
        let feas = and_not(all(), gt(u1, splat(4.0 * (1.0 + FEAS))));
        let lb = mul(splat(0.5), u1);
        let u = lrl_u;
        let lb2 = sub(abs(wrap_near(add(g.phi, u))), u);
        let need = and_not(and_not(feas, ge(lb, gate)), ge(lb2, gate));
        (LrlPre { feas, lb, lb2, u, phi: g.phi }, need, eta, xi)
    }

    /// [`lrl_pre`]'s state.
    #[derive(Clone, Copy)]
    struct LrlPre {
        feas: V,
        lb: V,
        lb2: V,
        u: V,
        phi: V,
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrl_post(p: &LrlPre, a: V, bound: V) -> Sol {
        let ok = and_not(and_not(p.feas, ge(p.lb, bound)), ge(p.lb2, bound));
        let u = p.u;
        let t = wrap_near(add(add(a, mul(splat(0.5), u)), splat(PI)));
        let ok = and_not(ok, lt(t, splat(-EPS)));
        let v = wrap(add(sub(p.phi, t), u));
        (ok, len_of(t, u, v, splat(0.0)))
    }

    /// The solver's `tau_omega`; `active` says which lanes need the library `cos` of `v`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn tau_omega(u: V, v: V, xi: V, eta: V, phi: V, active: V) -> (V, V) {
        let delta = wrap_near(sub(u, v));
        let (su, cu) = sin_cos(u);
        let (sd, cd) = sin_cos(delta);
        let a = sub(su, sd);
        let b = sub(sub(cu, cd), splat(1.0));
        let t1 = atan2(sub(mul(eta, a), mul(xi, b)), add(mul(xi, a), mul(eta, b)));
        let cos_v = per_lane(v, active, f64::cos);
        let t2 = add(mul(splat(2.0), sub(sub(cd, cos_v), cu)), splat(3.0));
        let tau = sel(lt(t2, splat(0.0)), wrap_near(add(t1, splat(PI))), wrap_near(t1));
        let omega = wrap(sub(add(sub(tau, u), v), phi));
        (tau, omega)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrlr_up(g: &Goal, k: &Circles, gate: V, bound: V) -> Sol {
        let (xi, eta) = g.opposite();
        let d = k.opp_d;
        let ok = and_not(all(), gt(d, splat(1e-9)));
        if !any(ok) {
            return (ok, d);
        }
        let r = sqrt(add(mul(xi, xi), mul(eta, eta)));
        let omc = div(neg(d), mul(splat(4.0), add(splat(2.0), r)));
        let ok = and_not(ok, lt(omc, splat(-FEAS)));
        let lb1 = mul(splat(8.0), omc);
        if !any(and_not(ok, ge(lb1, mul(gate, gate)))) {
            return (_mm256_setzero_pd(), d);
        }
        let ok = and_not(ok, ge(lb1, mul(bound, bound)));
        let zero = splat(0.0);
        let two = splat(2.0);
        let u = mul(two, asin(min(sqrt(mul(splat(0.5), max(omc, zero))), splat(1.0))));
        let two_u = mul(two, u);
        let lb2 = add(two_u, abs(wrap(add(g.phi, two_u))));
        if !any(and_not(ok, ge(lb2, gate))) {
            return (_mm256_setzero_pd(), d);
        }
        let ok = and_not(ok, ge(lb2, bound));
        let (t, v) = tau_omega(u, neg(u), xi, eta, g.phi, ok);
        let ok = and_not(and_not(ok, lt(t, splat(-EPS))), gt(v, splat(EPS)));
        (ok, len_of(t, u, v, u))
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrlr_um(g: &Goal, k: &Circles, gate: V, bound: V) -> Sol {
        let (xi, eta) = g.opposite();
        let d = k.opp_d;
        let ok = and(le(splat(-16.0 * FEAS), d), le(d, splat(16.0 * (1.0 + FEAS))));
        let zero = splat(0.0);
        let half_d = mul(splat(0.5), d);
        let mg = sub(gate, abs(g.phi));
        if !any(and_not(and_not(ok, le(mg, zero)), ge(half_d, mul(mg, mg)))) {
            return (_mm256_setzero_pd(), d);
        }
        let m = sub(bound, abs(g.phi));
        let ok = and_not(and_not(ok, le(m, zero)), ge(half_d, mul(m, m)));
        // d.clamp(0, 16): `if d < 0 { 0 }`, then `if d > 16 { 16 }` (NaN stays NaN).
        let sixteen = splat(16.0);
        let dc = sel(lt(d, zero), zero, d);
        let dc = sel(gt(dc, sixteen), sixteen, dc);
        let u = mul(splat(-2.0), asin(sqrt(div(dc, splat(32.0)))));
        let ok = and_not(ok, lt(u, splat(-FRAC_PI_2 - EPS)));
        let lb = add(mul(splat(-2.0), u), abs(g.phi));
        if !any(and_not(ok, ge(lb, gate))) {
            return (_mm256_setzero_pd(), d);
        }
        let ok = and_not(ok, ge(lb, bound));
        let (t, v) = tau_omega(u, u, xi, eta, g.phi, ok);
        let m_eps = splat(-EPS);
        let ok = and_not(and_not(ok, lt(t, m_eps)), lt(v, m_eps));
        (ok, len_of(t, u, v, neg(u)))
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrsr(g: &Goal, k: &Circles, gate: V, bound: V) -> Sol {
        let (xi, eta) = g.opposite();
        let d = k.opp_d;
        let ok = and_not(all(), lt(d, splat(-8.0 * FEAS)));
        let rho = k.opp_rho;
        let u = div(neg(d), add(splat(2.0), rho));
        let turn = g.turn;
        let tau = splat(TAU);
        let arcs = sel(lt(turn, splat(-2.0 * EPS)), add(turn, tau), abs(turn));
        let eps = splat(EPS);
        let h = splat(FRAC_PI_2);
        let lb = add(sub(h, u), arcs);
        let ok = and_not(ok, gt(u, eps));
        if !any(and_not(ok, ge(lb, gate))) {
            return (_mm256_setzero_pd(), u);
        }
        let ok = and_not(ok, ge(lb, bound));
        let margin = mul(eps, rho);
        let sin_v = sub(mul(xi, g.s), mul(eta, g.c));
        let ok = and_not(and_not(ok, lt(xi, neg(margin))), gt(sin_v, margin));
        let clear = and(gt(xi, margin), lt(sin_v, neg(margin)));
        let zero = splat(0.0);
        let len_c = add(sub(h, u), sel(gt(turn, zero), turn, add(turn, tau)));
        let ok_c = and_not(and(ok, clear), ge(len_c, bound));
        let rest = and_not(ok, clear);
        if !any(rest) {
            return (ok_c, len_c);
        }
        let t = atan2(xi, neg(eta));
        let rest = and_not(rest, lt(t, splat(-EPS)));
        let v = wrap_near(sub(add(t, h), g.phi));
        let rest = and_not(rest, gt(v, eps));
        (or(ok_c, rest), sel(clear, len_c, len_of(t, u, v, h)))
    }

    /// The bound-independent part of a formula whose one `atan2` gives its first free arc:
    /// the lanes that are feasible so far, the lower bound on the length that the bound is
    /// tested against, and what the rest of the formula needs.
    #[derive(Clone, Copy)]
    struct Pre {
        feas: V,
        lb: V,
        u: V,
        phi: V,
    }

    /// `L+ S+ R+` up to its `atan2`: the state, the lanes that need the angle (feasible and
    /// below `gate`), and the angle's arguments `(y, x)`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lsr_pre(g: &Goal, k: &Circles, gate: V) -> (Pre, V, V, V) {
        let (xi, eta) = g.opposite();
        let d = k.opp_d;
        let feas = and_not(all(), lt(d, mul(splat(-FEAS), add(splat(8.0), d))));
        let u = k.opp_sqrt_d;
        let lb = add(u, abs(g.phi));
        let two = splat(2.0);
        let st = add(mul(eta, u), mul(two, xi));
        let feas = and_not(feas, lt(st, mul(splat(-EPS), add(mul(u, u), splat(4.0)))));
        let ct = sub(mul(xi, u), mul(two, eta));
        (Pre { feas, lb, u, phi: g.phi }, and_not(feas, ge(lb, gate)), st, ct)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lsr_post(p: &Pre, t: V, bound: V) -> Sol {
        let m_eps = splat(-EPS);
        let ok = and_not(and_not(p.feas, ge(p.lb, bound)), lt(t, m_eps));
        let v = wrap_near(sub(t, p.phi));
        let ok = and_not(ok, lt(v, m_eps));
        (ok, len_of(t, p.u, v, splat(0.0)))
    }

    /// `L+ R-(π/2) S- L-` up to its `atan2`, as [`lsr_pre`].
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrsl_pre(g: &Goal, k: &Circles, gate: V) -> (Pre, V, V, V) {
        let (xi, eta) = g.same();
        let rho2 = k.same_norm2;
        let feas = and_not(all(), lt(rho2, splat(4.0 * (1.0 - FEAS))));
        let r = k.same_tangent;
        let u = sub(splat(2.0), r);
        let feas = and_not(feas, gt(u, splat(EPS)));
        let lb = add(sub(splat(FRAC_PI_2), u), abs(g.turn));
        let st = sub(mul(r, xi), mul(splat(2.0), eta));
        let feas = and_not(feas, lt(st, mul(splat(-EPS), rho2)));
        let x = sub(mul(splat(-2.0), xi), mul(r, eta));
        (Pre { feas, lb, u, phi: g.phi }, and_not(feas, ge(lb, gate)), st, x)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrsl_post(p: &Pre, t: V, bound: V) -> Sol {
        let ok = and_not(and_not(p.feas, ge(p.lb, bound)), lt(t, splat(-EPS)));
        let v = wrap_near(sub(sub(p.phi, splat(FRAC_PI_2)), t));
        let ok = and_not(ok, gt(v, splat(EPS)));
        (ok, len_of(t, p.u, v, splat(FRAC_PI_2)))
    }

    /// `L+ R-(π/2) S- L-(π/2) R+` up to its `atan2`, as [`lsr_pre`].
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrslr_pre(g: &Goal, k: &Circles, gate: V) -> (Pre, V, V, V) {
        let (xi, eta) = g.opposite();
        let d = k.opp_d;
        let feas = and_not(all(), lt(d, splat(-8.0 * FEAS)));
        let four = splat(4.0);
        let u = sub(four, k.opp_sqrt_d);
        let feas = and_not(feas, gt(u, splat(EPS)));
        let lb = add(sub(splat(PI), u), abs(g.phi));
        let ty = sub(mul(sub(four, u), xi), mul(splat(2.0), eta));
        let tx = add(mul(splat(-2.0), xi), mul(sub(u, four), eta));
        let feas = and_not(feas, lt(ty, mul(splat(-EPS), add(abs(tx), abs(ty)))));
        (Pre { feas, lb, u, phi: g.phi }, and_not(feas, ge(lb, gate)), ty, tx)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lrslr_post(p: &Pre, t: V, bound: V) -> Sol {
        let t = wrap_near(t);
        let m_eps = splat(-EPS);
        let ok = and_not(and_not(p.feas, ge(p.lb, bound)), lt(t, m_eps));
        let v = wrap_near(sub(t, p.phi));
        let ok = and_not(ok, lt(v, m_eps));
        (ok, len_of(t, p.u, v, splat(PI)))
    }

    /// `atan2(ys[i], xs[i])` in the lanes of `need[i]`, for four images at once: each round
    /// takes, lane by lane, the first image that still needs its angle, so a lane needed by
    /// only one image costs no call of its own. Other lanes hold angles of other images.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn atan2_packed(ys: [V; 4], xs: [V; 4], need: [V; 4]) -> [V; 4] {
        let zero = _mm256_setzero_pd();
        let mut rem = need;
        let mut out = [zero; 4];
        loop {
            let mut taken = zero;
            let (mut y, mut x) = (zero, zero);
            let mut pick = [zero; 4];
            for i in 0..4 {
                let p = and_not(rem[i], taken);
                pick[i] = p;
                taken = or(taken, p);
                y = sel(p, ys[i], y);
                x = sel(p, xs[i], x);
            }
            if !any(taken) {
                return out;
            }
            let t = atan2(y, x);
            for i in 0..4 {
                out[i] = sel(pick[i], t, out[i]);
                rem[i] = and_not(rem[i], pick[i]);
            }
        }
    }

    /// A formula split at its `atan2` ([`lsr_pre`] and [`lsr_post`], and the like) on the
    /// four images, the angles packed by [`atan2_packed`]. Which lanes need an angle is
    /// decided with the bound at the start of the family, which is never below the bound each
    /// image sees later; the post step then applies each image's own bound, in order.
    macro_rules! four_packed {
        ($best:ident, $images:expr, $k:expr, $pre:ident, $post:ident) => {{
            let [g0, g1, g2, g3] = $images;
            let [k0, k1] = $k;
            let gate = $best;
            let (p0, n0, y0, x0) = $pre(g0, k0, gate);
            let (p1, n1, y1, x1) = $pre(g1, k0, gate);
            let (p2, n2, y2, x2) = $pre(g2, k1, gate);
            let (p3, n3, y3, x3) = $pre(g3, k1, gate);
            let need = [n0, n1, n2, n3];
            if any(or(or(n0, n1), or(n2, n3))) {
                let ts = atan2_packed([y0, y1, y2, y3], [x0, x1, x2, x3], need);
                for ((p, t), n) in [p0, p1, p2, p3].iter().zip(ts).zip(need) {
                    if any(n) {
                        let bound = $best;
                        take(&mut $best, $post(p, t, bound));
                    }
                }
            }
        }};
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn all() -> V {
        _mm256_castsi256_pd(_mm256_set1_epi64x(-1))
    }

    /// The length-only sink: `best = len` where feasible and shorter.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn take(best: &mut V, (ok, len): Sol) {
        *best = sel(and(ok, lt(len, *best)), len, *best);
    }

    /// The solver's `four!` for the length-only sink: the formula on the four images, the
    /// first two with the first circles, the last two with the second.
    macro_rules! four {
        ($best:ident, $images:expr, $k:expr, |$g:ident, $c:ident, $gate:ident, $b:ident| $call:expr) => {{
            let [g0, g1, g2, g3] = $images;
            let [k0, k1] = $k;
            let $gate = $best;
            for ($g, $c) in [(g0, k0), (g1, k0), (g2, k1), (g3, k1)] {
                let $b = $best;
                take(&mut $best, $call);
            }
        }};
    }

    /// The images of four goals and their circles, shared by all the formulas.
    struct Search {
        g: [Goal; 4],
        b: [Goal; 4],
        kg: [Circles; 2],
        kb: [Circles; 2],
    }

    impl Search {
        #[inline]
        #[target_feature(enable = "avx2")]
        fn new(goal: Goal) -> Search {
            let neg_turn = wrap_near(sub(neg(goal.phi), splat(FRAC_PI_2)));
            let g = goal.images(neg_turn);
            let b = goal.backwards().images(neg_turn);
            let kg = [Circles::new(&g[0]), Circles::new(&g[2])];
            let kb = [kg[0].with_opposite(&kg[1]), kg[1].with_opposite(&kg[0])];
            Search { g, b, kg, kb }
        }

        /// The solver's `reeds_shepp` search for the length-only sink up to `C|C(π/2) S
        /// C(π/2)|C`: the shortest length of each lane so far, in units of ρ (infinite where
        /// no word was found yet).
        #[inline]
        #[target_feature(enable = "avx2")]
        fn head(&self) -> V {
            let Search { g, b, kg, kb } = self;
            let mut best = splat(f64::INFINITY);
            four!(best, g, kg, |g, k, gate, bound| lsl(g, k, gate, bound));
            four_packed!(best, g, kg, lsr_pre, lsr_post);
            four!(best, g, kg, |g, k, gate, bound| lrsr(g, k, gate, bound));
            four!(best, b, kb, |g, k, gate, bound| lrsr(g, k, gate, bound));
            four_packed!(best, g, kg, lrsl_pre, lrsl_post);
            four_packed!(best, b, kb, lrsl_pre, lrsl_post);
            four_packed!(best, g, kg, lrslr_pre, lrslr_post);
            best
        }

        /// The lanes where some formula of [`Search::tail`] can still take a candidate
        /// below `best`: those that pass the first tests of `C|C|C`, `C Cu|Cu C` or
        /// `C|Cu Cu|C` on some image. Elsewhere the tail changes nothing, so `best` is the
        /// answer. (These are the formulas' own first tests, with the bound they would see
        /// at the start of the tail or a larger one; the bound only falls as the tail goes.)
        #[inline]
        #[target_feature(enable = "avx2")]
        fn tail_needed(&self, best: V) -> V {
            let phi = abs(self.g[0].phi);
            let m = sub(best, phi);
            let mut need = _mm256_setzero_pd();
            for k in &self.kg {
                let u1 = k.same_norm;
                let lrl = and_not(
                    and_not(all(), gt(u1, splat(4.0 * (1.0 + FEAS)))),
                    ge(mul(splat(0.5), u1), best),
                );
                let d = k.opp_d;
                let up = and_not(all(), gt(d, splat(1e-9)));
                let um = and(le(splat(-16.0 * FEAS), d), le(d, splat(16.0 * (1.0 + FEAS))));
                let um = and_not(and_not(um, le(m, splat(0.0))), ge(mul(splat(0.5), d), mul(m, m)));
                need = or(need, or(lrl, or(up, um)));
            }
            need
        }

        /// The rest of the solver's search from `best`: `C|C|C` (and read backwards), then
        /// `C Cu|Cu C` and `C|Cu Cu|C`.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn tail(&self, mut best: V) -> V {
            let Search { g, b, kg, kb } = self;
            // C|C|C needs a `same` distance within 4 (the scalar search skips it as a whole
            // when both exceed 4 + 1e-9; the formula's own test rejects those lanes just as
            // well).
            let near = le(min(kg[0].same_norm, kg[1].same_norm), splat(4.0 + 1e-9));
            if any(near) {
                let one = splat(1.0);
                let u0 = mul(splat(-2.0), asin(min(mul(splat(0.25), kg[0].same_norm), one)));
                let u1 = mul(splat(-2.0), asin(min(mul(splat(0.25), kg[1].same_norm), one)));
                // kb[i] has the `same` distances of kg[i], so the same arcs.
                for (imgs, ks) in [(g, kg), (b, kb)] {
                    let [g0, g1, g2, g3] = imgs;
                    let [k0, k1] = ks;
                    let gate = best;
                    let pre = [
                        lrl_pre(g0, k0, u0, gate),
                        lrl_pre(g1, k0, u0, gate),
                        lrl_pre(g2, k1, u1, gate),
                        lrl_pre(g3, k1, u1, gate),
                    ];
                    let need = pre.map(|p| p.1);
                    if any(or(or(need[0], need[1]), or(need[2], need[3]))) {
                        let ts = atan2_packed(pre.map(|p| p.2), pre.map(|p| p.3), need);
                        for ((p, t), n) in pre.iter().zip(ts).zip(need) {
                            if any(n) {
                                let bound = best;
                                take(&mut best, lrl_post(&p.0, t, bound));
                            }
                        }
                    }
                }
            }
            four!(best, g, kg, |g, k, gate, bound| lrlr_up(g, k, gate, bound));
            four!(best, g, kg, |g, k, gate, bound| lrlr_um(g, k, gate, bound));
            best
        }
    }

    /// The four pairs' normalised goals, as the scalar `normalise`, and the lanes it would
    /// reject (non-finite or out-of-range poses), for the scalar query to report.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn normalise(p: &[(Pose, Pose); 4], rho: f64) -> (Goal, V) {
        let [q0, q1, q2, q3] = p;
        let col = |f: fn(&(Pose, Pose)) -> f64| from([f(q0), f(q1), f(q2), f(q3)]);
        let (ax, ay, at) = (col(|q| q.0.x), col(|q| q.0.y), col(|q| q.0.theta));
        let (bx, by, bt) = (col(|q| q.1.x), col(|q| q.1.y), col(|q| q.1.theta));
        // Non-finite fields: v · 0 is NaN exactly for them.
        let zero = splat(0.0);
        let z = [ax, ay, at, bx, by, bt].iter().fold(zero, |z, &v| add(z, mul(v, zero)));
        let mut reject = ne(z, zero);
        let dx = sub(bx, ax);
        let dy = sub(by, ay);
        let theta_a = normalize(at);
        let (s, c) = sin_cos(theta_a);
        let inv = splat(1.0 / rho);
        let x = mul(add(mul(c, dx), mul(s, dy)), inv);
        let y = mul(sub(mul(c, dy), mul(s, dx)), inv);
        let max_range = splat(MAX_RANGE);
        reject = or(reject, and_not(all(), and(le(abs(x), max_range), le(abs(y), max_range))));
        (Goal::new(x, y, sub(normalize(bt), theta_a)), reject)
    }

    /// [`normalize_angle`], lane by lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn normalize(a: V) -> V {
        let inside = and(gt(a, splat(-PI)), le(a, splat(PI)));
        let out = and_not(all(), inside);
        if any(out) { per_lane(a, out, normalize_angle) } else { a }
    }

    /// Pairs waiting for [`Search::tail`]: their indices and their lengths so far.
    struct Pending {
        index: [usize; 8],
        best: [f64; 8],
        len: usize,
    }

    /// The lengths of `pairs` into `out` four at a time, the lanes the kernel cannot finish
    /// through the scalar query; returns how many pairs it did (a multiple of four).
    ///
    /// Most pairs are done after [`Search::head`]. The few whose tail formulas can still win
    /// wait in a queue until four have gathered and then go through the tail together, so
    /// that its expensive steps run on full vectors; each pair still sees every formula in
    /// the scalar search's order, with its own running bound.
    #[target_feature(enable = "avx2")]
    pub(super) fn distances(
        rho: f64,
        pairs: &[(Pose, Pose)],
        out: &mut [f64],
        first: &mut Option<RsError>,
    ) -> usize {
        let mut done = 0;
        let mut pending = Pending { index: [0; 8], best: [0.0; 8], len: 0 };
        while let (Some(p), Some(o)) = (pairs.get(done..done + 4), out.get_mut(done..done + 4)) {
            let (Ok(p), Ok(o)) = (<&[(Pose, Pose); 4]>::try_from(p), <&mut [f64; 4]>::try_from(o))
            else {
                break;
            };
            let (goal, reject) = normalise(p, rho);
            let search = Search::new(goal);
            let best = search.head();
            let wait = _mm256_movemask_pd(and_not(search.tail_needed(best), reject));
            let redo = finish(best, reject, rho, o);
            if (redo | wait) != 0 {
                let best = lanes(best);
                for (i, ((a, b), d)) in p.iter().zip(o.iter_mut()).enumerate() {
                    if wait & (1 << i) != 0 {
                        // At most 3 wait after a flush, so there is always room for 4 more;
                        // were there not, the scalar query would still give the answer.
                        if let (Some(j), Some(l)) =
                            (pending.index.get_mut(pending.len), pending.best.get_mut(pending.len))
                        {
                            (*j, *l) = (done + i, best[i]);
                            pending.len += 1;
                        } else {
                            *d = scalar_or_nan(rho, a, b, done + i, first);
                        }
                    } else if redo & (1 << i) != 0 {
                        *d = scalar_or_nan(rho, a, b, done + i, first);
                    }
                }
                if pending.len >= 4 {
                    flush(rho, pairs, out, &mut pending, first);
                }
            }
            done += 4;
        }
        while pending.len > 0 {
            flush(rho, pairs, out, &mut pending, first);
        }
        done
    }

    /// `best · ρ` into `out`, as the scalar query returns it for a finite `best`; returns the
    /// lanes that the scalar query must redo (rejected, or without a finite length).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn finish(best: V, reject: V, rho: f64, out: &mut [f64; 4]) -> i32 {
        *out = lanes(mul(best, splat(rho)));
        let finite = lt(abs(best), splat(f64::INFINITY));
        _mm256_movemask_pd(or(reject, and_not(all(), finite)))
    }

    /// Runs the tail for the first (up to) four pending pairs and writes their lengths.
    #[target_feature(enable = "avx2")]
    fn flush(
        rho: f64,
        pairs: &[(Pose, Pose)],
        out: &mut [f64],
        pending: &mut Pending,
        first: &mut Option<RsError>,
    ) {
        let n = pending.len.min(4);
        // Short groups repeat their first pair; the copies are not written.
        let at = |k: usize| if k < n { k } else { 0 };
        let idx: [usize; 4] =
            std::array::from_fn(|k| pending.index.get(at(k)).copied().unwrap_or(0));
        let best: [f64; 4] =
            std::array::from_fn(|k| pending.best.get(at(k)).copied().unwrap_or(0.0));
        // The indices are those of pairs already seen, so always in range.
        let origin = Pose { x: 0.0, y: 0.0, theta: 0.0 };
        let p: [(Pose, Pose); 4] =
            std::array::from_fn(|k| pairs.get(idx[k]).copied().unwrap_or((origin, origin)));
        let (goal, reject) = normalise(&p, rho);
        let best = Search::new(goal).tail(from(best));
        let mut len = [0.0; 4];
        let redo = finish(best, reject, rho, &mut len);
        for (k, ((&i, (a, b)), l)) in idx.iter().zip(&p).zip(len).enumerate().take(n) {
            let v = if redo & (1 << k) != 0 { scalar_or_nan(rho, a, b, i, first) } else { l };
            if let Some(d) = out.get_mut(i) {
                *d = v;
            }
        }
        pending.index.copy_within(n.., 0);
        pending.best.copy_within(n.., 0);
        pending.len -= n;
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use crate::solver::sin_cos as sin_cos1;

        #[test]
        #[allow(unsafe_code)]
        fn lane_trig_is_bit_identical_to_the_scalar_one() {
            #[target_feature(enable = "avx2")]
            fn check() {
                let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
                let mut next = || {
                    state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                    (state >> 11) as f64 / (1u64 << 53) as f64
                };
                let special = [0.0, -0.0, PI, -PI, FRAC_PI_2, 4.0, -4.0, 4.5, 1e300, f64::NAN];
                for i in 0..40_000 {
                    let xs: [f64; 4] = std::array::from_fn(|j| match (i + j) % 7 {
                        0 => special[(i / 7 + j) % special.len()],
                        1 => (next() - 0.5) * 1e-6,
                        _ => (next() - 0.5) * 9.0,
                    });
                    let ys: [f64; 4] = std::array::from_fn(|_| (next() - 0.5) * 20.0);
                    let (s, c) = sin_cos(from(xs));
                    let a = atan2(from(ys), from(xs));
                    let w = wrap(mul(from(xs), splat(3.0)));
                    let (s, c, a, w) = (lanes(s), lanes(c), lanes(a), lanes(w));
                    for j in 0..4 {
                        if xs[j].abs() <= 4.0 {
                            let (s1, c1) = sin_cos1(xs[j]);
                            assert_eq!(s[j].to_bits(), s1.to_bits(), "sin {}", xs[j]);
                            assert_eq!(c[j].to_bits(), c1.to_bits(), "cos {}", xs[j]);
                        }
                        let a1 = crate::solver::atan2(ys[j], xs[j]);
                        assert_eq!(a[j].to_bits(), a1.to_bits(), "atan2 {} {}", ys[j], xs[j]);
                        let w1 = crate::solver::wrap(xs[j] * 3.0);
                        assert_eq!(w[j].to_bits(), w1.to_bits(), "wrap {}", xs[j] * 3.0);
                    }
                }
            }
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: `check` needs AVX2, which the CPU has.
                unsafe { check() }
            }
        }
    }
}
