//! The feature encoding, in one place: how a configuration becomes network input and how a
//! cost is scaled for the network and back. Training, evaluation and [`crate::C2gFunction`]
//! all go through this module, and the planner never encodes poses itself.
//!
//! A pose `(x, y, θ)` becomes `((x − xmin)/(xmax − xmin), (y − ymin)/(ymax − ymin), cos θ,
//! sin θ)`; the c2g input is the start's four features followed by the goal's. Costs are
//! divided by the workspace's diagonal for the network and multiplied back on output.

use rs_curves::Pose;
use serde::{Deserialize, Serialize};

/// Name and version of the encoding, recorded in every model sidecar.
pub const FEATURE_ENCODING: &str = "xy01-cos-sin-v1";
/// Features per pose.
pub const POSE_FEATURES: usize = 4;
/// Features per (start, goal) pair: the c2g MLP's input width.
pub const PAIR_FEATURES: usize = 2 * POSE_FEATURES;

/// Name and version of the encoding with [`crate::Inputs::Geodesic`]: the poses' eight
/// features, then the five of [`FeatureEncoding::geodesic`].
pub const GEODESIC_ENCODING: &str = "xy01-cos-sin+geodesic-v1";
/// Features the holonomic distance field adds to a pair.
pub const GEODESIC_FEATURES: usize = 5;
/// Name and version of the encoding with [`crate::Inputs::GeodesicBlocked`]: the geodesic
/// encoding's thirteen features, then the blocked-curve flag.
pub const BLOCKED_ENCODING: &str = "xy01-cos-sin+geodesic+blocked-v1";
/// Features the blocked-curve flag adds to a pair.
pub const BLOCKED_FEATURES: usize = 1;
/// The detour ratio feature `D / RS − 1` is capped at this value; an unreachable start
/// counts as this detour.
pub const DETOUR_CAP: f64 = 4.0;

/// The encoding's name for `inputs`, as model sidecars record it.
#[must_use]
pub fn encoding_name(inputs: &crate::Inputs) -> &'static str {
    match inputs {
        crate::Inputs::Poses => FEATURE_ENCODING,
        crate::Inputs::Geodesic { .. } => GEODESIC_ENCODING,
        crate::Inputs::GeodesicBlocked { .. } => BLOCKED_ENCODING,
    }
}

/// The factor costs are divided by before the network sees them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum CostScale {
    /// The length of the workspace's diagonal (the default): scaled costs of direct paths
    /// lie in about [0, 1.5].
    #[default]
    WorkspaceDiagonal,
    /// A fixed factor in metres.
    Fixed(f64),
}

/// The encoding of one workspace: its bounds and cost scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureEncoding {
    xmin: f64,
    ymin: f64,
    inv_w: f64,
    inv_h: f64,
    scale: f64,
}

impl FeatureEncoding {
    /// The encoding for a workspace with `bounds`. Bounds are validated by the world crate,
    /// so the extents are positive; a non-positive fixed scale falls back to the diagonal.
    #[must_use]
    pub fn new(bounds: &world::Bounds, scale: CostScale) -> FeatureEncoding {
        let (w, h) = (bounds.width(), bounds.height());
        let diagonal = w.hypot(h);
        let scale = match scale {
            CostScale::WorkspaceDiagonal => diagonal,
            CostScale::Fixed(s) if s.is_finite() && s > 0.0 => s,
            CostScale::Fixed(_) => diagonal,
        };
        FeatureEncoding {
            xmin: bounds.xmin,
            ymin: bounds.ymin,
            inv_w: 1.0 / w,
            inv_h: 1.0 / h,
            scale,
        }
    }

    /// The four features of a pose.
    #[must_use]
    #[inline]
    pub fn pose(&self, p: &Pose) -> [f32; POSE_FEATURES] {
        self.raw(p.x, p.y, p.theta)
    }

    /// The four features of `(x, y, θ)` given as numbers.
    #[must_use]
    #[inline]
    pub fn raw(&self, x: f64, y: f64, theta: f64) -> [f32; POSE_FEATURES] {
        let (s, c) = theta.sin_cos();
        [
            ((x - self.xmin) * self.inv_w) as f32,
            ((y - self.ymin) * self.inv_h) as f32,
            c as f32,
            s as f32,
        ]
    }

    /// The eight features of a (start, goal) pair.
    #[must_use]
    pub fn pair(&self, start: &Pose, goal: &Pose) -> [f32; PAIR_FEATURES] {
        self.row(&[start.x, start.y, start.theta, goal.x, goal.y, goal.theta])
    }

    /// The eight features of a dataset row `x0, y0, θ0, x1, y1, θ1`.
    #[must_use]
    pub fn row(&self, r: &[f64; 6]) -> [f32; PAIR_FEATURES] {
        let a = self.raw(r[0], r[1], r[2]);
        let b = self.raw(r[3], r[4], r[5]);
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
    }

    /// The five holonomic features of a start pose with heading `theta`, given the field's
    /// sample at its position (`distance`, unit descent direction; see
    /// `world::DistanceField::sample`) and the obstacle-free Reeds-Shepp distance `rs` to
    /// the goal: `D`, `RS` (scaled like costs), `min(max(D / RS − 1, 0), DETOUR_CAP)`, and
    /// the descent direction's cosine and sine relative to the heading. An unreachable
    /// start (`D` infinite) counts as `D = RS · (1 + DETOUR_CAP)` with no direction.
    #[must_use]
    #[inline]
    pub fn geodesic(
        &self,
        sample: (f64, [f64; 2]),
        rs: f64,
        theta: f64,
    ) -> [f32; GEODESIC_FEATURES] {
        let (d, u) = sample;
        let rs = if rs.is_finite() { rs.max(0.0) } else { 0.0 };
        let d = if d.is_finite() { d } else { rs * (1.0 + DETOUR_CAP) };
        let ratio = if rs > 1e-9 { (d / rs - 1.0).clamp(0.0, DETOUR_CAP) } else { 0.0 };
        let (s, c) = theta.sin_cos();
        let along = u[0] * c + u[1] * s;
        let across = c * u[1] - s * u[0];
        [
            (d / self.scale) as f32,
            (rs / self.scale) as f32,
            ratio as f32,
            along as f32,
            across as f32,
        ]
    }

    /// The blocked-curve flag of [`crate::Inputs::GeodesicBlocked`]: whether the obstacle-free
    /// Reeds-Shepp curve from `start` to `goal` collides (or `rs` refuses the pair).
    #[must_use]
    #[inline]
    pub fn blocked(
        rs: &rs_curves::ReedsShepp,
        checker: &world::CollisionChecker,
        start: &Pose,
        goal: &Pose,
    ) -> f32 {
        let free = rs.shortest_path(start, goal).is_ok_and(|p| checker.path_free(start, &p));
        if free { 0.0 } else { 1.0 }
    }

    /// The factor costs are divided by, metres.
    #[must_use]
    pub fn cost_scale(&self) -> f64 {
        self.scale
    }

    /// A cost in metres as the network sees it.
    #[must_use]
    #[inline]
    pub fn scale_cost(&self, cost: f64) -> f32 {
        (cost / self.scale) as f32
    }

    /// A network output back in metres.
    #[must_use]
    #[inline]
    pub fn unscale_cost(&self, y: f32) -> f64 {
        f64::from(y) * self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_map_to_the_unit_square_and_costs_round_trip() {
        let b = world::Bounds { xmin: -2.0, xmax: 8.0, ymin: 1.0, ymax: 6.0 };
        let e = FeatureEncoding::new(&b, CostScale::WorkspaceDiagonal);
        let f =
            e.pair(&Pose::new(-2.0, 1.0, 0.0), &Pose::new(8.0, 6.0, std::f64::consts::FRAC_PI_2));
        let want = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
        for (g, w) in f.iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{f:?}");
        }
        assert!((e.cost_scale() - 125f64.sqrt()).abs() < 1e-12);
        assert!((e.unscale_cost(e.scale_cost(3.25)) - 3.25).abs() < 1e-6);
        let fixed = FeatureEncoding::new(&b, CostScale::Fixed(4.0));
        assert_eq!(fixed.scale_cost(2.0), 0.5);
    }
}
