//! Property tests (proptest) of the Reeds-Shepp and Dubins queries.

use std::f64::consts::PI;

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rs_curves::{
    Dubins, Gear, Pose, ReedsShepp, RsError, RsPath, Segment, SegmentKind, normalize_angle,
};

/// Cases per property: thousands each, the whole file still runs in a few seconds.
const CASES: u32 = 4096;

/// A fixed seed keeps runs reproducible; set `PROPTEST_RNG_SEED` to explore other cases, and
/// `PROPTEST_CASES` for more of them.
fn config() -> ProptestConfig {
    let seed = std::env::var("PROPTEST_RNG_SEED").ok().and_then(|s| s.parse().ok());
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok());
    ProptestConfig {
        cases: cases.unwrap_or(CASES),
        rng_seed: RngSeed::Fixed(seed.unwrap_or(0x2e5_c0de)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A turning radius between 0.05 and 20 (log-uniform-ish).
fn rho() -> impl Strategy<Value = f64> {
    (-3.0f64..3.0).prop_map(f64::exp)
}

/// A pose in the ±10ρ box with any heading.
fn pose(rho: f64) -> impl Strategy<Value = Pose> {
    (-10.0 * rho..10.0 * rho, -10.0 * rho..10.0 * rho, -PI..PI)
        .prop_map(|(x, y, t)| Pose::new(x, y, t))
}

/// A radius and two poses in its box.
fn pair() -> impl Strategy<Value = (f64, Pose, Pose)> {
    rho().prop_flat_map(|r| (Just(r), pose(r), pose(r)))
}

/// A radius and three poses in its box.
fn triple() -> impl Strategy<Value = (f64, Pose, Pose, Pose)> {
    rho().prop_flat_map(|r| (Just(r), pose(r), pose(r), pose(r)))
}

/// A heading that is often one of the awkward values.
fn heading() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(PI),
        Just(-PI),
        Just(0.0),
        Just(PI / 2.0),
        Just(-PI / 2.0),
        Just(PI - 1e-15),
        Just(1e300),
        Just(-7.5e15),
        -PI..PI,
    ]
}

/// A coordinate that is often huge, tiny or zero.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e6), Just(-1e6), -1e6..1e6, -10.0..10.0, -1e-9..1e-9]
}

/// An offset that is often exactly zero or at the edge of resolution.
fn offset() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e-12), Just(-1e-12), -1e-12..1e-12, -1e-3..1e-3, -3.0..3.0]
}

/// Awkward pairs: identical poses, θ = ±π, offsets of 1e-12, coordinates of 1e6.
fn awkward_pair() -> impl Strategy<Value = (f64, Pose, Pose)> {
    (
        prop_oneof![Just(1.0), Just(1e-3), Just(1e3), rho()],
        coordinate(),
        coordinate(),
        heading(),
        offset(),
        offset(),
        prop_oneof![Just(0.0), Just(1e-12), Just(2.0 * PI), offset(), heading()],
    )
        .prop_map(|(r, x, y, t, dx, dy, dt)| {
            let a = Pose { x, y, theta: t };
            let b = Pose { x: x + dx, y: y + dy, theta: t + dt };
            (r, a, b)
        })
}

/// A pair for the batched query, relative to radius `r`: uniform in the box, near each other
/// (where `C|C|C` and `C C C C` words win), straight moves and arcs, awkward pairs, and now
/// and then a pair that the query must reject (non-finite or out of range).
fn batch_item(r: f64) -> impl Strategy<Value = (Pose, Pose)> {
    let near = (pose(r), -4.0 * r..4.0 * r, -4.0 * r..4.0 * r, -PI..PI)
        .prop_map(|(a, dx, dy, dt)| (a, Pose::new(a.x + dx, a.y + dy, a.theta + dt)));
    let line = (pose(r), -10.0 * r..10.0 * r, prop_oneof![Just(0.0), -PI..PI])
        .prop_map(move |(a, s, k)| (a, rs_curves::advance(&a, k / r, s)));
    let bad = (pose(r), 0usize..7, prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(1e308)])
        .prop_map(|(a, which, v)| {
            let mut b = a;
            match which {
                0 => b.x = v,
                1 => b.y = v,
                2 => b.theta = v,
                3 => b.theta = 1e300,
                4 => b.theta = -7.5,
                5 => b.theta = 1e-9 - PI,
                _ => b.x = -v,
            }
            (a, b)
        });
    prop_oneof![
        6 => (pose(r), pose(r)),
        4 => near,
        2 => line,
        2 => awkward_pair().prop_map(|(_, a, b)| (a, b)),
        1 => bad,
    ]
}

/// Any f64 now and then (NaN, infinities, subnormals, huge values), else small or
/// moderate ones, so that most pairs are valid and some are extreme.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => any::<f64>(),
        1 => prop_oneof![Just(1e100), Just(-1e100), Just(3e99), Just(1e300), Just(5e-324), Just(-0.0)],
        1 => -1e-9..1e-9,
        4 => -20.0..20.0,
        1 => -1e6..1e6,
    ]
}

/// One to five random segments; `forward` keeps every length positive.
fn segments(rho: f64, forward: bool) -> impl Strategy<Value = Vec<Segment>> {
    let kind =
        prop_oneof![Just(SegmentKind::Left), Just(SegmentKind::Straight), Just(SegmentKind::Right)];
    let lo = if forward { 0.0 } else { -3.0 * rho };
    prop::collection::vec(
        (kind, lo..3.0 * rho).prop_map(|(kind, length)| Segment { kind, length }),
        1..=5,
    )
}

/// Position and heading error of driving `path` from `a`, against `b`.
fn end_error(path: &RsPath, a: &Pose, b: &Pose) -> (f64, f64) {
    let e = path.end(a);
    // Wrap each heading first: a heading of 1e300 minus another is not meaningful.
    let dh = normalize_angle(normalize_angle(e.theta) - normalize_angle(b.theta));
    (e.distance(b), dh.abs())
}

/// The end-pose tolerance: 1e-9 scaled by ρ and the path length, plus the rounding of the
/// coordinates themselves (1e6 carries 1e-10 of them).
fn end_tolerance(path: &RsPath, a: &Pose, b: &Pose) -> (f64, f64) {
    let magnitude = a.x.abs().max(a.y.abs()).max(b.x.abs()).max(b.y.abs());
    let pos = 1e-9 * (path.rho() + path.length()) + 1e-14 * magnitude;
    let head = 1e-9 * (1.0 + path.length() / path.rho()) + 1e-14 * magnitude / path.rho();
    (pos, head)
}

fn check_reaches(path: &RsPath, a: &Pose, b: &Pose) -> Result<(), TestCaseError> {
    let (dp, dh) = end_error(path, a, b);
    let (tp, th) = end_tolerance(path, a, b);
    prop_assert!(dp <= tp && dh <= th, "{path} from {a:?} ends {dp:e} / {dh:e} rad from {b:?}");
    Ok(())
}

/// Tolerance on a length of size `d` for radius `rho`.
fn tol(rho: f64, d: f64) -> f64 {
    1e-9 * (rho + d)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn shortest_path_reaches_the_goal_and_matches_distance((r, a, b) in pair()) {
        let rs = ReedsShepp::new(r).unwrap();
        let p = rs.shortest_path(&a, &b).unwrap();
        check_reaches(&p, &a, &b)?;
        let d = rs.distance(&a, &b).unwrap();
        prop_assert!((p.length() - d).abs() <= 1e-12 * (r + d), "{} vs {d}", p.length());
        let sum: f64 = p.segments().iter().map(|s| s.length.abs()).sum();
        prop_assert!((sum - p.length()).abs() <= 1e-12 * (r + p.length()));
        prop_assert!(p.segments().len() <= 5 && p.word().len() == p.segments().len());
    }

    #[test]
    fn distance_is_symmetric((r, a, b) in pair()) {
        let rs = ReedsShepp::new(r).unwrap();
        let ab = rs.distance(&a, &b).unwrap();
        let ba = rs.distance(&b, &a).unwrap();
        prop_assert!((ab - ba).abs() <= tol(r, ab), "{ab} vs {ba}");
        // The reversed path is a path from b back to a, of the same length.
        let back = rs.shortest_path(&a, &b).unwrap().reversed();
        check_reaches(&back, &b, &a)?;
    }

    #[test]
    fn distance_is_invariant_under_rigid_motions(
        (r, a, b) in pair(),
        (tx, ty, rot) in (-50.0f64..50.0, -50.0f64..50.0, -PI..PI),
    ) {
        let rs = ReedsShepp::new(r).unwrap();
        let (s, c) = rot.sin_cos();
        let move_pose = |p: &Pose| {
            Pose::new(c * p.x - s * p.y + tx * r, s * p.x + c * p.y + ty * r, p.theta + rot)
        };
        let d0 = rs.distance(&a, &b).unwrap();
        let d1 = rs.distance(&move_pose(&a), &move_pose(&b)).unwrap();
        prop_assert!((d0 - d1).abs() <= tol(r, d0), "{d0} vs {d1}");
    }

    #[test]
    fn distance_is_at_least_euclidean((r, a, b) in pair()) {
        let rs = ReedsShepp::new(r).unwrap();
        let d = rs.distance(&a, &b).unwrap();
        prop_assert!(d >= a.distance(&b) - 1e-12 * (r + d));
        // And Dubins, a restriction to forward gear, is never shorter.
        let du = Dubins::new(r).unwrap().distance(&a, &b).unwrap();
        prop_assert!(du >= d - tol(r, d), "dubins {du} < reeds-shepp {d}");
    }

    #[test]
    fn no_driven_path_is_shorter_than_the_distance(
        (r, a, segs) in rho().prop_flat_map(|r| (Just(r), pose(r), segments(r, false))),
    ) {
        // Any sequence of arcs and straights that reaches b bounds d(a, b) from above.
        let driven = RsPath::from_segments(r, &segs).unwrap();
        let b = driven.end(&a);
        let d = ReedsShepp::new(r).unwrap().distance(&a, &b).unwrap();
        prop_assert!(d <= driven.length() + tol(r, d), "{d} > driven {driven}");
    }

    #[test]
    fn no_forward_path_is_shorter_than_the_dubins_distance(
        (r, a, segs) in rho().prop_flat_map(|r| (Just(r), pose(r), segments(r, true))),
    ) {
        let driven = RsPath::from_segments(r, &segs).unwrap();
        let b = driven.end(&a);
        let d = Dubins::new(r).unwrap().distance(&a, &b).unwrap();
        prop_assert!(d <= driven.length() + tol(r, d), "{d} > driven {driven}");
    }

    #[test]
    fn straight_moves_and_single_arcs_cost_exactly_their_length(
        (r, a) in rho().prop_flat_map(|r| (Just(r), pose(r))),
        (exp, sign, kind) in (-9.0f64..1.0, prop_oneof![Just(1.0), Just(-1.0)], 0usize..3),
    ) {
        // The cases where well-known implementations return up to 2.4 times too long.
        let kind = [SegmentKind::Straight, SegmentKind::Left, SegmentKind::Right][kind];
        // Arcs up to π (beyond, the other way round is shorter); straights of 1e-9 ρ to 10 ρ.
        let len = if kind == SegmentKind::Straight { 10f64.powf(exp) } else { PI * (exp + 9.0) / 10.0 } * r;
        let one = RsPath::from_segments(r, &[Segment { kind, length: sign * len }]).unwrap();
        let b = one.end(&a);
        let rs = ReedsShepp::new(r).unwrap();
        let d = rs.distance(&a, &b).unwrap();
        // Rounding of b (at the magnitude of the coordinates) is the only error left.
        let slack = 1e-9 * r.max(len) + 1e-13 * a.x.abs().max(a.y.abs());
        prop_assert!((d - len).abs() <= slack, "{} for a single {kind:?} of {}", d, sign * len);
        let p = rs.shortest_path(&a, &b).unwrap();
        prop_assert_eq!(p.gear_switches(), 0, "{}", p);
    }

    #[test]
    fn triangle_inequality((r, a, b, c) in triple()) {
        let rs = ReedsShepp::new(r).unwrap();
        let ab = rs.distance(&a, &b).unwrap();
        let bc = rs.distance(&b, &c).unwrap();
        let ac = rs.distance(&a, &c).unwrap();
        prop_assert!(ac <= ab + bc + tol(r, ac), "{ac} > {ab} + {bc}");
    }

    #[test]
    fn awkward_inputs_give_finite_answers_that_reach_the_goal((r, a, b) in awkward_pair()) {
        let rs = ReedsShepp::new(r).unwrap();
        let d = rs.distance(&a, &b).unwrap();
        prop_assert!(d.is_finite() && d >= 0.0);
        let p = rs.shortest_path(&a, &b).unwrap();
        prop_assert!(p.segments().iter().all(|s| s.length.is_finite()));
        check_reaches(&p, &a, &b)?;
        if a == b {
            prop_assert_eq!(d, 0.0);
        }
        let du = Dubins::new(r).unwrap().shortest_path(&a, &b).unwrap();
        check_reaches(&du, &a, &b)?;
    }

    #[test]
    fn candidates_are_sorted_valid_and_start_with_the_shortest((r, a, b) in pair()) {
        let rs = ReedsShepp::new(r).unwrap();
        let all = rs.candidates(&a, &b).unwrap();
        let best = rs.shortest_path(&a, &b).unwrap();
        prop_assert!(!all.is_empty());
        // The pruned search may stop at a tie an ulp or so above the unpruned minimum.
        prop_assert!((all[0].length() - best.length()).abs() <= 1e-12 * (r + best.length()));
        for w in all.windows(2) {
            prop_assert!(w[0].length() <= w[1].length());
        }
        for p in &all {
            check_reaches(p, &a, &b)?;
        }
    }

    #[test]
    fn dubins_paths_drive_forward_and_reach_the_goal((r, a, b) in pair()) {
        let d = Dubins::new(r).unwrap();
        let p = d.shortest_path(&a, &b).unwrap();
        check_reaches(&p, &a, &b)?;
        prop_assert!(p.segments().iter().all(|s| s.gear() == Gear::Forward), "{p}");
        let dd = d.distance(&a, &b).unwrap();
        prop_assert!((p.length() - dd).abs() <= 1e-12 * (r + dd), "{} vs {dd}", p.length());
        for c in d.candidates(&a, &b).unwrap() {
            check_reaches(&c, &a, &b)?;
            prop_assert!(c.length() >= p.length());
        }
    }

    #[test]
    fn samples_follow_the_path((r, a, b) in pair(), step_frac in 0.01f64..0.5) {
        let p = ReedsShepp::new(r).unwrap().shortest_path(&a, &b).unwrap();
        let step = step_frac * r;
        let samples = p.sample(&a, step);
        prop_assert_eq!(samples[0].pose, a);
        prop_assert_eq!(samples.last().unwrap().s, p.length());
        prop_assert_eq!(samples.last().unwrap().pose, p.end(&a));
        for w in samples.windows(2) {
            prop_assert!(w[1].s > w[0].s && w[1].s - w[0].s <= step * (1.0 + 1e-12));
        }
        for s in &samples {
            let q = p.pose_at(&a, s.s);
            prop_assert!(q.distance(&s.pose) <= 1e-9 * (r + p.length()));
            prop_assert!(s.curvature.abs() <= 1.0 / r * (1.0 + 1e-12));
        }
    }

    #[test]
    fn non_finite_input_is_an_error(
        (r, a, b) in pair(),
        which in 0usize..6,
        bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ) {
        let rs = ReedsShepp::new(r).unwrap();
        let mut v = [a.x, a.y, a.theta, b.x, b.y, b.theta];
        v[which] = bad;
        let a = Pose { x: v[0], y: v[1], theta: v[2] };
        let b = Pose { x: v[3], y: v[4], theta: v[5] };
        let is_pose_error = |e: RsError| matches!(e, RsError::NonFinitePose { .. });
        prop_assert!(rs.distance(&a, &b).is_err_and(is_pose_error));
        prop_assert!(rs.shortest_path(&a, &b).is_err_and(is_pose_error));
        prop_assert!(rs.candidates(&a, &b).is_err_and(is_pose_error));
        prop_assert!(Dubins::new(r).unwrap().distance(&a, &b).is_err_and(is_pose_error));
    }

    #[test]
    fn batched_distances_are_bit_identical_to_distance(
        (r, pairs) in rho().prop_flat_map(|r| (Just(r), prop::collection::vec(batch_item(r), 0..40))),
    ) {
        let rs = ReedsShepp::new(r).unwrap();
        let mut out = vec![0.0; pairs.len()];
        let got = rs.distances(&pairs, &mut out);
        let mut first_err = None;
        for (i, ((a, b), d)) in pairs.iter().zip(&out).enumerate() {
            match rs.distance(a, b) {
                Ok(one) => prop_assert_eq!(d.to_bits(), one.to_bits(), "pair {}: {:?} {:?}", i, a, b),
                Err(e) => {
                    prop_assert!(d.is_nan(), "pair {} failed alone ({}) but gave {}", i, e, d);
                    first_err.get_or_insert((i, e));
                }
            }
        }
        match (got, first_err) {
            (Ok(()), None) => {}
            (Err(RsError::Pair { index, source }), Some((i, e))) => {
                prop_assert_eq!(index, i);
                // By message: a NaN field makes the errors themselves unequal.
                prop_assert_eq!(source.to_string(), e.to_string());
            }
            (got, want) => prop_assert!(false, "batch gave {:?}, pairs alone {:?}", got, want),
        }
    }

    #[test]
    fn batched_distances_are_bit_identical_on_wild_input(
        r in prop_oneof![Just(1e-300), Just(1e-9), Just(1.0), Just(1e9), Just(1e300), rho()],
        raw in prop::collection::vec(prop::array::uniform6(wild()), 0..24),
    ) {
        let rs = ReedsShepp::new(r).unwrap();
        let pairs: Vec<(Pose, Pose)> = raw
            .iter()
            .map(|v| (Pose { x: v[0], y: v[1], theta: v[2] }, Pose { x: v[3], y: v[4], theta: v[5] }))
            .collect();
        let mut out = vec![0.0; pairs.len()];
        let _ = rs.distances(&pairs, &mut out);
        for ((a, b), d) in pairs.iter().zip(&out) {
            match rs.distance(a, b) {
                Ok(one) => prop_assert_eq!(d.to_bits(), one.to_bits(), "{:?} {:?}", a, b),
                Err(_) => prop_assert!(d.is_nan()),
            }
        }
    }

    #[test]
    fn distances_to_one_goal_are_bit_identical_to_distance(
        (r, from, to) in rho().prop_flat_map(|r| {
            (Just(r), prop::collection::vec(batch_item(r).prop_map(|p| p.0), 0..150), pose(r))
        }),
        bad in prop::option::weighted(0.1, 0usize..150),
    ) {
        let rs = ReedsShepp::new(r).unwrap();
        let mut from = from;
        if let Some(i) = bad
            && let Some(p) = from.get_mut(i)
        {
            p.y = f64::NAN;
        }
        let mut out = vec![0.0; from.len()];
        let got = rs.distances_to(&from, &to, &mut out);
        let mut first_err = None;
        for (i, (a, d)) in from.iter().zip(&out).enumerate() {
            match rs.distance(a, &to) {
                Ok(one) => prop_assert_eq!(d.to_bits(), one.to_bits(), "pose {}: {:?}", i, a),
                Err(_) => {
                    prop_assert!(d.is_nan());
                    first_err.get_or_insert(i);
                }
            }
        }
        match (got, first_err) {
            (Ok(()), None) => {}
            (Err(RsError::Pair { index, .. }), Some(i)) => prop_assert_eq!(index, i),
            (got, want) => prop_assert!(false, "batch gave {:?}, poses alone {:?}", got, want),
        }
        let longer = rs.distances_to(&from, &to, &mut vec![0.0; from.len() + 1]);
        prop_assert!(matches!(longer, Err(RsError::LengthMismatch { .. })), "{:?}", longer);
    }

    #[test]
    fn batched_distances_reject_unequal_slices(n in 0usize..20, k in 1usize..20, swap: bool) {
        let (n, m) = if swap { (n + k, n) } else { (n, n + k) };
        let rs = ReedsShepp::new(1.0).unwrap();
        let o = Pose::new(0.0, 0.0, 0.0);
        let pairs = vec![(o, Pose::new(1.0, 2.0, 3.0)); n];
        let mut out = vec![7.0; m];
        let got = rs.distances(&pairs, &mut out);
        prop_assert_eq!(got, Err(RsError::LengthMismatch { pairs: n, out: m }));
        prop_assert!(out.iter().all(|&v| v == 7.0), "nothing is written");
    }

    #[test]
    fn bad_radius_is_an_error(
        r in prop_oneof![Just(0.0), Just(-0.0), -1e9f64..0.0, Just(f64::NAN), Just(f64::INFINITY)],
    ) {
        let rs_bad = matches!(ReedsShepp::new(r), Err(RsError::InvalidRadius { .. }));
        let dubins_bad = matches!(Dubins::new(r), Err(RsError::InvalidRadius { .. }));
        prop_assert!(rs_bad && dubins_bad, "rho = {r} was accepted");
    }
}
