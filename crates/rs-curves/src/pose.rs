//! Poses, segments and the exact forward kinematics of a constant-curvature arc.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::RsError;

/// Wraps an angle into `(-π, π]`.
#[must_use]
pub fn normalize_angle(theta: f64) -> f64 {
    if theta > -PI && theta <= PI {
        return theta;
    }
    let t = theta.rem_euclid(2.0 * PI);
    if t > PI { t - 2.0 * PI } else { t }
}

/// A configuration of the car: position of its reference point and heading.
///
/// `theta` is kept in `(-π, π]` by the constructors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position along x, metres.
    pub x: f64,
    /// Position along y, metres.
    pub y: f64,
    /// Heading in radians, `(-π, π]`.
    pub theta: f64,
}

impl Pose {
    /// A pose with its heading normalised. Does not reject non-finite values (see
    /// [`Pose::try_new`]), but keeps them as given: an infinite heading stays infinite rather
    /// than turning into NaN, so that a later error reports the value that was passed.
    ///
    /// ```
    /// use rs_curves::Pose;
    /// assert_eq!(Pose::new(0.0, 0.0, f64::INFINITY).theta, f64::INFINITY);
    /// assert!(Pose::try_new(0.0, 0.0, f64::INFINITY).is_err());
    /// ```
    #[must_use]
    pub fn new(x: f64, y: f64, theta: f64) -> Pose {
        let theta = if theta.is_finite() { normalize_angle(theta) } else { theta };
        Pose { x, y, theta }
    }

    /// A pose with its heading normalised, or an error naming the first non-finite field.
    pub fn try_new(x: f64, y: f64, theta: f64) -> Result<Pose, RsError> {
        let p = Pose { x, y, theta };
        p.check_finite()?;
        Ok(Pose::new(x, y, theta))
    }

    /// Returns an error naming the first field that is NaN or infinite.
    pub fn check_finite(&self) -> Result<(), RsError> {
        for (field, value) in [("x", self.x), ("y", self.y), ("theta", self.theta)] {
            if !value.is_finite() {
                return Err(RsError::NonFinitePose { field, value });
            }
        }
        Ok(())
    }

    /// Euclidean distance between the positions of two poses.
    #[must_use]
    pub fn distance(&self, other: &Pose) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// Direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Gear {
    /// Driving forward (positive arc length).
    Forward,
    /// Driving in reverse (negative arc length).
    Backward,
}

impl Gear {
    /// The gear of a signed arc length (zero counts as forward).
    #[must_use]
    pub fn of(signed_length: f64) -> Gear {
        if signed_length < 0.0 { Gear::Backward } else { Gear::Forward }
    }

    /// `+1.0` forward, `-1.0` backward.
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            Gear::Forward => 1.0,
            Gear::Backward => -1.0,
        }
    }
}

/// The steering of one Reeds-Shepp segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SegmentKind {
    /// Full left turn (curvature `+1/ρ`).
    Left,
    /// Straight line (curvature 0).
    Straight,
    /// Full right turn (curvature `-1/ρ`).
    Right,
}

impl SegmentKind {
    /// Signed curvature of this kind for turning radius `rho`: left is positive.
    #[must_use]
    pub fn curvature(self, rho: f64) -> f64 {
        match self {
            SegmentKind::Left => 1.0 / rho,
            SegmentKind::Straight => 0.0,
            SegmentKind::Right => -1.0 / rho,
        }
    }

    /// One-letter name: `L`, `S` or `R`.
    #[must_use]
    pub fn letter(self) -> char {
        match self {
            SegmentKind::Left => 'L',
            SegmentKind::Straight => 'S',
            SegmentKind::Right => 'R',
        }
    }
}

/// One piece of a path: a steering kind and a signed metric length (the sign is the gear).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Steering.
    pub kind: SegmentKind,
    /// Arc length in metres; negative when driven in reverse.
    pub length: f64,
}

impl Segment {
    /// The gear this segment is driven in.
    #[must_use]
    pub fn gear(&self) -> Gear {
        Gear::of(self.length)
    }
}

/// Exact forward kinematics: drive `signed_length` metres from `pose` at constant signed
/// `curvature` (1/m, left positive; 0 is straight). Negative lengths drive in reverse.
#[must_use]
pub fn advance(pose: &Pose, curvature: f64, signed_length: f64) -> Pose {
    // A heading is its value in (-π, π]; wrapping first keeps huge headings consistent.
    let theta = normalize_angle(pose.theta);
    let (s, c) = theta.sin_cos();
    let dtheta = curvature * signed_length;
    if dtheta.abs() < 1e-9 {
        // Second-order expansion keeps accuracy for tiny turns without dividing by ~0.
        let half = 0.5 * dtheta;
        let x = pose.x + signed_length * (c - half * s);
        let y = pose.y + signed_length * (s + half * c);
        return Pose::new(x, y, theta + dtheta);
    }
    let r = 1.0 / curvature;
    let theta1 = theta + dtheta;
    let (s1, c1) = theta1.sin_cos();
    Pose::new(pose.x + r * (s1 - s), pose.y - r * (c1 - c), theta1)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn normalize_wraps_into_half_open_interval() {
        assert_eq!(normalize_angle(PI), PI);
        assert!((normalize_angle(-PI) - PI).abs() < 1e-15);
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(0.5 + 4.0 * PI) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn advance_quarter_circle_left() {
        let p = advance(&Pose::new(0.0, 0.0, 0.0), 1.0, PI / 2.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        assert!((p.theta - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn advance_reverse_undoes_forward() {
        let a = Pose::new(0.3, -1.2, 2.0);
        for k in [-2.0, -0.5, 0.0, 1e-12, 0.7] {
            let b = advance(&advance(&a, k, 1.3), k, -1.3);
            assert!(a.distance(&b) < 1e-12, "curvature {k}");
            assert!(normalize_angle(a.theta - b.theta).abs() < 1e-12);
        }
    }

    #[test]
    fn try_new_names_the_bad_field() {
        let e = Pose::try_new(0.0, f64::NAN, 0.0).unwrap_err();
        assert!(matches!(e, RsError::NonFinitePose { field: "y", .. }));
    }
}
