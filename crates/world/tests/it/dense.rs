//! Property tests of the non-convex polygon and occupancy-grid checks against a brute-force
//! dense reference: the footprint at densely sampled poses of the motion, tested against the
//! original outline (even-odd point-in-polygon and edge distances, no convex pieces) or
//! against the blocked cells found by cell lookup (each cell a closed square).
//!
//! Asserted for poses, arcs and straight segments of all three footprints: no misses (a
//! sampled pose that collides means the checker reports a collision) and no false
//! collisions (when the checker reports one, the footprint somewhere along the motion comes
//! within 1e-9 of an obstacle or the bounds: the closest samples are refined four times, 200
//! sub-samples each, down to well under 1e-9 of motion).

use glam::DVec2;
use proptest::prelude::*;
use rs_curves::{Pose, advance};
use std::sync::Arc;
use world::{
    Bounds, CollisionChecker, Footprint, GridMap, Obstacle, OccupancyGrid, UnknownCells, Workspace,
};

const TOL: f64 = 1e-9;

/// The obstacle set as the reference sees it.
enum Reference {
    /// Outlines in the order given (any winding).
    Polygons(Vec<Vec<DVec2>>),
    /// Blocked cells of a grid.
    Grid { origin: DVec2, res: f64, w: usize, h: usize, blocked: Vec<bool> },
}

fn point_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = if d.length_squared() > 0.0 {
        ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t).distance(p)
}

fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

fn segment_segment(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    if segments_cross(a, b, c, d) {
        return 0.0;
    }
    point_segment(a, c, d)
        .min(point_segment(b, c, d))
        .min(point_segment(c, a, b))
        .min(point_segment(d, a, b))
}

/// Even-odd point-in-polygon (strictly inside; the boundary is handled by distances).
fn inside(p: DVec2, poly: &[DVec2]) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            c = !c;
        }
    }
    c
}

/// Distance between the footprint region (a point or a convex polygon) and a closed polygon
/// outline; 0 when they meet.
fn region_to_polygon(region: &[DVec2], poly: &[DVec2]) -> f64 {
    if region.iter().any(|p| inside(*p, poly)) || (region.len() > 1 && inside(poly[0], region)) {
        return 0.0;
    }
    let edges = |v: &[DVec2]| -> Vec<(DVec2, DVec2)> {
        if v.len() == 1 {
            vec![(v[0], v[0])]
        } else {
            (0..v.len()).map(|i| (v[i], v[(i + 1) % v.len()])).collect()
        }
    };
    let mut best = f64::INFINITY;
    for (a, b) in edges(region) {
        for (c, d) in edges(poly) {
            best = best.min(segment_segment(a, b, c, d));
        }
    }
    best
}

impl Reference {
    /// Signed clearance of the footprint at `pose`: distance to the nearest obstacle less
    /// the disc radius, and to leaving the bounds; <= 0 collides.
    fn clearance(&self, robot: &Footprint, bounds: &Bounds, pose: &Pose) -> f64 {
        let (region, r) = match robot {
            Footprint::Point => (vec![DVec2::new(pose.x, pose.y)], 0.0),
            Footprint::Disc { radius } => (vec![DVec2::new(pose.x, pose.y)], *radius),
            Footprint::Rectangle { .. } => {
                (robot.corners(pose).unwrap().iter().map(|c| DVec2::from(*c)).collect(), 0.0)
            }
        };
        let mut best = f64::INFINITY;
        for p in &region {
            best = best
                .min(p.x - bounds.xmin)
                .min(bounds.xmax - p.x)
                .min(p.y - bounds.ymin)
                .min(bounds.ymax - p.y);
        }
        let reach = robot.reach();
        match self {
            Reference::Polygons(polys) => {
                for poly in polys {
                    best = best.min(region_to_polygon(&region, poly));
                }
            }
            Reference::Grid { origin, res, w, h, blocked } => {
                // Cell lookup: every cell under the footprint's reach (plus a margin).
                let c = DVec2::new(pose.x, pose.y);
                let m = reach + r + 2.0 * res;
                let lo = ((c - DVec2::splat(m) - *origin) / *res).floor();
                let hi = ((c + DVec2::splat(m) - *origin) / *res).floor();
                let (x0, y0) = (lo.x.max(0.0) as usize, lo.y.max(0.0) as usize);
                let (x1, y1) = (hi.x.min(*w as f64 - 1.0), hi.y.min(*h as f64 - 1.0));
                if x1 >= 0.0 && y1 >= 0.0 {
                    for iy in y0..=y1 as usize {
                        for ix in x0..=x1 as usize {
                            if !blocked[iy * w + ix] {
                                continue;
                            }
                            let a = *origin + DVec2::new(ix as f64, iy as f64) * *res;
                            let b = a + DVec2::splat(*res);
                            let sq = [a, DVec2::new(b.x, a.y), b, DVec2::new(a.x, b.y)];
                            best = best.min(region_to_polygon(&region, &sq));
                        }
                    }
                }
            }
        }
        best - r
    }
}

/// Checks one motion (length 0: a pose) against the reference.
fn check_motion(
    checker: &CollisionChecker,
    reference: &Reference,
    ws: &Workspace,
    start: Pose,
    kappa: f64,
    length: f64,
) -> Result<(), TestCaseError> {
    let clear = |s: f64| reference.clearance(&ws.robot, &ws.bounds, &advance(&start, kappa, s));
    let free = if length == 0.0 {
        checker.pose_free(&start)
    } else {
        checker.arc_free(&start, kappa, length)
    };
    const N: usize = 600;
    let samples: Vec<(f64, f64)> = (0..=N)
        .map(|i| {
            let s = length * i as f64 / N as f64;
            (s, clear(s))
        })
        .collect();
    // No misses: a sampled pose that collides (clearly, beyond rounding) is a collision.
    if let Some((s, c)) = samples.iter().find(|(_, c)| *c < -TOL) {
        prop_assert!(
            !free,
            "missed: clearance {c} at s = {s} of {length} (kappa {kappa}) from {start:?}"
        );
    }
    if free {
        return Ok(());
    }
    // No false collisions: refine around the closest samples.
    let mut order: Vec<usize> = (0..samples.len()).collect();
    order.sort_by(|&a, &b| samples[a].1.total_cmp(&samples[b].1));
    let mut best = samples[order[0]].1;
    let step = length / N as f64;
    for &i in order.iter().take(4) {
        let (mut lo, mut hi) = (samples[i].0 - step, samples[i].0 + step);
        for _ in 0..4 {
            let (mut bs, mut bc) = (lo, f64::INFINITY);
            for k in 0..=200 {
                let s = (lo + (hi - lo) * k as f64 / 200.0).clamp(length.min(0.0), length.max(0.0));
                let c = clear(s);
                if c < bc {
                    (bs, bc) = (s, c);
                }
            }
            best = best.min(bc);
            let w = (hi - lo) / 200.0;
            (lo, hi) = (bs - w, bs + w);
        }
    }
    prop_assert!(
        best <= TOL,
        "false collision: clearance {best} > 1e-9 along {length} (kappa {kappa}) from {start:?}"
    );
    Ok(())
}

fn footprint(k: u8) -> Footprint {
    match k % 3 {
        0 => Footprint::Point,
        1 => Footprint::Disc { radius: 0.3 },
        _ => Footprint::Rectangle { length: 0.8, width: 0.4, ref_to_center: 0.2 },
    }
}

/// A star-shaped outline about (5, 5): simple, usually non-convex, either winding.
fn star() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (5usize..14, any::<bool>()).prop_flat_map(|(n, cw)| {
        (prop::collection::vec((0.0..1.0f64, 0.4..2.5f64), n), Just(cw)).prop_map(|(v, cw)| {
            let n = v.len();
            let mut pts: Vec<[f64; 2]> = v
                .iter()
                .enumerate()
                .map(|(i, (jit, r))| {
                    let a = (i as f64 + 0.8 * jit) / n as f64 * std::f64::consts::TAU;
                    [5.0 + r * a.cos(), 5.0 + r * a.sin()]
                })
                .collect();
            if cw {
                pts.reverse();
            }
            pts
        })
    })
}

fn motion() -> impl Strategy<Value = (Pose, f64, f64)> {
    (2.0..8.0f64, 2.0..8.0f64, -3.1..3.1f64, 0u8..4, -1.5..1.5f64, -3.0..3.0f64, 0u8..6).prop_map(
        |(x, y, th, kind, k, len, pose_only)| {
            let kappa = match kind {
                0 => 0.0,
                1 => 1.0,
                2 => -1.0,
                _ => k,
            };
            (Pose::new(x, y, th), kappa, if pose_only == 0 { 0.0 } else { len })
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn nonconvex_polygon_matches_dense_reference(
        pts in star(),
        fp in 0u8..3,
        motions in prop::collection::vec(motion(), 6),
    ) {
        let ws = Workspace {
            name: "star".into(),
            bounds: Bounds::default(),
            obstacles: vec![Obstacle::Polygon { points: pts.clone() }],
            robot: footprint(fp),
        };
        let checker = CollisionChecker::new(&ws, 1.0).unwrap();
        let reference = Reference::Polygons(vec![pts.iter().map(|p| DVec2::from(*p)).collect()]);
        for (start, kappa, len) in motions {
            check_motion(&checker, &reference, &ws, start, kappa, len)?;
        }
    }

    #[test]
    fn grid_matches_dense_reference(
        cells in prop::collection::vec(prop::sample::select(vec![0i8, 0, 0, 100, -1]), 16 * 12),
        unknown_free in any::<bool>(),
        fp in 0u8..3,
        motions in prop::collection::vec(motion(), 6),
    ) {
        let (w, h, res, origin) = (16, 12, 0.37, [1.3, 2.1]);
        let grid = OccupancyGrid::new(w, h, res, origin, cells.clone()).unwrap();
        let unknown = if unknown_free { UnknownCells::Free } else { UnknownCells::Occupied };
        let map = GridMap::from_grid(grid, unknown);
        let blocked = cells.iter().map(|&v| v == 100 || (v == -1 && !unknown_free)).collect();
        let ws = Workspace {
            name: "grid".into(),
            bounds: Bounds::default(),
            obstacles: vec![Obstacle::Grid(Arc::new(map))],
            robot: footprint(fp),
        };
        let checker = CollisionChecker::new(&ws, 1.0).unwrap();
        let reference = Reference::Grid { origin: DVec2::from(origin), res, w, h, blocked };
        for (start, kappa, len) in motions {
            check_motion(&checker, &reference, &ws, start, kappa, len)?;
        }
    }
}
