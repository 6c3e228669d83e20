//! Collision checks: closed sets, millimetre corner clips, thin walls, and agreement with an
//! independent parry2d oracle under dense sampling.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp, RsPath, Segment, SegmentKind, advance};
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};
use world::{Bounds, CollisionChecker, Footprint, GeneratorConfig, Obstacle, Workspace};

use crate::formats::reference;
use crate::oracle::Oracle;

const MM: f64 = 1e-3;

fn workspace(obstacles: Vec<Obstacle>, robot: Footprint) -> Workspace {
    Workspace { name: "test".into(), bounds: Bounds::default(), obstacles, robot }
}

fn rect() -> Footprint {
    Footprint::Rectangle { length: 0.8, width: 0.4, ref_to_center: 0.2 }
}

#[test]
fn checker_is_send_and_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<CollisionChecker>();
}

#[test]
fn pose_checks_are_closed_sets() {
    let ws = reference("boxes5").workspace;
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    // (x, y, free): inside, on an edge, on a corner, a hair outside, on and past the bounds.
    let cases = [
        (2.5, 4.0, false),
        (3.0, 4.0, false),
        (3.0, 6.0, false),
        (3.0 + 1e-9, 6.0, true),
        (3.0, 6.0 + 1e-9, true),
        (1.0, 1.0, true),
        (0.0, 5.0, true),
        (10.0, 10.0, true),
        (-1e-9, 5.0, false),
        (5.0, 10.0 + 1e-9, false),
        (f64::NAN, 5.0, false),
    ];
    for (x, y, free) in cases {
        assert_eq!(c.pose_free(&Pose::new(x, y, 0.3)), free, "({x}, {y})");
    }
}

/// A pose whose reference point passes at distance `d` (negative: inside) from `corner`,
/// moving perpendicular to `outward` (unit), and a motion of `curvature` that reaches the
/// closest approach halfway. Returns (start, curvature, length).
fn passing(
    corner: [f64; 2],
    outward: [f64; 2],
    d: f64,
    curvature: f64,
    reverse: bool,
) -> (Pose, f64, f64) {
    let p = [corner[0] + d * outward[0], corner[1] + d * outward[1]];
    // Heading perpendicular to `outward`, turning away from the corner for a positive
    // curvature: the turning centre lies on the far side, along `outward`.
    let heading =
        outward[1].atan2(outward[0]) + FRAC_PI_2 * if curvature >= 0.0 { -1.0 } else { 1.0 };
    let closest = Pose::new(p[0], p[1], heading);
    let len = 1.0;
    if reverse {
        (advance(&closest, curvature, 0.5 * len), curvature, -len)
    } else {
        (advance(&closest, curvature, -0.5 * len), curvature, len)
    }
}

#[test]
fn a_millimetre_corner_clip_collides_and_a_millimetre_clearance_is_free() {
    let ws = reference("boxes5").workspace;
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    let oracle = Oracle::new(&ws);
    // The top-right corner of box [2, 3] × [2, 6], approached along the diagonal.
    let corner = [3.0, 6.0];
    let out = [FRAC_1_SQRT_2, FRAC_1_SQRT_2];
    let mut missed_by_ompl_resolution = 0;
    for curvature in [0.0, 1.0, -1.0, 0.4] {
        for reverse in [false, true] {
            for (d, free) in [(MM, true), (-MM, false)] {
                let (start, k, len) = passing(corner, out, d, curvature, reverse);
                assert_eq!(c.arc_free(&start, k, len), free, "k {k} reverse {reverse} d {d}");
                let rho = if k == 0.0 { 1.0 } else { 1.0 / k.abs() };
                let path = RsPath::from_segments(rho, &[segment(k, len)]);
                if let Ok(path) = path {
                    assert_eq!(
                        c.path_free(&start, &path),
                        free,
                        "path k {k} reverse {reverse} d {d}"
                    );
                }
                if !free && d < 0.0 {
                    // OMPL's default resolution on boxes5 (0.157 m) samples right past the clip.
                    let n = (len.abs() / 0.157).ceil() as usize;
                    if oracle.min_clearance_sampled(&start, k, len, n) > 0.0 {
                        missed_by_ompl_resolution += 1;
                    }
                }
            }
        }
    }
    assert!(
        missed_by_ompl_resolution > 0,
        "the test should include clips that coarse sampling misses"
    );
}

fn segment(curvature: f64, length: f64) -> Segment {
    let kind = if curvature > 0.0 {
        SegmentKind::Left
    } else if curvature < 0.0 {
        SegmentKind::Right
    } else {
        SegmentKind::Straight
    };
    Segment { kind, length }
}

#[test]
fn a_disc_robot_clears_a_corner_by_its_radius() {
    let mut ws = reference("boxes5").workspace;
    let r = 0.25;
    ws.robot = Footprint::Disc { radius: r };
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    let out = [FRAC_1_SQRT_2, FRAC_1_SQRT_2];
    for curvature in [0.0, 1.0, -1.0] {
        for (d, free) in [(r + MM, true), (r - MM, false)] {
            let (start, k, len) = passing([3.0, 6.0], out, d, curvature, false);
            assert_eq!(c.arc_free(&start, k, len), free, "k {k} d {d}");
        }
    }
    // The disc may touch the bounds from inside, and not cross them.
    assert!(c.pose_free(&Pose::new(r, 5.0, 0.0)));
    assert!(!c.pose_free(&Pose::new(r - MM, 5.0, 0.0)));
    assert!(!c.arc_free(&Pose::new(r + MM, 1.0, PI), 0.0, 2.0 * MM));
}

#[test]
fn a_rectangle_car_hits_a_small_box_that_no_corner_touches() {
    // A 10 cm box in the middle of the lane: the car's front edge sweeps over it while its
    // corners pass on either side, so only the box's vertices moving relative to the car
    // reveal the collision.
    let car = rect();
    for (half_lane, free) in [(0.2 + 0.05 + MM, true), (0.0, false), (0.2 + 0.05 - MM, false)] {
        let small = Obstacle::Box { center: [5.0, 5.0 + half_lane], size: [0.1, 0.1], angle: 0.0 };
        let c = CollisionChecker::new(&workspace(vec![small], car), 1.0).unwrap();
        assert_eq!(c.arc_free(&Pose::new(3.0, 5.0, 0.0), 0.0, 4.0), free, "offset {half_lane}");
        assert_eq!(
            c.arc_free(&Pose::new(7.0, 5.0, 0.0), 0.0, -4.0),
            free,
            "reverse, offset {half_lane}"
        );
        // Turning in place over it: a left turn about (5, 6) sweeps the box at (5, 5).
        if half_lane == 0.0 {
            assert!(!c.arc_free(&Pose::new(5.0 - 1.0, 6.0, -FRAC_PI_2), 1.0, 2.0));
        }
    }
}

#[test]
fn a_rectangle_car_meets_a_box_vertex_between_its_corners() {
    // The car drives straight along y = 5; a triangle's apex points down at its left side,
    // midway between its corners, where no corner ever passes.
    let car = rect();
    for (gap, free) in [(MM, true), (-MM, false), (0.0, false)] {
        let apex = 5.0 + 0.2 + gap;
        let spike = Obstacle::Polygon { points: vec![[5.0, apex], [5.5, 7.0], [4.5, 7.0]] };
        let c = CollisionChecker::new(&workspace(vec![spike], car), 1.0).unwrap();
        let start = Pose::new(1.0, 5.0, 0.0);
        assert!(c.pose_free(&start) && c.pose_free(&Pose::new(8.0, 5.0, 0.0)));
        assert_eq!(c.arc_free(&start, 0.0, 7.0), free, "gap {gap}");
        assert_eq!(c.arc_free(&Pose::new(8.0, 5.0, 0.0), 0.0, -7.0), free, "reverse, gap {gap}");
        // The same for a circle whose rim reaches the side.
        let disc = Obstacle::Circle { center: [5.0, apex + 0.3], radius: 0.3 };
        let c = CollisionChecker::new(&workspace(vec![disc], car), 1.0).unwrap();
        assert_eq!(c.arc_free(&start, 0.0, 7.0), free, "circle, gap {gap}");
    }
}

#[test]
fn a_turning_rectangle_car_swings_its_corner_a_millimetre_into_a_wall() {
    let car = rect();
    let start = Pose::new(5.0, 5.0, 0.0);
    // Reversing with left steering swings the front-right corner (0.6, -0.2 in the car's
    // frame) through the lowest point of its circle about the turning centre (5, 6).
    let swing = (0.6_f64).hypot(1.0 + 0.2);
    let lowest = 6.0 - swing;
    for (gap, free) in [(MM, true), (-MM, false)] {
        let wall = Obstacle::Aabb { min: [2.0, 3.0], max: [8.0, lowest - gap] };
        let ws = workspace(vec![wall], car);
        let c = CollisionChecker::new(&ws, 1.0).unwrap();
        assert!(c.pose_free(&start));
        assert_eq!(c.arc_free(&start, 1.0, -1.0), free, "gap {gap}");
        let path = RsPath::from_segments(1.0, &[Segment { kind: SegmentKind::Left, length: -1.0 }])
            .unwrap();
        assert_eq!(c.path_free(&start, &path), free, "path, gap {gap}");
        // Driving forward turns the corner away from the wall.
        assert!(c.arc_free(&start, 1.0, 1.0));
        if !free {
            let o = Oracle::new(&ws);
            assert!(o.min_clearance_sampled(&start, 1.0, -1.0, 1000) <= 0.0, "the oracle agrees");
            assert!(o.min_clearance_sampled(&start, 1.0, -1.0, 5) > 0.0, "coarse samples miss it");
        }
    }
}

#[test]
fn thin_walls_block_every_footprint() {
    let walls = [
        Obstacle::Aabb { min: [5.0, 2.0], max: [5.0 + MM, 8.0] },
        Obstacle::Box { center: [5.0, 5.0], size: [MM, 6.0], angle: 0.3 },
        Obstacle::Polygon {
            points: vec![[5.0, 2.0], [5.0 + MM, 2.0], [5.0 + MM, 8.0], [5.0, 8.0]],
        },
    ];
    for wall in &walls {
        for robot in [Footprint::Point, Footprint::Disc { radius: 0.2 }, rect()] {
            let c = CollisionChecker::new(&workspace(vec![wall.clone()], robot), 1.0).unwrap();
            let a = Pose::new(3.5, 5.0, 0.0);
            let b = Pose::new(6.5, 5.0, 0.0);
            assert!(c.pose_free(&a) && c.pose_free(&b), "{wall:?} {robot:?}");
            assert!(!c.arc_free(&a, 0.0, 3.0), "straight through {wall:?} {robot:?}");
            assert!(!c.arc_free(&b, 0.0, -3.0), "reverse through {wall:?} {robot:?}");
            // A quarter turn from below the wall's middle crosses it too.
            let turn_start = Pose::new(4.0, 4.0, 0.0);
            assert!(c.pose_free(&turn_start));
            assert!(!c.arc_free(&turn_start, 0.5, 2.0), "arc through {wall:?} {robot:?}");
            // A full RS path between the two sides.
            let rs = ReedsShepp::new(1.0).unwrap();
            let path = rs.shortest_path(&a, &b).unwrap();
            assert!(!c.path_free(&a, &path), "RS path through {wall:?} {robot:?}");
        }
    }
    // A point passing the wall's end a millimetre clear is free; touching it is not.
    let c =
        CollisionChecker::new(&workspace(vec![walls[0].clone()], Footprint::Point), 1.0).unwrap();
    assert!(c.arc_free(&Pose::new(3.0, 8.0 + MM, 0.0), 0.0, 4.0));
    assert!(!c.arc_free(&Pose::new(3.0, 8.0, 0.0), 0.0, 4.0));
}

#[test]
fn long_and_degenerate_motions() {
    let ws = reference("boxes5").workspace;
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    let p = Pose::new(1.0, 1.0, 0.0);
    assert!(c.arc_free(&p, 0.0, 0.0));
    assert!(c.arc_free(&p, 1.0, 0.0));
    // Full circles (several times over) about (1, 1.8): the circle stays clear.
    assert!(c.arc_free(&Pose::new(1.0, 1.0, 0.0), 1.0 / 0.8, 3.0 * 2.0 * PI * 0.8));
    // A full circle of radius 1.2 about (1.5, 2.2) crosses box [2, 3] × [2, 6].
    assert!(!c.arc_free(&Pose::new(1.5, 1.0, 0.0), 1.0 / 1.2, 2.0 * PI * 1.2));
    assert!(c.arc_free(&Pose::new(1.5, 1.0, 0.0), 1.0 / 1.2, 0.5));
    // More than a revolution is one revolution, whatever the count, and ends in the right place.
    assert!(c.arc_free(&Pose::new(1.0, 1.0, 0.0), 1.0 / 0.8, 1e9));
    assert!(!c.arc_free(&Pose::new(1.5, 1.0, 0.0), 1.0 / 1.2, 1e9));
    let full = 2.0 * PI * 0.8;
    for (tail, free) in [(0.5, true), (4.0, false)] {
        let short = [
            Segment { kind: SegmentKind::Left, length: 0.3 },
            Segment { kind: SegmentKind::Straight, length: tail },
        ];
        let long = [Segment { kind: SegmentKind::Left, length: 0.3 + 5.0 * full }, short[1]];
        let ck = CollisionChecker::new(&ws, 0.8).unwrap();
        assert_eq!(ck.segments_free(&p, &short), free, "tail {tail}");
        assert_eq!(ck.segments_free(&p, &long), free, "long, tail {tail}");
    }
    assert!(!c.arc_free(&p, f64::NAN, 1.0));
    assert!(!c.arc_free(&p, 0.0, f64::INFINITY));
    // A tiny curvature is a straight line to 1e-10.
    assert!(c.arc_free(&Pose::new(0.5, 7.0, 0.0), 1e-12, 3.9));
    assert!(!c.arc_free(&Pose::new(0.5, 7.0, 0.0), 1e-12, 4.0));
}

#[test]
fn pose_checks_agree_with_parry() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut collisions = 0;
    let mut total = 0;
    for seed in 0..6 {
        for robot in [Footprint::Point, Footprint::Disc { radius: 0.3 }, rect()] {
            let mut ws = GeneratorConfig::cluttered().generate(seed).unwrap();
            ws.robot = robot;
            let c = CollisionChecker::new(&ws, 1.0).unwrap();
            let o = Oracle::new(&ws);
            for _ in 0..400 {
                let pose = Pose::new(
                    rng.random_range(-0.5..10.5),
                    rng.random_range(-0.5..10.5),
                    rng.random_range(-PI..PI),
                );
                let clearance = o.clearance(&pose);
                if clearance.abs() < 1e-9 {
                    continue;
                }
                total += 1;
                let free = c.pose_free(&pose);
                assert_eq!(
                    free,
                    clearance > 0.0,
                    "seed {seed} {robot:?} {pose:?} clearance {clearance}"
                );
                collisions += usize::from(!free);
            }
        }
    }
    assert!(collisions > total / 5 && collisions < total * 4 / 5, "{collisions} of {total}");
}

/// Checks one motion against the oracle sampled `n` times: a sampled collision must be
/// reported, and a reported collision that no sample sees must lie within the distance a
/// footprint point can move between samples.
fn agrees(
    c: &CollisionChecker,
    o: &Oracle,
    reach: f64,
    start: &Pose,
    k: f64,
    len: f64,
    n: usize,
) -> Option<bool> {
    if o.clearance(start).abs() < 1e-9 {
        return None;
    }
    let exact = c.arc_free(start, k, len);
    let sampled = o.min_clearance_sampled(start, k, len, n);
    let step = len.abs() / n as f64;
    let bound = step * (1.0 + reach * k.abs()) + 1e-9;
    if sampled <= 0.0 {
        assert!(
            !exact,
            "missed a sampled collision: {start:?} k {k} len {len} clearance {sampled}"
        );
    } else if !exact {
        assert!(
            sampled <= bound,
            "phantom collision: {start:?} k {k} len {len} clearance {sampled} > {bound}"
        );
    }
    Some(exact)
}

#[test]
fn arc_checks_agree_with_dense_sampling() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut free, mut blocked) = (0, 0);
    for seed in 0..4 {
        for robot in [Footprint::Point, Footprint::Disc { radius: 0.3 }, rect()] {
            let mut ws = GeneratorConfig::cluttered().generate(100 + seed).unwrap();
            ws.robot = robot;
            let c = CollisionChecker::new(&ws, 1.0).unwrap();
            let o = Oracle::new(&ws);
            for _ in 0..60 {
                let Some(start) = c.sample_free(&mut rng, 1000) else { continue };
                let k = [0.0, 1.0, -1.0, 0.5][rng.random_range(0..4)];
                let len = rng.random_range(-3.0..3.0);
                match agrees(&c, &o, robot.reach(), &start, k, len, 600) {
                    Some(true) => free += 1,
                    Some(false) => blocked += 1,
                    None => {}
                }
            }
        }
    }
    assert!(free > 100 && blocked > 100, "free {free} blocked {blocked}");
}

#[test]
fn rs_paths_agree_with_dense_sampling_on_the_reference_problems() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for name in ["open10", "boxes5", "mixed_rect"] {
        let p = reference(name);
        let c = CollisionChecker::new(&p.workspace, p.rho).unwrap();
        let o = Oracle::new(&p.workspace);
        let rs = ReedsShepp::new(p.rho).unwrap();
        let direct = rs.shortest_path(&p.start, &p.goal).unwrap();
        assert_eq!(
            c.path_free(&p.start, &direct),
            path_sampled_free(&o, &p.start, &direct),
            "{name} direct"
        );
        if name == "open10" {
            assert!(c.path_free(&p.start, &direct));
        }
        let (mut free, mut blocked) = (0, 0);
        for _ in 0..150 {
            let a = c.sample_free(&mut rng, 1000).unwrap();
            let b = c.sample_free(&mut rng, 1000).unwrap();
            let path = rs.shortest_path(&a, &b).unwrap();
            let exact = c.path_free(&a, &path);
            let mut pose = a;
            let mut sampled_hit = false;
            for seg in path.segments() {
                let k = seg.kind.curvature(p.rho);
                sampled_hit |= o.min_clearance_sampled(&pose, k, seg.length, 200) <= 0.0;
                pose = advance(&pose, k, seg.length);
            }
            if sampled_hit {
                assert!(!exact, "{name}: missed a sampled collision from {a:?} to {b:?}");
            }
            if exact {
                free += 1
            } else {
                blocked += 1
            }
            // Segment by segment through arc_free gives the same answer.
            let mut pose = a;
            let mut by_arcs = true;
            for seg in path.segments() {
                let k = seg.kind.curvature(p.rho);
                by_arcs &= c.arc_free(&pose, k, seg.length);
                pose = advance(&pose, k, seg.length);
            }
            assert_eq!(by_arcs, exact, "{name}");
            assert_eq!(c.segments_free(&a, path.segments()), exact, "{name}");
        }
        if name != "open10" {
            assert!(free > 10 && blocked > 10, "{name}: free {free} blocked {blocked}");
        } else {
            assert!(free > 10, "{name}: free {free} blocked {blocked}");
        }
    }
}

fn path_sampled_free(o: &Oracle, start: &Pose, path: &RsPath) -> bool {
    let mut pose = *start;
    for seg in path.segments() {
        let k = seg.kind.curvature(path.rho());
        if o.min_clearance_sampled(&pose, k, seg.length, 2000) <= 0.0 {
            return false;
        }
        pose = advance(&pose, k, seg.length);
    }
    true
}

#[test]
fn sample_free_is_free_and_reproducible() {
    let ws = reference("mixed_rect").workspace;
    let c = CollisionChecker::new(&ws, 1.0).unwrap();
    let draw = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..50).map(|_| c.sample_free(&mut rng, 100).unwrap()).collect::<Vec<_>>()
    };
    let a = draw(3);
    assert_eq!(a, draw(3));
    assert_ne!(a, draw(4));
    assert!(a.iter().all(|p| c.pose_free(p) && p.theta > -PI && p.theta <= PI));
    // A workspace the car cannot fit in gives up.
    let full =
        workspace(vec![Obstacle::Aabb { min: [-1.0, -1.0], max: [11.0, 11.0] }], Footprint::Point);
    let c = CollisionChecker::new(&full, 1.0).unwrap();
    assert_eq!(c.sample_free(&mut ChaCha8Rng::seed_from_u64(1), 100), None);
}
