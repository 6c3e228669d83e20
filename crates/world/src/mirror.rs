//! Reflections of a workspace onto its own bounds: the symmetries every cost-to-go has.
//!
//! Reflecting a workspace, start and goal across the vertical (or horizontal) mid-line of
//! its bounds maps every collision-free path onto one of the same length, since a
//! Reeds-Shepp car turns left and right alike and its footprint is symmetric about its
//! heading. So the cost-to-go of a reflected pair is the original's, which makes each
//! training workspace worth up to four.

use rs_curves::Pose;

use crate::{Bounds, Obstacle, Workspace};

/// A reflection across the mid-lines of a workspace's bounds: `x` flips left and right,
/// `y` top and bottom, both together turn the workspace half a turn about its centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Mirror {
    /// Reflect across the vertical mid-line (x ↦ xmin + xmax − x).
    pub x: bool,
    /// Reflect across the horizontal mid-line (y ↦ ymin + ymax − y).
    pub y: bool,
}

impl Mirror {
    /// The identity, then left–right, top–bottom and both.
    pub const ALL: [Mirror; 4] = [
        Mirror { x: false, y: false },
        Mirror { x: true, y: false },
        Mirror { x: false, y: true },
        Mirror { x: true, y: true },
    ];

    /// Whether this reflection changes nothing.
    #[must_use]
    pub fn is_identity(self) -> bool {
        !(self.x || self.y)
    }

    /// A position reflected within `bounds`.
    #[must_use]
    pub fn point(self, bounds: &Bounds, [x, y]: [f64; 2]) -> [f64; 2] {
        [
            if self.x { bounds.xmin + bounds.xmax - x } else { x },
            if self.y { bounds.ymin + bounds.ymax - y } else { y },
        ]
    }

    /// A position in the unit square (a point cloud normalised by the bounds) reflected.
    #[must_use]
    pub fn unit_point(self, [x, y]: [f32; 2]) -> [f32; 2] {
        [if self.x { 1.0 - x } else { x }, if self.y { 1.0 - y } else { y }]
    }

    /// A pose reflected within `bounds`, its heading with it (normalised).
    #[must_use]
    pub fn pose(self, bounds: &Bounds, p: &Pose) -> Pose {
        let [x, y] = self.point(bounds, [p.x, p.y]);
        let theta = match (self.x, self.y) {
            (false, false) => p.theta,
            (true, false) => std::f64::consts::PI - p.theta,
            (false, true) => -p.theta,
            (true, true) => p.theta + std::f64::consts::PI,
        };
        Pose::new(x, y, theta)
    }

    /// The workspace reflected onto its own bounds, or `None` where it holds an occupancy
    /// grid (whose cells are not reflected here).
    #[must_use]
    pub fn workspace(self, ws: &Workspace) -> Option<Workspace> {
        let b = ws.bounds;
        let mut obstacles = Vec::with_capacity(ws.obstacles.len());
        for o in &ws.obstacles {
            obstacles.push(match o {
                Obstacle::Aabb { min, max } => {
                    let ([ax, ay], [bx, by]) = (self.point(&b, *min), self.point(&b, *max));
                    Obstacle::Aabb { min: [ax.min(bx), ay.min(by)], max: [ax.max(bx), ay.max(by)] }
                }
                Obstacle::Box { center, size, angle } => Obstacle::Box {
                    center: self.point(&b, *center),
                    size: *size,
                    // A box is its own half-turn, so only a single reflection changes it.
                    angle: if self.x == self.y { *angle } else { -angle },
                },
                Obstacle::Circle { center, radius } => {
                    Obstacle::Circle { center: self.point(&b, *center), radius: *radius }
                }
                Obstacle::Polygon { points } => Obstacle::Polygon {
                    points: points.iter().map(|p| self.point(&b, *p)).collect(),
                },
                Obstacle::Grid(_) => return None,
            });
        }
        Some(Workspace { obstacles, ..ws.clone() })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{CollisionChecker, GeneratorConfig};
    use rand::{Rng, SeedableRng};
    use rs_curves::ReedsShepp;

    #[test]
    fn reflections_keep_collisions_and_reeds_shepp_lengths() {
        let mut config = GeneratorConfig::cluttered();
        config.count = [6, 10];
        let rs = ReedsShepp::new(1.0).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut blocked = 0;
        for seed in 0..4u64 {
            let ws = config.generate(seed).unwrap();
            let checker = CollisionChecker::new(&ws, 1.0).unwrap();
            for m in Mirror::ALL {
                let mw = m.workspace(&ws).unwrap();
                let mc = CollisionChecker::new(&mw, 1.0).unwrap();
                for _ in 0..50 {
                    let b = ws.bounds;
                    let pose = |rng: &mut rand_chacha::ChaCha8Rng| {
                        Pose::new(
                            rng.random_range(b.xmin..b.xmax),
                            rng.random_range(b.ymin..b.ymax),
                            rng.random_range(-3.1..3.1),
                        )
                    };
                    let (s, t) = (pose(&mut rng), pose(&mut rng));
                    let (ms, mt) = (m.pose(&b, &s), m.pose(&b, &t));
                    assert_eq!(checker.pose_free(&s), mc.pose_free(&ms), "{m:?} {s:?}");
                    let (d, md) = (rs.distance(&s, &t).unwrap(), rs.distance(&ms, &mt).unwrap());
                    assert!((d - md).abs() < 1e-9, "{m:?}: {d} against {md}");
                    // The path's poses, reflected, are free exactly where the originals
                    // are: the reflected workspace blocks what the original blocks.
                    let p = rs.shortest_path(&s, &t).unwrap();
                    for k in 0..=20 {
                        let q = p.pose_at(&s, p.length() * f64::from(k) / 20.0);
                        let free = checker.pose_free(&q);
                        blocked += usize::from(!free);
                        assert_eq!(free, mc.pose_free(&m.pose(&b, &q)), "{m:?} {q:?}");
                    }
                }
                // Reflecting twice is the identity, obstacle by obstacle.
                let back = m.workspace(&mw).unwrap();
                assert_eq!(back.obstacles.len(), ws.obstacles.len());
                for (a, o) in back.obstacles.iter().zip(&ws.obstacles) {
                    let (va, vo) = (a.vertices().unwrap(), o.vertices().unwrap());
                    match (va, vo) {
                        (Some(va), Some(vo)) => {
                            assert_eq!(va.len(), vo.len());
                            for (p, q) in va.iter().zip(&vo) {
                                assert!(
                                    (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9,
                                    "{m:?}: {a:?} against {o:?}"
                                );
                            }
                        }
                        (None, None) => {
                            for (p, q) in a.extent().iter().zip(o.extent()) {
                                assert!((p - q).abs() < 1e-9, "{m:?}: {a:?} against {o:?}");
                            }
                        }
                        _ => panic!("{m:?}: {a:?} against {o:?}"),
                    }
                }
                // A single reflection moves some obstacle.
                if !m.is_identity() {
                    assert!(
                        mw.obstacles
                            .iter()
                            .zip(&ws.obstacles)
                            .any(|(a, o)| a.extent() != o.extent())
                    );
                }
                let p = Pose::new(1.25, 7.5, 0.3);
                let q = m.pose(&ws.bounds, &m.pose(&ws.bounds, &p));
                assert!((q.x - p.x).abs() < 1e-12 && (q.y - p.y).abs() < 1e-12);
                assert!((q.theta - p.theta).abs() < 1e-12, "{m:?}: {q:?}");
            }
        }
        assert!(blocked > 0, "some poses collide, so the collision checks are not vacuous");
    }
}
