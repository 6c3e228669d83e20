//! `ReedsShepp` and `Dubins`: the public queries over the word search in `solver`.

use crate::solver::{self, All, Best, Goal, Shortest, Sink};
use crate::{Pose, RsError, RsPath, normalize_angle};

/// Largest supported distance between the poses, in units of ρ. Beyond it the squares in the
/// formulas would lose all meaning (and eventually overflow).
pub const MAX_RANGE: f64 = 1e100;

/// Checks a turning radius: finite, positive, with a finite reciprocal (below about
/// 5.6e-309 the goal's coordinates in units of ρ would be infinite or NaN) and small enough
/// that a path of a few turns still has a finite length in metres (up to about 2.8e306).
fn check_rho(rho: f64) -> Result<f64, RsError> {
    if rho.is_finite() && rho > 0.0 && (1.0 / rho).is_finite() && (rho * 64.0).is_finite() {
        Ok(rho)
    } else {
        Err(RsError::InvalidRadius { rho })
    }
}

/// The goal `b` in the frame of the start `a`, in units of `rho`.
#[inline]
fn normalise(a: &Pose, b: &Pose, rho: f64) -> Result<Goal, RsError> {
    // v · 0 is ±0 exactly when v is finite (NaN otherwise): one test for the six fields on
    // the hot path, the field-by-field check (with its error) only when it fails.
    let zero = [a.x, a.y, a.theta, b.x, b.y, b.theta].iter().fold(0.0, |z, v| z + v * 0.0);
    if zero != 0.0 {
        a.check_finite()?;
        b.check_finite()?;
    }
    let dx = b.x - a.x;
    let dy = b.y - a.y;
    let theta_a = normalize_angle(a.theta);
    let (s, c) = solver::sin_cos(theta_a);
    let inv = 1.0 / rho;
    let x = (c * dx + s * dy) * inv;
    let y = (c * dy - s * dx) * inv;
    if !(x.abs() <= MAX_RANGE && y.abs() <= MAX_RANGE) {
        return Err(RsError::OutOfRange { distance: dx.hypot(dy) * inv, max: MAX_RANGE });
    }
    // Each heading is wrapped first, so that huge (finite) headings cannot overflow.
    Ok(Goal::new(x, y, normalize_angle(b.theta) - theta_a))
}

/// Optimal Reeds-Shepp curves (forward and reverse) for one turning radius.
///
/// ```
/// use rs_curves::{Pose, ReedsShepp};
/// let rs = ReedsShepp::new(1.0)?;
/// let (a, b) = (Pose::new(0.0, 0.0, 0.0), Pose::new(-2.0, 0.0, 0.0));
/// assert!((rs.distance(&a, &b)? - 2.0).abs() < 1e-12); // straight back
/// assert_eq!(rs.shortest_path(&a, &b)?.gear_switches(), 0);
/// # Ok::<(), rs_curves::RsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReedsShepp {
    rho: f64,
}

impl ReedsShepp {
    /// A solver for turning radius `rho` (finite, > 0).
    pub fn new(rho: f64) -> Result<ReedsShepp, RsError> {
        Ok(ReedsShepp { rho: check_rho(rho)? })
    }

    /// The turning radius.
    #[must_use]
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Length of the shortest path from `a` to `b`, in metres. Builds no paths.
    pub fn distance(&self, a: &Pose, b: &Pose) -> Result<f64, RsError> {
        distance::<RsWords>(a, b, self.rho)
    }

    /// [`ReedsShepp::distance`] of every pair, into `out` (which must be as long as
    /// `pairs`): each length is bit-identical to `distance` of its pair. Where the CPU has
    /// AVX2 (detected at run time) four pairs are solved at once in the lanes of its vectors;
    /// elsewhere the pairs go through `distance` one by one.
    ///
    /// Every pair is computed even when some fail: a failed pair's slot gets NaN (a
    /// successful length is never NaN), and the first failure is returned as
    /// [`RsError::Pair`] with its index. Slices of different lengths are
    /// [`RsError::LengthMismatch`], and then nothing is written.
    ///
    /// ```
    /// use rs_curves::{Pose, ReedsShepp, RsError};
    /// let rs = ReedsShepp::new(1.0)?;
    /// let o = Pose::new(0.0, 0.0, 0.0);
    /// let pairs = [(o, Pose::new(-2.0, 0.0, 0.0)), (o, Pose::new(3.0, 1.0, 1.0))];
    /// let mut out = [0.0; 2];
    /// rs.distances(&pairs, &mut out)?;
    /// for ((a, b), d) in pairs.iter().zip(out) {
    ///     assert_eq!(d.to_bits(), rs.distance(a, b)?.to_bits());
    /// }
    /// assert!(matches!(rs.distances(&pairs, &mut [0.0; 3]), Err(RsError::LengthMismatch { .. })));
    /// # Ok::<(), rs_curves::RsError>(())
    /// ```
    pub fn distances(&self, pairs: &[(Pose, Pose)], out: &mut [f64]) -> Result<(), RsError> {
        crate::batch::distances(self.rho, pairs, out)
    }

    /// [`ReedsShepp::distances`] from each pose of `from` to the one pose `to` (many
    /// configurations against one goal), without building the pairs: lengths bit-identical
    /// to `distance(&from[i], to)`, the same errors.
    ///
    /// ```
    /// use rs_curves::{Pose, ReedsShepp};
    /// let rs = ReedsShepp::new(1.0)?;
    /// let goal = Pose::new(5.0, 1.0, 0.5);
    /// let from: Vec<Pose> = (0..10).map(|i| Pose::new(i as f64, 0.0, 0.1 * i as f64)).collect();
    /// let mut out = vec![0.0; from.len()];
    /// rs.distances_to(&from, &goal, &mut out)?;
    /// for (a, d) in from.iter().zip(&out) {
    ///     assert_eq!(d.to_bits(), rs.distance(a, &goal)?.to_bits());
    /// }
    /// # Ok::<(), rs_curves::RsError>(())
    /// ```
    pub fn distances_to(&self, from: &[Pose], to: &Pose, out: &mut [f64]) -> Result<(), RsError> {
        crate::batch::distances_to(self.rho, from, to, out)
    }

    /// The shortest path from `a` to `b` (the first word found among equally short ones).
    pub fn shortest_path(&self, a: &Pose, b: &Pose) -> Result<RsPath, RsError> {
        shortest_path::<RsWords>(a, b, self.rho)
    }

    /// Every feasible word from `a` to `b`, shortest first (at most 44 paths; a word whose
    /// free arc can take either gear counts once per evaluation that solves it).
    pub fn candidates(&self, a: &Pose, b: &Pose) -> Result<Vec<RsPath>, RsError> {
        candidates::<RsWords>(a, b, self.rho, 48)
    }
}

/// Optimal Dubins curves (forward only) for one turning radius, from the same geometry.
///
/// ```
/// use rs_curves::{Dubins, Pose};
/// let d = Dubins::new(1.0)?;
/// let (a, b) = (Pose::new(0.0, 0.0, 0.0), Pose::new(-2.0, 0.0, 0.0));
/// let p = d.shortest_path(&a, &b)?;
/// assert!(p.segments().iter().all(|s| s.length >= 0.0));
/// assert!(p.length() > 2.0);
/// # Ok::<(), rs_curves::RsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dubins {
    rho: f64,
}

impl Dubins {
    /// A solver for turning radius `rho` (finite, > 0).
    pub fn new(rho: f64) -> Result<Dubins, RsError> {
        Ok(Dubins { rho: check_rho(rho)? })
    }

    /// The turning radius.
    #[must_use]
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Length of the shortest forward path from `a` to `b`, in metres. Builds no paths.
    pub fn distance(&self, a: &Pose, b: &Pose) -> Result<f64, RsError> {
        distance::<DubinsWords>(a, b, self.rho)
    }

    /// The shortest forward path from `a` to `b`.
    pub fn shortest_path(&self, a: &Pose, b: &Pose) -> Result<RsPath, RsError> {
        shortest_path::<DubinsWords>(a, b, self.rho)
    }

    /// Every feasible Dubins word from `a` to `b`, shortest first.
    pub fn candidates(&self, a: &Pose, b: &Pose) -> Result<Vec<RsPath>, RsError> {
        candidates::<DubinsWords>(a, b, self.rho, 8)
    }
}

/// A family of words (Reeds-Shepp's 48 or Dubins' 6) fed to a sink; the three queries of both
/// solvers are written once over it.
trait Words {
    fn solve<S: Sink>(g: Goal, sink: &mut S);
}

struct RsWords;

impl Words for RsWords {
    fn solve<S: Sink>(g: Goal, sink: &mut S) {
        solver::reeds_shepp(g, sink);
    }
}

struct DubinsWords;

impl Words for DubinsWords {
    fn solve<S: Sink>(g: Goal, sink: &mut S) {
        solver::dubins(g, sink);
    }
}

/// The scalar Reeds-Shepp length query, for the batched one's fallback.
pub(crate) fn rs_distance(a: &Pose, b: &Pose, rho: f64) -> Result<f64, RsError> {
    distance::<RsWords>(a, b, rho)
}

fn distance<W: Words>(a: &Pose, b: &Pose, rho: f64) -> Result<f64, RsError> {
    let g = normalise(a, b, rho)?;
    let mut sink = Shortest(f64::INFINITY);
    W::solve(g, &mut sink);
    if sink.0.is_finite() {
        Ok(sink.0 * rho)
    } else {
        Err(RsError::NoPath { x: g.x, y: g.y, phi: g.phi })
    }
}

fn shortest_path<W: Words>(a: &Pose, b: &Pose, rho: f64) -> Result<RsPath, RsError> {
    let g = normalise(a, b, rho)?;
    let mut sink = Best::new();
    W::solve(g, &mut sink);
    match sink.best {
        Some(c) => Ok(RsPath::from_candidate(&c, rho)),
        None => Err(RsError::NoPath { x: g.x, y: g.y, phi: g.phi }),
    }
}

fn candidates<W: Words>(
    a: &Pose,
    b: &Pose,
    rho: f64,
    capacity: usize,
) -> Result<Vec<RsPath>, RsError> {
    let g = normalise(a, b, rho)?;
    let mut sink = All(Vec::with_capacity(capacity));
    W::solve(g, &mut sink);
    let mut out: Vec<RsPath> = sink.0.iter().map(|c| RsPath::from_candidate(c, rho)).collect();
    out.sort_by(|p, q| p.length().total_cmp(&q.length()));
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn bad_radius_and_poses_are_errors() {
        for rho in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(ReedsShepp::new(rho), Err(RsError::InvalidRadius { .. })));
            assert!(matches!(Dubins::new(rho), Err(RsError::InvalidRadius { .. })));
        }
        let rs = ReedsShepp::new(1.0).unwrap();
        let ok = Pose::new(0.0, 0.0, 0.0);
        let bad = Pose { x: 0.0, y: 0.0, theta: f64::INFINITY };
        assert!(matches!(
            rs.distance(&ok, &bad),
            Err(RsError::NonFinitePose { field: "theta", .. })
        ));
        let far = Pose::new(1e300, 0.0, 0.0);
        let tiny = ReedsShepp::new(1e-300).unwrap();
        assert!(matches!(tiny.distance(&ok, &far), Err(RsError::OutOfRange { .. })));
    }

    #[test]
    fn simple_cases() {
        let rs = ReedsShepp::new(2.0).unwrap();
        let a = Pose::new(1.0, 1.0, 0.5);
        let b = Pose::new(1.0 + 0.05 * 0.5f64.cos(), 1.0 + 0.05 * 0.5f64.sin(), 0.5);
        assert!((rs.distance(&a, &b).unwrap() - 0.05).abs() < 1e-12);
        // A quarter turn on the circle: rho * π/2.
        let c = Pose::new(0.0, 0.0, 0.0);
        let d = Pose::new(2.0, 2.0, PI / 2.0);
        assert!((rs.distance(&c, &d).unwrap() - PI).abs() < 1e-12);
        let p = rs.shortest_path(&c, &d).unwrap();
        assert!(p.end(&c).distance(&d) < 1e-12);
    }
}
