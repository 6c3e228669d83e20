//! The 48 Reeds-Shepp words and the 6 Dubins words in normalised coordinates.
//!
//! Everything here works for a unit turning radius with the start at the origin facing +x:
//! the goal is `(x, y, phi)`. Each base formula (numbered as in Reeds and Shepp, 1990, §8)
//! solves one word; the other members of its family come from three symmetries of the
//! problem: time-flip `(x, y, φ) → (-x, y, -φ)` reverses every gear, reflection
//! `(x, y, φ) → (x, -y, -φ)` swaps left and right, and "backwards"
//! `(x, y) → (x cos φ + y sin φ, x sin φ - y cos φ)` reads the word from its end. Forty-four
//! evaluations cover all 48 words, because the sign of the free last arc of `C|C C` splits
//! two words in one evaluation.
//!
//! The formulas report their candidates to a [`Sink`]. A sink exposes an upper bound (the
//! best length found so far), and each formula skips its expensive trigonometry when a cheap
//! lower bound on its word's length already reaches that bound: the straight and fixed arcs
//! plus the heading change the free arcs must still make. A sink that keeps every candidate
//! returns an infinite bound and so sees every feasible word. A sink that wants only the
//! length says so, and the formulas then skip the arc angles they do not need for it (the
//! `L S L` and `L R(π/2) S R` families get their length without any `atan2`).
//!
//! The formulas depend on the goal only through the vectors between the start's and the
//! goal's turning circles, whose lengths the symmetries permute: [`Circles`] holds those
//! lengths and their square roots, computed once for a pair and shared by every evaluation.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

/// Tolerance, in units of ρ, of the sign tests on segment lengths.
///
/// Each base formula solves the kinematic equations exactly; its sign tests only choose the
/// gear pattern of the word. A solution with a slightly wrong sign is therefore still a
/// valid path that reaches the goal, and its length (the sum of the absolute values) is a
/// true upper bound on the optimum: accepting it can never make an answer too short. A zero
/// tolerance (or `10·DBL_EPSILON`) is what makes well-known implementations reject exact
/// straight moves whose arcs come out at `-3e-15`, and rounding in the input poses can push
/// the arcs of a very short straight move to `ε / length`, so the tolerance is generous.
pub(crate) const EPS: f64 = 1e-7;

/// Segments shorter than this (units of ρ) are set to exactly zero, so that rounding noise
/// does not show up as a tiny segment in the other gear. This moves the end of a path by at
/// most `CLEAN` ρ per segment and shortens it by as much.
pub(crate) const CLEAN: f64 = 1e-12;

/// Relative tolerance of the geometric feasibility tests (two circles touch, a distance
/// reaches 2 or 4). These must stay at rounding level: accepting circles that are `δ` apart
/// as touching leaves a gap that the true optimum closes with `O(√δ)` of extra length.
pub(crate) const FEAS: f64 = 1e-14;

/// The most segments a Reeds-Shepp word has.
pub(crate) const MAX_SEGMENTS: usize = 5;

/// Wraps an angle into `(-π, π]`; exact for the small multiples of π that occur here.
#[inline(always)]
pub(crate) fn wrap(a: f64) -> f64 {
    if a > PI {
        if a - TAU > PI { crate::normalize_angle(a) } else { a - TAU }
    } else if a <= -PI {
        if a + TAU <= -PI { crate::normalize_angle(a) } else { a + TAU }
    } else {
        a
    }
}

/// Wraps an angle into `[0, 2π)`, mapping values within [`CLEAN`] below `2π` to zero: a turn of
/// `2π - 1e-16` is a rounding error of no turn at all, not a full circle.
#[inline(always)]
fn wrap_pos(a: f64) -> f64 {
    let w = wrap(a);
    let p = if w < 0.0 { w + TAU } else { w };
    if p >= TAU - CLEAN { 0.0 } else { p }
}

/// `tan(π/8)`: the octant boundary of the argument reduction in [`atan2`].
pub(crate) const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// Coefficients of `P(w)` in `atan(r) ≈ r + r·w·P(w)`, `w = r²`, `|r| ≤ tan(π/8)`, highest
/// degree first: a Chebyshev fit of degree 10, absolute error below 3.2e-17 in `P` (so below
/// 1e-17 relative in `atan`).
pub(crate) const ATAN_P: [f64; 11] = [
    -0.019_176_887_119_062_26,
    0.039_231_658_295_587_19,
    -0.050_854_497_379_402_6,
    0.058_581_489_128_022_1,
    -0.066_645_114_473_819_48,
    0.076_921_831_908_260_87,
    -0.090_909_045_781_239_03,
    0.111_111_110_152_563_61,
    -0.142_857_142_846_665_42,
    0.199_999_999_999_955_2,
    -0.333_333_333_333_333_3,
];

/// `atan2(y, x)` within about 2 ulp of the correctly rounded value (the same conventions for
/// signed zeros), with one division and no table: the hot path of the word search calls it
/// a few times per pair, and the system `atan2` costs several times as much.
///
/// The argument is reduced to `|r| ≤ tan(π/8)` with `atan(a) = π/4 + atan((a - 1)/(a + 1))`
/// or `π/2 - atan(1/a)`, written as one quotient of `|y|` and `|x|`.
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let (num, den, base) = if ay <= TAN_PI_8 * ax {
        (ay, ax, 0.0)
    } else if ay * TAN_PI_8 >= ax {
        (-ax, ay, FRAC_PI_2)
    } else {
        (ay - ax, ay + ax, FRAC_PI_4)
    };
    // Only (0, 0) gives a zero denominator; its angle is 0 (or π for x = -0 below).
    let r = if den == 0.0 { 0.0 } else { num / den };
    let w = r * r;
    let mut p = ATAN_P[0];
    for c in &ATAN_P[1..] {
        p = p * w + c;
    }
    let a = base + (r + r * w * p);
    let a = if x.is_sign_negative() { PI - a } else { a };
    a.copysign(y)
}

/// `π/2` split in two for an exact argument reduction: `PIO2_HI + PIO2_LO` is `π/2` to
/// about 1e-33 (`PIO2_HI` is the f64 nearest `π/2`).
pub(crate) const PIO2_HI: f64 = FRAC_PI_2;
pub(crate) const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

/// `sin(r) / r` as a polynomial in `w = r²`, `|r| ≤ π/4`, highest degree first (Chebyshev
/// fit, error below 4e-18).
pub(crate) const SIN_P: [f64; 7] = [
    1.589_473_665_184_909_4e-10,
    -2.505_071_697_410_274_5e-8,
    2.755_731_337_640_013e-6,
    -1.984_126_982_865_03e-4,
    8.333_333_333_320_363e-3,
    -0.166_666_666_666_666_16,
    1.0,
];

/// `cos(r)` as a polynomial in `w = r²`, `|r| ≤ π/4`, highest degree first (Chebyshev fit,
/// error below 3e-17).
pub(crate) const COS_P: [f64; 8] = [
    -1.135_337_963_829_757_5e-11,
    2.087_558_238_066_395_2e-9,
    -2.755_731_309_779_008_6e-7,
    2.480_158_728_388_115_2e-5,
    -1.388_888_888_886_109_5e-3,
    4.166_666_666_666_645e-2,
    -0.5,
    1.0,
];

/// `(sin x, cos x)` within about 2 ulp of the system's for `|x| ≤ 4` (the system routine
/// beyond): one reduction by a multiple of π/2 and two short polynomials. The search calls
/// it twice per pair, for the start heading and the heading change.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > 4.0 {
        return x.sin_cos();
    }
    // Round to the nearest integer by adding and removing 1.5 · 2^52 (ties go to even, which
    // is as good here: either way |r| ≤ π/4); `f64::round` is a library call on baseline
    // x86-64.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let k = (x * (2.0 / PI) + ROUND) - ROUND;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let w = r * r;
    let mut ps = SIN_P[0];
    for c in &SIN_P[1..] {
        ps = ps * w + c;
    }
    let mut pc = COS_P[0];
    for c in &COS_P[1..] {
        pc = pc * w + c;
    }
    let (s, c) = (r * ps, pc);
    // k is in -3..=3 here, so the quadrant q = k mod 4 is exact. Quadrant q maps (s, c) to
    // (s, c), (c, -s), (-s, -c), (-c, s): swap for odd q, then flip signs by bit masks, with
    // no branch (a jump on q is mispredicted most of the time).
    let q = (k as i64 & 3) as u64;
    let swap = (q & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (sb & !swap) | (cb & swap);
    let cos = (cb & !swap) | (sb & swap);
    (f64::from_bits(sin ^ ((q >> 1) << 63)), f64::from_bits(cos ^ ((((q + 1) >> 1) & 1) << 63)))
}

/// `asin(z)` for `z ∈ [0, 1]` as `atan2(z, √((1 - z)(1 + z)))`, within a few ulp of the
/// system's: the search's own `atan2` and one square root cost less than the library call.
#[inline(always)]
fn asin(z: f64) -> f64 {
    atan2(z, ((1.0 - z) * (1.0 + z)).sqrt())
}

/// One candidate: the word's letters and its signed normalised segment lengths.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    /// Letters of the word, `L`, `S` or `R`, one per segment.
    pub word: &'static str,
    /// Signed segment lengths in units of ρ; only the first `word.len()` are used.
    pub lens: [f64; MAX_SEGMENTS],
    /// Length in units of ρ: the sum of the absolute segment lengths before near-zero ones
    /// were cleaned (so it equals what the length-only search computes for the same word).
    pub len: f64,
}

/// Receives the candidates of a search.
pub(crate) trait Sink {
    /// Whether the sink needs the segment lengths (else only the total length).
    const PARAMS: bool;
    /// Candidates this long or longer will be dropped: the formulas may skip them.
    fn bound(&self) -> f64;
    /// Takes one feasible candidate shorter than the bound; `lens` holds meaningful values
    /// only when [`Sink::PARAMS`] is true.
    fn take(&mut self, len: f64, word: &'static str, lens: [f64; MAX_SEGMENTS]);
}

/// Sets near-zero lengths to exactly `+0.0`.
#[inline(always)]
fn clean(mut lens: [f64; MAX_SEGMENTS]) -> [f64; MAX_SEGMENTS] {
    for l in &mut lens {
        if l.abs() <= CLEAN {
            *l = 0.0;
        }
    }
    lens
}

/// Relative width of a tie between two words' lengths, for [`Best`].
pub(crate) const TIE: f64 = 1e-12;

/// Gear changes between the non-zero lengths of a candidate.
#[inline(always)]
fn switches(lens: &[f64; MAX_SEGMENTS]) -> u32 {
    let mut last = 0.0f64;
    let mut n = 0;
    for &l in lens {
        if l != 0.0 {
            if last != 0.0 && (l < 0.0) != (last < 0.0) {
                n += 1;
            }
            last = l;
        }
    }
    n
}

/// Keeps the shortest candidate; among candidates within [`TIE`] of each other in length,
/// the one with the fewest gear changes (then the shortest, then the first found).
///
/// Near-degenerate goals (a straight move whose goal is off the line by a rounding error)
/// have an all-forward word and one with two tiny arcs in reverse of equal length to within
/// `1e-16`; the tie rule returns the forward one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Best {
    /// The chosen candidate so far, if any.
    pub best: Option<Candidate>,
    len: f64,
    switches: u32,
}

impl Best {
    pub(crate) fn new() -> Best {
        Best { best: None, len: f64::INFINITY, switches: u32::MAX }
    }

    #[inline(always)]
    fn tie(&self) -> f64 {
        TIE * (1.0 + self.len)
    }
}

impl Sink for Best {
    const PARAMS: bool = true;
    #[inline(always)]
    fn bound(&self) -> f64 {
        self.len + self.tie()
    }
    #[inline(always)]
    fn take(&mut self, len: f64, word: &'static str, lens: [f64; MAX_SEGMENTS]) {
        let lens = clean(lens);
        let sw = switches(&lens);
        let tie = self.tie();
        let better = if len < self.len - tie {
            true
        } else if len < self.len + tie {
            sw < self.switches || (sw == self.switches && len < self.len)
        } else {
            false
        };
        if better {
            self.len = len;
            self.switches = sw;
            self.best = Some(Candidate { word, lens, len });
        }
    }
}

/// Keeps only the shortest length, for the length-only query.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shortest(pub f64);

impl Sink for Shortest {
    const PARAMS: bool = false;
    #[inline(always)]
    fn bound(&self) -> f64 {
        self.0
    }
    #[inline(always)]
    fn take(&mut self, len: f64, _word: &'static str, _lens: [f64; MAX_SEGMENTS]) {
        if len < self.0 {
            self.0 = len;
        }
    }
}

/// Keeps every candidate.
#[derive(Debug, Clone, Default)]
pub(crate) struct All(pub Vec<Candidate>);

impl Sink for All {
    const PARAMS: bool = true;
    fn bound(&self) -> f64 {
        f64::INFINITY
    }
    fn take(&mut self, len: f64, word: &'static str, lens: [f64; MAX_SEGMENTS]) {
        self.0.push(Candidate { word, lens: clean(lens), len });
    }
}

/// The goal in the start's frame and units of ρ, with the sine and cosine of its heading.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Goal {
    pub x: f64,
    pub y: f64,
    pub phi: f64,
    pub s: f64,
    pub c: f64,
    /// `1 - cos φ`, computed without cancellation: the circle centres of a near-straight
    /// move then stay exact, so its arcs come out at rounding level instead of `ε / length`.
    pub omc: f64,
    /// `wrap(φ - π/2)`: the turn the free arcs of a `C C(π/2) S C` word must make.
    pub turn: f64,
}

impl Goal {
    pub(crate) fn new(x: f64, y: f64, phi: f64) -> Goal {
        let phi = wrap(phi);
        let (s, c) = sin_cos(phi);
        let omc = if c > 0.0 { s * s / (1.0 + c) } else { 1.0 - c };
        Goal { x, y, phi, s, c, omc, turn: wrap(phi - FRAC_PI_2) }
    }

    /// The four images under time-flip and reflection: `[g, flip, reflect, flip_reflect]`.
    #[inline(always)]
    fn images(self) -> [Goal; 4] {
        let neg = Goal { phi: -self.phi, s: -self.s, turn: wrap(-self.phi - FRAC_PI_2), ..self };
        [
            self,
            Goal { x: -self.x, ..neg },
            Goal { y: -self.y, ..neg },
            Goal { x: -self.x, y: -self.y, ..self },
        ]
    }

    /// The vector between the start's left circle and the goal's left circle.
    #[inline(always)]
    fn same(&self) -> (f64, f64) {
        (self.x - self.s, self.y - self.omc)
    }

    /// The vector `(xi, eta)` between the start's left circle and the goal's right circle.
    #[inline(always)]
    fn opposite(&self) -> (f64, f64) {
        (self.x + self.s, self.y + self.omc - 2.0)
    }

    /// [`Goal::opposite`] and `d = xi² + eta² - 4` computed as `xi² + (eta + 2)(eta - 2)`
    /// without cancellation: `d` is near zero exactly when the circles touch, the case of
    /// short straight moves.
    #[inline(always)]
    fn opposite_d(&self) -> (f64, f64, f64) {
        let xi = self.x + self.s;
        let eta_p2 = self.y + self.omc;
        (xi, eta_p2 - 2.0, xi * xi + eta_p2 * (eta_p2 - 4.0))
    }

    /// The problem read backwards (the word reversed).
    #[inline(always)]
    fn backwards(self) -> Goal {
        Goal { x: self.x * self.c + self.y * self.s, y: self.x * self.s - self.y * self.c, ..self }
    }
}

/// The distances between the circles of an image of the goal and the derived square roots
/// that the base formulas share, computed once for each pair of images that has them.
///
/// Time-flip maps every circle-to-circle vector of a goal to its mirror image, so a goal and
/// its time-flip have the same distances (to the bit: the vectors differ only in the sign of
/// one coordinate); the reflection swaps left and right. So two of these serve the four
/// images of a goal, and the formulas that share a circle pair share its square roots.
#[derive(Debug, Clone, Copy)]
struct Circles {
    /// `|same|²`: squared distance between the start's left circle and the goal's left one.
    same_norm2: f64,
    /// `|same|`.
    same_norm: f64,
    /// `√(|same|² - 4)` (zero where negative): the tangent length of `C|C(π/2) S C`.
    same_tangent: f64,
    /// `|opposite|² - 4`, without cancellation (see [`Goal::opposite_d`]).
    opp_d: f64,
    /// `√max(d, 0)`: the straight of `L S R` (and the tangent of `C|C S C|C`).
    opp_sqrt_d: f64,
    /// `√(4 + d)` (NaN where `d < -4`): the centre distance for `C|C(π/2) S C`.
    opp_rho: f64,
    /// `-2 asin(|same| / 4)`, the middle arc of `C|C|C`, once computed (else NaN).
    lrl: f64,
}

impl Circles {
    #[inline(always)]
    fn new(g: &Goal) -> Circles {
        let (xi, eta) = g.same();
        let same_norm2 = xi * xi + eta * eta;
        let (_, _, opp_d) = g.opposite_d();
        Circles {
            same_norm2,
            same_norm: same_norm2.sqrt(),
            same_tangent: (same_norm2 - 4.0).max(0.0).sqrt(),
            opp_d,
            opp_sqrt_d: opp_d.max(0.0).sqrt(),
            opp_rho: (4.0 + opp_d).sqrt(),
            lrl: f64::NAN,
        }
    }

    /// These `same` quantities with the `opposite` ones of `other`.
    #[inline(always)]
    fn with_opposite(&self, other: &Circles) -> Circles {
        Circles {
            opp_d: other.opp_d,
            opp_sqrt_d: other.opp_sqrt_d,
            opp_rho: other.opp_rho,
            ..*self
        }
    }

    /// The middle arc of `C|C|C` (for `|same| ≤ 4`), computed on first use.
    #[inline(always)]
    fn lrl_u(&mut self) -> f64 {
        if self.lrl.is_nan() {
            self.lrl = -2.0 * asin((0.25 * self.same_norm).min(1.0));
        }
        self.lrl
    }
}

/// A solution of a base formula: its length and free parameters (the parameters only when
/// they were asked for).
#[derive(Debug, Clone, Copy)]
struct Sol {
    len: f64,
    t: f64,
    u: f64,
    v: f64,
}

impl Sol {
    /// A solution from its parameters; `fixed` is the length of the word's fixed arcs.
    #[inline(always)]
    fn of(t: f64, u: f64, v: f64, fixed: f64) -> Sol {
        Sol { len: t.abs() + u.abs() + v.abs() + fixed, t, u, v }
    }
}

// ---------------------------------------------------------------------------------------
// Base formulas. Each returns the word's free parameters, or `None` when the word is
// infeasible or cannot beat `bound`. With `params` false only `len` is meaningful.
//
// The lower bounds: the free arcs of a word must together turn the car through the heading
// change the fixed arcs leave, modulo 2π, so their lengths sum to at least |wrap(that)|.
// ---------------------------------------------------------------------------------------

/// Formula 8.1, `L+ S+ L+`.
#[inline(always)]
fn lsl(g: Goal, k: &mut Circles, bound: f64, params: bool) -> Option<Sol> {
    let (xi, eta) = g.same();
    let u = k.same_norm;
    // t, v ∈ [-EPS, π] and t + v ≡ φ, so t + v is φ (φ ≥ -2 EPS) or φ + 2π (φ < -2 EPS).
    // In the clear case below the length is exactly this sum.
    let arcs = if g.phi < -2.0 * EPS { g.phi + TAU } else { g.phi.abs() };
    if u + arcs >= bound {
        return None;
    }
    // t is the direction of (xi, eta); sin v = sin(φ - t) = cross / u. Both arcs must lie in
    // [0, π]. Clear cases are decided by signs alone, without atan2.
    let margin = EPS * u;
    let cross = xi * g.s - eta * g.c;
    if eta < -margin || cross < -margin {
        return None;
    }
    if eta > margin && cross > margin {
        // t, v ∈ (0, π) and t + v ≡ φ, so t + v is φ or φ + 2π.
        let len = u + if g.phi > 0.0 { g.phi } else { g.phi + TAU };
        if len >= bound {
            return None;
        }
        if !params {
            return Some(Sol { len, t: 0.0, u, v: 0.0 });
        }
        let t = atan2(eta, xi);
        return Some(Sol { len, t, u, v: wrap(g.phi - t) });
    }
    let t = atan2(eta, xi);
    if t < -EPS {
        return None;
    }
    let v = wrap(g.phi - t);
    if v < -EPS {
        return None;
    }
    Some(Sol::of(t, u, v, 0.0))
}

/// Formula 8.2, `L+ S+ R+`.
#[inline(always)]
fn lsr(g: Goal, k: &mut Circles, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.opposite();
    let d = k.opp_d;
    if d < -FEAS * (8.0 + d) {
        return None;
    }
    let u = k.opp_sqrt_d;
    if u + g.phi.abs() >= bound {
        return None;
    }
    // t = atan2(eta, xi) + atan2(2, u): rotate (xi, eta) by the second angle, then one atan2.
    let st = eta * u + 2.0 * xi;
    if st < -EPS * (u * u + 4.0) {
        // sin t < -EPS (st is sin t times u1² = u² + 4): t < -EPS or t near -π.
        return None;
    }
    let ct = xi * u - 2.0 * eta;
    let t = atan2(st, ct);
    if t < -EPS {
        return None;
    }
    let v = wrap(t - g.phi);
    if v < -EPS {
        return None;
    }
    Some(Sol::of(t, u, v, 0.0))
}

/// Formula 8.3/8.4, `L+ R- L`: `u ≤ 0`, `v` of either sign.
#[inline(always)]
fn lrl(g: Goal, k: &mut Circles, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.same();
    let u1 = k.same_norm;
    // |u| = 2 asin(u1 / 4) ≥ u1 / 2.
    if u1 > 4.0 * (1.0 + FEAS) || 0.5 * u1 >= bound {
        return None;
    }
    let u = k.lrl_u();
    // The heading changes by t - u + v ≡ φ.
    if wrap(g.phi + u).abs() - u >= bound {
        return None;
    }
    let t = wrap(atan2(eta, xi) + 0.5 * u + PI);
    if t < -EPS {
        return None;
    }
    let v = wrap(g.phi - t + u);
    Some(Sol::of(t, u, v, 0.0))
}

/// The shared step of formulas 8.7 and 8.8: the outer arcs `(τ, ω)` of a `C C C C` word
/// whose inner arcs are `u` and `v`.
#[inline(always)]
fn tau_omega(u: f64, v: f64, xi: f64, eta: f64, phi: f64) -> (f64, f64) {
    let delta = wrap(u - v);
    let (su, cu) = sin_cos(u);
    let (sd, cd) = sin_cos(delta);
    let a = su - sd;
    let b = cu - cd - 1.0;
    let t1 = atan2(eta * a - xi * b, xi * a + eta * b);
    let t2 = 2.0 * (cd - v.cos() - cu) + 3.0;
    let tau = if t2 < 0.0 { wrap(t1 + PI) } else { wrap(t1) };
    let omega = wrap(tau - u + v - phi);
    (tau, omega)
}

/// Formula 8.7, `L+ R+ L- R-` (the middle arcs equal).
#[inline(always)]
fn lrlr_up(g: Goal, k: &mut Circles, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.opposite();
    // u = acos((2 + r) / 4) with r = √(ξ² + η²) the distance between the circle centres,
    // written as 2 asin(√((1 - cos u) / 2)) with 1 - cos u = (2 - r) / 4 = -d / (4 (2 + r)) so
    // that it stays exact for the small u of nearly touching circles (r ≈ 2, d ≈ 0). At the
    // other end, nearly coincident circles (r ≈ 0, u ≈ π/3), r must come from ξ and η
    // directly: as √(4 + d) the rounding of d ≈ -4 (1e-15) would become a centre distance of
    // 3e-8, and the word would come out O(√ε) short and miss the goal.
    let d = k.opp_d;
    // Circles more than 2 apart cannot be joined this way: for d > 1e-9 (far above rounding)
    // 1 - cos u below is < -(r - 2) / 4 < -FEAS. Only nearer ones take the square root.
    if d > 1e-9 {
        return None;
    }
    let r = (xi * xi + eta * eta).sqrt();
    let one_minus_cos = -d / (4.0 * (2.0 + r));
    // u = 2 asin(√((1 - cos u) / 2)) ≥ √(2 (1 - cos u)), and the word is at least 2u long.
    if one_minus_cos < -FEAS || 8.0 * one_minus_cos >= bound * bound {
        return None;
    }
    let u = 2.0 * asin((0.5 * one_minus_cos.max(0.0)).sqrt().min(1.0));
    // The heading changes by t - 2u - v ≡ φ.
    if 2.0 * u + wrap(g.phi + 2.0 * u).abs() >= bound {
        return None;
    }
    let (t, v) = tau_omega(u, -u, xi, eta, g.phi);
    if t < -EPS || v > EPS {
        return None;
    }
    Some(Sol::of(t, u, v, u))
}

/// Formula 8.8, `L+ R- L- R+` (the middle arcs equal), `u ≤ 0`.
#[inline(always)]
fn lrlr_um(g: Goal, k: &mut Circles, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.opposite();
    let d = k.opp_d;
    // cos u = (20 - xi² - eta²) / 16 = 1 - d / 16 must lie in [0, 1]; u = -2 asin(√(d / 32))
    // stays exact for small d.
    if !(-16.0 * FEAS..=16.0 * (1.0 + FEAS)).contains(&d) {
        return None;
    }
    // |u| = 2 asin(√(d / 32)) ≥ √(d / 8), and the word is at least 2|u| + |φ| long.
    let m = bound - g.phi.abs();
    if m <= 0.0 || 0.5 * d >= m * m {
        return None;
    }
    let u = -2.0 * asin((d.clamp(0.0, 16.0) / 32.0).sqrt());
    // The heading changes by t - v ≡ φ.
    if u < -FRAC_PI_2 - EPS || -2.0 * u + g.phi.abs() >= bound {
        return None;
    }
    let (t, v) = tau_omega(u, u, xi, eta, g.phi);
    if t < -EPS || v < -EPS {
        return None;
    }
    Some(Sol::of(t, u, v, -u))
}

/// Formula 8.9, `L+ R-(π/2) S- L-`.
#[inline(always)]
fn lrsl(g: Goal, k: &mut Circles, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.same();
    let rho2 = k.same_norm2;
    if rho2 < 4.0 * (1.0 - FEAS) {
        return None;
    }
    let r = k.same_tangent;
    let u = 2.0 - r;
    // The heading changes by t + π/2 + v ≡ φ.
    if u > EPS || FRAC_PI_2 - u + g.turn.abs() >= bound {
        return None;
    }
    // t = atan2(eta, xi) + atan2(r, -2): rotate (xi, eta) by the second angle, then one atan2.
    let st = r * xi - 2.0 * eta;
    if st < -EPS * rho2 {
        // sin t < -EPS (st is sin t times rho²): t < -EPS or t near -π.
        return None;
    }
    let t = atan2(st, -2.0 * xi - r * eta);
    if t < -EPS {
        return None;
    }
    let v = wrap(g.phi - FRAC_PI_2 - t);
    if v > EPS {
        return None;
    }
    Some(Sol::of(t, u, v, FRAC_PI_2))
}

/// Formula 8.10, `L+ R-(π/2) S- R-`.
#[inline(always)]
fn lrsr(g: Goal, k: &mut Circles, bound: f64, params: bool) -> Option<Sol> {
    let (xi, eta) = g.opposite();
    let d = k.opp_d;
    if d < -8.0 * FEAS {
        return None;
    }
    let rho = k.opp_rho;
    // u = 2 - rho without cancellation.
    let u = -d / (2.0 + rho);
    // The heading changes by t + π/2 - v ≡ φ: with t ∈ [-EPS, π] and v ∈ [-π, EPS], t - v is
    // `turn` (turn ≥ -2 EPS) or turn + 2π (turn < -2 EPS).
    let turn = g.turn;
    let arcs = if turn < -2.0 * EPS { turn + TAU } else { turn.abs() };
    if u > EPS || FRAC_PI_2 - u + arcs >= bound {
        return None;
    }
    // t is the direction of (-eta, xi), so t ∈ [0, π] ⟺ xi ≥ 0; and sin v = cos(t - φ).
    // Clear cases are decided by signs alone: then t - v ∈ (0, 2π) is φ - π/2 mod 2π.
    let margin = EPS * rho;
    let sin_v = xi * g.s - eta * g.c;
    if xi < -margin || sin_v > margin {
        return None;
    }
    if xi > margin && sin_v < -margin {
        let len = FRAC_PI_2 - u + if turn > 0.0 { turn } else { turn + TAU };
        if len >= bound {
            return None;
        }
        if !params {
            return Some(Sol { len, t: 0.0, u, v: 0.0 });
        }
        let t = atan2(xi, -eta);
        return Some(Sol { len, t, u, v: wrap(t + FRAC_PI_2 - g.phi) });
    }
    let t = atan2(xi, -eta);
    if t < -EPS {
        return None;
    }
    let v = wrap(t + FRAC_PI_2 - g.phi);
    if v > EPS {
        return None;
    }
    Some(Sol::of(t, u, v, FRAC_PI_2))
}

/// Formula 8.11, `L+ R-(π/2) S- L-(π/2) R+`.
#[inline(always)]
fn lrslr(g: Goal, k: &mut Circles, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.opposite();
    let d = k.opp_d;
    if d < -8.0 * FEAS {
        return None;
    }
    let u = 4.0 - k.opp_sqrt_d;
    // The heading changes by t - v ≡ φ.
    if u > EPS || PI - u + g.phi.abs() >= bound {
        return None;
    }
    let (ty, tx) = ((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta);
    // sin t < -EPS (t < -EPS, or near -π) is clear from the sign of ty, without atan2.
    if ty < -EPS * (tx.abs() + ty.abs()) {
        return None;
    }
    let t = wrap(atan2(ty, tx));
    if t < -EPS {
        return None;
    }
    let v = wrap(t - g.phi);
    if v < -EPS {
        return None;
    }
    Some(Sol::of(t, u, v, PI))
}

// ---------------------------------------------------------------------------------------
// Families: each base formula under the symmetries.
// ---------------------------------------------------------------------------------------

fn neg<const N: usize>(a: [f64; N]) -> [f64; N] {
    a.map(|v| -v)
}

/// Offers one solution, mapped to the word's signed segment lengths.
#[inline(always)]
fn take<S: Sink>(
    sink: &mut S,
    sol: Option<Sol>,
    word: &'static str,
    negate: bool,
    map: &impl Fn(f64, f64, f64) -> [f64; MAX_SEGMENTS],
) {
    if let Some(sol) = sol
        && sol.len < sink.bound()
    {
        let lens = if S::PARAMS {
            let l = map(sol.t, sol.u, sol.v);
            if negate { neg(l) } else { l }
        } else {
            [0.0; MAX_SEGMENTS]
        };
        sink.take(sol.len, word, lens);
    }
}

/// Whether a sink wants segment lengths (the type's constant, read through a value).
#[inline(always)]
fn params_of<S: Sink>(_: &S) -> bool {
    S::PARAMS
}

/// Evaluates a base formula on the four images of a goal under time-flip and reflection and
/// offers each solution, mapped back to signed lengths of the word. A macro rather than a
/// function taking the formula, so that every formula is inlined into the search.
macro_rules! four {
    ($sink:expr, $images:expr, $circles:expr, [$w0:expr, $w1:expr], $formula:ident,
     |$t:ident, $u:ident, $v:ident| $map:expr) => {{
        let sink = &mut *$sink;
        let [g, flip, reflect, flip_reflect]: [Goal; 4] = $images;
        let [k, kr]: &mut [Circles; 2] = $circles;
        let map = |$t: f64, $u: f64, $v: f64| -> [f64; MAX_SEGMENTS] { $map };
        let p = params_of(sink);
        take(sink, $formula(g, k, sink.bound(), p), $w0, false, &map);
        take(sink, $formula(flip, k, sink.bound(), p), $w0, true, &map);
        take(sink, $formula(reflect, kr, sink.bound(), p), $w1, false, &map);
        take(sink, $formula(flip_reflect, kr, sink.bound(), p), $w1, true, &map);
    }};
}

/// Searches all 48 Reeds-Shepp words for the normalised goal `g`.
#[inline(always)]
pub(crate) fn reeds_shepp<S: Sink>(goal: Goal, sink: &mut S) {
    let g = goal.images();
    let b = goal.backwards().images();
    // The images come in time-flip pairs with equal circle distances (see `Circles`).
    let kg = &mut [Circles::new(&g[0]), Circles::new(&g[2])];
    // Reading backwards maps the circles of the goal onto those of the backwards goal: its
    // `same` distances are the goal's, its `opposite` ones the goal's swapped (equal
    // mathematically, and to rounding in the formulas' own coordinates; the tolerances of the
    // sign tests are far wider). So the backwards images need no square roots of their own.
    let kb = &mut [kg[0].with_opposite(&kg[1]), kg[1].with_opposite(&kg[0])];
    // C S C first: for most pairs it holds the answer, and its bound prunes the rest.
    four!(sink, g, kg, ["LSL", "RSR"], lsl, |t, u, v| [t, u, v, 0.0, 0.0]);
    four!(sink, g, kg, ["LSR", "RSL"], lsr, |t, u, v| [t, u, v, 0.0, 0.0]);
    // C|C(π/2) S C and (read backwards) C S C(π/2)|C.
    let h = FRAC_PI_2;
    four!(sink, g, kg, ["LRSR", "RLSL"], lrsr, |t, u, v| [t, -h, u, v, 0.0]);
    four!(sink, b, kb, ["RSRL", "LSLR"], lrsr, |t, u, v| [v, u, -h, t, 0.0]);
    four!(sink, g, kg, ["LRSL", "RLSR"], lrsl, |t, u, v| [t, -h, u, v, 0.0]);
    four!(sink, b, kb, ["LSRL", "RSLR"], lrsl, |t, u, v| [v, u, -h, t, 0.0]);
    // C|C(π/2) S C(π/2)|C.
    four!(sink, g, kg, ["LRSLR", "RLSRL"], lrslr, |t, u, v| [t, -h, u, -h, v]);
    // C|C|C, C|C C and (read backwards) C C|C: the circles of a `same` pair must be at most 4
    // apart, and all eight evaluations read their `same` distance from `kg` (directly or
    // through `kb`), so when both exceed 4 (with a margin over the formula's own test) none
    // of them is feasible.
    if kg[0].same_norm.min(kg[1].same_norm) <= 4.0 + 1e-9 {
        four!(sink, g, kg, ["LRL", "RLR"], lrl, |t, u, v| [t, u, v, 0.0, 0.0]);
        four!(sink, b, kb, ["LRL", "RLR"], lrl, |t, u, v| [v, u, t, 0.0, 0.0]);
    }
    // C Cu|Cu C and C|Cu Cu|C.
    four!(sink, g, kg, ["LRLR", "RLRL"], lrlr_up, |t, u, v| [t, u, -u, v, 0.0]);
    four!(sink, g, kg, ["LRLR", "RLRL"], lrlr_um, |t, u, v| [t, u, u, v, 0.0]);
}

// ---------------------------------------------------------------------------------------
// Dubins: forward-only words from the same circle geometry, arcs in [0, 2π).
// ---------------------------------------------------------------------------------------

/// Forward `L S L`.
#[inline(always)]
fn dubins_lsl(g: Goal, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.same();
    let u = (xi * xi + eta * eta).sqrt();
    if u >= bound {
        return None;
    }
    // A centre-to-centre vector that points behind the start by a rounding error (or is
    // empty) means "straight ahead": a forward-only path cannot take the tiny reverse arc
    // and would otherwise add a whole loop. Measured laterally (`eta`), not as an angle,
    // because the angle of a short vector amplifies rounding by `1 / u`; clamping moves
    // the end by at most `CLEAN` ρ.
    let t = if u <= CLEAN || (xi > 0.0 && (-CLEAN..0.0).contains(&eta)) {
        0.0
    } else {
        wrap_pos(atan2(eta, xi))
    };
    let v = wrap_pos(g.phi - t);
    Some(Sol::of(t, u, v, 0.0))
}

/// Forward `L S R`.
#[inline(always)]
fn dubins_lsr(g: Goal, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta, d) = g.opposite_d();
    if d < -FEAS * (8.0 + d) {
        return None;
    }
    let u = d.max(0.0).sqrt();
    if u >= bound {
        return None;
    }
    let t = wrap_pos(atan2(eta * u + 2.0 * xi, xi * u - 2.0 * eta));
    let v = wrap_pos(t - g.phi);
    Some(Sol::of(t, u, v, 0.0))
}

/// Forward `L R L` with the middle arc longer than π (Dubins showed that a shorter middle arc
/// is never optimal).
#[inline(always)]
fn dubins_lrl(g: Goal, bound: f64, _params: bool) -> Option<Sol> {
    let (xi, eta) = g.same();
    let u1 = (xi * xi + eta * eta).sqrt();
    if u1 > 4.0 * (1.0 + FEAS) {
        return None;
    }
    // The middle circle touches both end circles; its arc is the long way round.
    let u = TAU - 2.0 * (0.25 * u1).min(1.0).asin();
    if u >= bound {
        return None;
    }
    let t = wrap_pos(atan2(eta, xi) + PI - 0.5 * (TAU - u));
    let v = wrap_pos(g.phi - t + u);
    Some(Sol::of(t, u, v, 0.0))
}

/// Searches the Dubins words for the normalised goal `g`.
#[inline(always)]
pub(crate) fn dubins<S: Sink>(g: Goal, sink: &mut S) {
    let r = g.images()[2];
    let three = |t, u, v| [t, u, v, 0.0, 0.0];
    let p = S::PARAMS;
    take(sink, dubins_lsl(g, sink.bound(), p), "LSL", false, &three);
    take(sink, dubins_lsl(r, sink.bound(), p), "RSR", false, &three);
    take(sink, dubins_lsr(g, sink.bound(), p), "LSR", false, &three);
    take(sink, dubins_lsr(r, sink.bound(), p), "RSL", false, &three);
    take(sink, dubins_lrl(g, sink.bound(), p), "LRL", false, &three);
    take(sink, dubins_lrl(r, sink.bound(), p), "RLR", false, &three);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_stays_in_half_open_interval() {
        for a in [0.0, PI, -PI, 3.0 * PI, -3.0 * PI, 7.5, -7.5, 1e3] {
            let w = wrap(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
        }
    }

    #[test]
    fn atan2_matches_the_system_one_within_a_few_ulp() {
        // A deterministic spread of magnitudes and signs (a small linear congruential walk).
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for _ in 0..200_000 {
            let y = (next() - 0.5) * 10f64.powf(next() * 24.0 - 20.0);
            let x = (next() - 0.5) * 10f64.powf(next() * 24.0 - 20.0);
            let (mine, sys) = (atan2(y, x), y.atan2(x));
            let ulp = f64::EPSILON * sys.abs().max(f64::MIN_POSITIVE);
            worst = worst.max((mine - sys).abs() / ulp);
        }
        assert!(worst <= 4.0, "worst error {worst} ulp");
        for (y, x) in [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (1.0, 0.0), (-1.0, -0.0)]
        {
            assert_eq!(atan2(y, x).to_bits(), y.atan2(x).to_bits(), "atan2({y}, {x})");
        }
        for (y, x) in [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (1e-300, 1.0), (1.0, 1e-300)] {
            assert!((atan2(y, x) - y.atan2(x)).abs() <= 4.0 * f64::EPSILON, "atan2({y}, {x})");
        }
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
    }

    #[test]
    fn sin_cos_matches_the_system_one_within_a_few_ulp() {
        let mut worst = 0.0f64;
        let n = 100_000;
        for i in 0..=n {
            // A dense sweep of [-4, 4] plus the awkward points.
            let x = -4.0 + 8.0 * f64::from(i) / f64::from(n);
            for x in [x, PI, -PI, FRAC_PI_2, -FRAC_PI_2, 1e-300, -0.0, 0.0] {
                let (s, c) = sin_cos(x);
                let (s0, c0) = x.sin_cos();
                let tol = |v: f64| f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
                worst = worst.max((s - s0).abs() / tol(s0)).max((c - c0).abs() / tol(c0));
            }
        }
        assert!(worst <= 4.0, "worst error {worst} ulp");
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert_eq!(sin_cos(1e300), 1e300f64.sin_cos());
    }

    #[test]
    fn wrap_pos_treats_near_full_turn_as_zero() {
        assert_eq!(wrap_pos(-1e-16), 0.0);
        assert!((wrap_pos(-1.0) - (TAU - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn identical_poses_have_zero_length() {
        let mut s = Shortest(f64::INFINITY);
        reeds_shepp(Goal::new(0.0, 0.0, 0.0), &mut s);
        assert_eq!(s.0, 0.0);
    }
}
