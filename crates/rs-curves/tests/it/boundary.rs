//! Symmetry and end-pose checks at the edge of feasibility of the `C C|C C` words.
//!
//! The fuzz target `rs_curves` found goals where the start's left circle and the goal's right
//! circle (nearly) coincide: formula 8.7 (`L+ R+ L- R-`) then needs the centre distance
//! `√(ξ² + η²)` at rounding level, and computing it as `√(4 + d)` from `d = ξ² + η² - 4`
//! (where `d ≈ -4`) turned rounding of `1e-15` into a distance of `3e-8`: the word came out
//! 2.4e-8 m short and ended 1e-8 m off the goal, so the forward and the reversed query
//! disagreed by 9e-9 relative (`fuzz/known/rs_curves/boundary-cccc-asymmetry`).

use rs_curves::{Pose, ReedsShepp, normalize_angle};

/// Checks that `d(a, b)` and `d(b, a)` agree to `1e-9·max(1, d)`, that the shortest path's
/// length is the distance, and that the path ends within `1e-9` (scaled the same way) of the
/// goal in both directions.
fn check(a: Pose, b: Pose, rho: f64) {
    let rs = ReedsShepp::new(rho).unwrap();
    let q = format!("{a:?} -> {b:?} rho {rho:e}");
    let ab = rs.distance(&a, &b).unwrap();
    let ba = rs.distance(&b, &a).unwrap();
    let tol = 1e-9 * ab.max(1.0);
    assert!((ab - ba).abs() <= tol, "{q}: {ab} forward but {ba} backward");
    for (from, to, d) in [(a, b, ab), (b, a, ba)] {
        let p = rs.shortest_path(&from, &to).unwrap();
        assert!((p.length() - d).abs() <= tol, "{q}: path {p} but distance {d}");
        let end = p.end(&from);
        let dh = normalize_angle(normalize_angle(end.theta) - normalize_angle(to.theta)).abs();
        let dp = end.distance(&to);
        assert!(dp <= tol && dh <= tol, "{q}: path {p} from {from:?} ends at {end:?} ({dp:e} m)");
    }
}

#[test]
fn coincident_circles_fuzz_finding_is_symmetric() {
    let a = Pose { x: 2.225073858507201e-308, y: 1.9999999999999998, theta: 1.5707963267948963 };
    let b = Pose { x: 0.999999999999999, y: 0.9999999999999999, theta: 9.999999999999999e-301 };
    check(a, b, 1.0000000000000002);
    let rs = ReedsShepp::new(1.0000000000000002).unwrap();
    let five_sixths = 5.0 * std::f64::consts::PI / 6.0;
    for (from, to) in [(a, b), (b, a)] {
        let d = rs.distance(&from, &to).unwrap();
        assert!((d - five_sixths).abs() <= 1e-12, "{from:?} -> {to:?}: {d}");
    }
}

#[test]
fn coincident_circles_variants_are_symmetric() {
    let pi2 = std::f64::consts::FRAC_PI_2;
    // The exact configuration, then offsets of a few ulp to 1e-7 in each coordinate.
    let base_a = Pose { x: 0.0, y: 2.0, theta: pi2 };
    let base_b = Pose { x: 1.0, y: 1.0, theta: 0.0 };
    let offsets = [0.0, 2.2e-16, -2.2e-16, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7];
    for rho in [1.0, 1.0000000000000002, 0.9999999999999999, 1.0 + 1e-12] {
        for &e in &offsets {
            let variants = [
                (Pose { x: base_a.x + e, ..base_a }, base_b),
                (Pose { y: base_a.y - e, ..base_a }, base_b),
                (Pose { theta: base_a.theta + e, ..base_a }, base_b),
                (base_a, Pose { x: base_b.x - e, ..base_b }),
                (base_a, Pose { y: base_b.y + e, ..base_b }),
                (base_a, Pose { theta: base_b.theta - e, ..base_b }),
                // The mirror image (left and right swapped) and the scaled copy.
                (
                    Pose { x: -base_a.x - e, y: base_a.y, theta: -base_a.theta },
                    Pose { x: -base_b.x, y: base_b.y + e, theta: -base_b.theta },
                ),
                (
                    Pose { x: 3.0 * base_a.x, y: 3.0 * base_a.y + e, theta: base_a.theta },
                    Pose { x: 3.0 * base_b.x, y: 3.0 * base_b.y, theta: base_b.theta },
                ),
            ];
            for (i, (a, b)) in variants.into_iter().enumerate() {
                let r = if i == 7 { 3.0 * rho } else { rho };
                check(a, b, r);
            }
        }
    }
}

/// The ten inputs of the fuzz run with the largest forward/backward difference (3.8e-8 m
/// and 2.4e-8 m), as `Pose -> Pose rho` from the target's panic messages. The values are
/// the fuzzer's bit patterns, some of them the f64 nearest π/2, kept as printed.
#[allow(clippy::approx_constant)]
const FUZZ: [[f64; 7]; 10] = [
    [
        -1.5707963267949054,
        -3.1415926535898073,
        1.5707963267949119,
        2.225073858507201e-308,
        -1.5707963267949054,
        -3.1415926535898073,
        1.5707963267949119e0,
    ],
    [
        2.225073858507201e-308,
        1.9999999999999998,
        1.5707963267948963,
        0.999999999999999,
        1.0000000000000009,
        9.999999999999985e-301,
        9.999999999999999e-1,
    ],
    [
        2.225073858507201e-308,
        1.9999999999999998,
        1.5707963267948963,
        0.999999999999999,
        1.0000000000000002,
        2.225073858507197e-308,
        1.0000000000000002e0,
    ],
    [
        2.225073858507201e-308,
        1.9999999999999998,
        1.5707963267948963,
        0.999999999999999,
        0.9999999999999999,
        9.999999999999985e-301,
        1.0000000000000002e0,
    ],
    [
        2.225073858507201e-308,
        1.9999999999999998,
        1.5707963267948963,
        0.999999999999999,
        0.9999999999999999,
        0.0,
        1.0000000000000002e0,
    ],
    [
        2.225073858507201e-308,
        1.9999999999999998,
        1.5707963267948946,
        0.999999999999998,
        0.9999999999999999,
        9.999999999999858e-301,
        9.99999999999999e-1,
    ],
    [
        2.225073858507201e-308,
        1.9999999999999998,
        -1.5707963267948963,
        -0.999999999999999,
        0.9999999999999999,
        9.999999999999999e-301,
        1.0000000000000002e0,
    ],
    [
        2.225073858507201e-308,
        2.225073858507201e-308,
        -1.5707963267948966,
        0.999999999999999,
        0.999999999999999,
        9.999999999999999e-301,
        1.0000000000000002e0,
    ],
    [
        2.225073858507201e-308,
        2.225073858507201e-308,
        -1.5707963267948966,
        0.999999999999999,
        0.999999999999999,
        2.225073858507197e-308,
        1.0000000000000002e0,
    ],
    [
        2.225073858507201e-308,
        2.225073858507201e-308,
        -1.5707963267948966,
        0.999999999999999,
        0.9999999999999999,
        9.999999999999999e-301,
        1.000000000000001e0,
    ],
];

#[test]
fn fuzz_log_worst_inputs_are_symmetric() {
    for [ax, ay, at, bx, by, bt, rho] in FUZZ {
        check(Pose { x: ax, y: ay, theta: at }, Pose { x: bx, y: by, theta: bt }, rho);
    }
}

/// A deterministic stream of uniform numbers in `[0, 1)` (a linear congruential walk).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn nearly_coincident_circles_are_symmetric() {
    // Goals whose left or right circle is centred within 1e-16..1e-6 ρ of the start's left
    // or right circle, in every orientation, moved rigidly and scaled.
    let mut state = 0x5eed_c1c1_e5e5_u64;
    for i in 0..20_000 {
        let mut u = || uniform(&mut state);
        let rho = (u() * 6.0 - 3.0).exp();
        let phi = (u() * 2.0 - 1.0) * std::f64::consts::PI;
        let scale = 10f64.powf(-16.0 + 10.0 * u());
        let (ex, ey) = ((u() - 0.5) * scale, (u() - 0.5) * scale);
        // Start circle: left (+1) or right (-1); goal circle likewise.
        let sa = if i % 2 == 0 { 1.0 } else { -1.0 };
        let sb = if (i / 2) % 2 == 0 { 1.0 } else { -1.0 };
        let (s, c) = phi.sin_cos();
        // Goal centre (x - sb sin φ, y + sb cos φ) = start centre (0, sa) + offset.
        let gx = sb * s + ex;
        let gy = sa - sb * c + ey;
        let (tx, ty, rot) = ((u() - 0.5) * 20.0, (u() - 0.5) * 20.0, (u() - 0.5) * 6.0);
        let (rs, rc) = rot.sin_cos();
        let place = |x: f64, y: f64, t: f64| Pose {
            x: (rc * x - rs * y + tx) * rho,
            y: (rs * x + rc * y + ty) * rho,
            theta: t + rot,
        };
        check(place(0.0, 0.0, 0.0), place(gx, gy, phi), rho);
    }
}
