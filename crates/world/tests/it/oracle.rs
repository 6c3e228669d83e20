//! An independent collision oracle built on parry2d's general queries, and dense sampling.

use glam::DVec2;
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::query;
use parry2d_f64::shape::SharedShape;
use rs_curves::{Pose, advance};
use world::{Footprint, Workspace};

pub struct Oracle {
    ws: Workspace,
    shapes: Vec<(PPose, SharedShape)>,
}

impl Oracle {
    pub fn new(ws: &Workspace) -> Oracle {
        Oracle {
            ws: ws.clone(),
            shapes: ws.obstacles.iter().map(|o| o.to_parry().unwrap()).collect(),
        }
    }

    /// Signed clearance of the footprint at `pose`: the smallest distance to an obstacle or
    /// to leaving the bounds; `<= 0` means colliding (0 is touching, which collides).
    pub fn clearance(&self, pose: &Pose) -> f64 {
        let b = &self.ws.bounds;
        let p = DVec2::new(pose.x, pose.y);
        let mut best = f64::INFINITY;
        match self.ws.robot {
            Footprint::Point => {
                for (m, s) in &self.shapes {
                    best = best.min(s.distance_to_point(m, p, true));
                }
                best = best.min(wall_clearance(b, &[p]));
            }
            Footprint::Disc { radius } => {
                for (m, s) in &self.shapes {
                    best = best.min(s.distance_to_point(m, p, true) - radius);
                }
                best = best.min(wall_clearance(b, &[p]) - radius);
            }
            Footprint::Rectangle { length, width, ref_to_center } => {
                let (sn, c) = pose.theta.sin_cos();
                let centre = p + DVec2::new(c, sn) * ref_to_center;
                let m = PPose::new(centre, pose.theta);
                let rect = SharedShape::cuboid(0.5 * length, 0.5 * width);
                for (mo, s) in &self.shapes {
                    let d = query::distance(&m, rect.as_ref(), mo, s.as_ref()).unwrap().distance;
                    best = best.min(d);
                }
                let corners: Vec<DVec2> =
                    self.ws.robot.corners(pose).unwrap().iter().map(|q| DVec2::from(*q)).collect();
                best = best.min(wall_clearance(b, &corners));
            }
        }
        best
    }

    /// The smallest clearance over `n + 1` evenly spaced samples of an arc.
    pub fn min_clearance_sampled(&self, pose: &Pose, curvature: f64, length: f64, n: usize) -> f64 {
        (0..=n)
            .map(|i| self.clearance(&advance(pose, curvature, length * i as f64 / n as f64)))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Distance from the points to leaving the closed bounds (negative once outside). Being on
/// the bounds is free, so this returns a tiny positive number there.
fn wall_clearance(b: &world::Bounds, pts: &[DVec2]) -> f64 {
    pts.iter()
        .map(|p| (p.x - b.xmin).min(b.xmax - p.x).min(p.y - b.ymin).min(b.ymax - p.y))
        .fold(f64::INFINITY, f64::min)
        + 1e-300
}
