//! Inputs the fuzz targets found, replayed through the public APIs so that `cargo test`
//! keeps them fixed without a fuzzing run.

use rs_curves::{Pose, ReedsShepp, RsError};

/// `cargo xtask fuzz --target rs_curves` found that a subnormal ρ (6.6e-322) was accepted:
/// its reciprocal overflows, so two equal poses became NaN turning radii apart and came back
/// as `OutOfRange` at 0 radii. ρ whose reciprocal is not finite is now an invalid radius.
#[test]
fn subnormal_rho_is_an_invalid_radius() {
    let p = Pose { x: 2.2e-308, y: 2.2e-308, theta: 2.2e-308 };
    for rho in [6.6e-322, 5e-324, 1e-310] {
        let e = ReedsShepp::new(rho).unwrap_err();
        assert!(matches!(e, RsError::InvalidRadius { .. }), "rho {rho}: {e:?}");
    }
    // A tiny radius with a finite reciprocal still answers, and equal poses are 0 apart.
    let rs = ReedsShepp::new(1e-308).unwrap();
    assert_eq!(rs.distance(&p, &p).unwrap(), 0.0);
    assert_eq!(rs.shortest_path(&p, &p).unwrap().length(), 0.0);
}

/// A goal heading of 1e300 rad: the path must end on the goal's heading as wrapped on its own
/// (the fuzz target's first version compared unwrapped headings and reported this falsely).
#[test]
fn huge_goal_heading_is_reached_after_wrapping() {
    let a = Pose { x: 66.2578125, y: 71.6328125, theta: 3.1415926535898246 };
    let b = Pose { x: -73.2890625, y: -73.2890625, theta: 1.0000000000000099e300 };
    let rs = ReedsShepp::new(0.46875).unwrap();
    let p = rs.shortest_path(&a, &b).unwrap();
    let end = p.end(&a);
    let wrap = rs_curves::normalize_angle;
    assert!(end.distance(&b) < 1e-9, "{end:?}");
    assert!(wrap(wrap(end.theta) - wrap(b.theta)).abs() < 1e-9, "{end:?}");
    assert!((rs.distance(&a, &b).unwrap() - p.length()).abs() < 1e-9);
}

/// The same target found ρ = f64::MAX accepted: every turn is longer than f64 holds, so the
/// distance came back as `Ok(inf)` and the path's end as NaN. Radii within a factor 64 of
/// `f64::MAX` are now invalid; a huge valid radius still gives finite answers.
#[test]
fn huge_rho_is_an_invalid_radius_or_finite() {
    let a = Pose { x: 0.999999999999999, y: 0.999999999999999, theta: 1.0000000000000024 };
    let b = Pose { x: 2.2e-308, y: 0.999999999999999, theta: 2.2e-308 };
    for rho in [f64::MAX, f64::MAX / 32.0] {
        let e = ReedsShepp::new(rho).unwrap_err();
        assert!(matches!(e, RsError::InvalidRadius { .. }), "rho {rho}: {e:?}");
    }
    let rs = ReedsShepp::new(1e306).unwrap();
    let d = rs.distance(&a, &b).unwrap();
    let p = rs.shortest_path(&a, &b).unwrap();
    let end = p.end(&a);
    assert!(d.is_finite() && p.length().is_finite(), "{d} {p}");
    assert!(end.x.is_finite() && end.y.is_finite() && end.theta.is_finite(), "{end:?}");
}
