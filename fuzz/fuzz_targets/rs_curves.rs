//! Fuzzes Reeds-Shepp `distance` and `shortest_path` on arbitrary f64 poses and radii.
//!
//! Asserted for every input: no panic; a non-finite pose or a radius that is not finite and
//! positive is an `Err`; for finite input with ρ > 0 the answer is a finite, non-negative
//! length (or the documented out-of-range error), the same from both queries and from the
//! reversed query, never shorter than the straight line, and the path ends at the goal.
#![no_main]

use c2g_fuzz::Bytes;
use libfuzzer_sys::fuzz_target;
use rs_curves::{MAX_RANGE, Pose, ReedsShepp, RsError};

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let a = Pose { x: b.f64(), y: b.f64(), theta: b.f64() };
    let g = Pose { x: b.f64(), y: b.f64(), theta: b.f64() };
    let rho = b.f64();
    check(&a, &g, rho);
});

/// Whether a pose has only finite fields.
fn finite(p: &Pose) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()
}

fn check(a: &Pose, b: &Pose, rho: f64) {
    let rs = match ReedsShepp::new(rho) {
        Ok(rs) => rs,
        Err(e) => {
            assert!(!(rho.is_finite() && rho > 0.0), "valid rho {rho} rejected: {e}");
            assert!(matches!(e, RsError::InvalidRadius { .. }), "rho {rho}: wrong error {e:?}");
            return;
        }
    };
    assert!(rho.is_finite() && rho > 0.0, "invalid rho {rho} accepted");
    let d = rs.distance(a, b);
    let p = rs.shortest_path(a, b);
    if !(finite(a) && finite(b)) {
        assert!(
            matches!(d, Err(RsError::NonFinitePose { .. })),
            "{a:?} {b:?}: distance gave {d:?}"
        );
        assert!(matches!(p, Err(RsError::NonFinitePose { .. })), "{a:?} {b:?}: path gave {p:?}");
        return;
    }
    match (&d, &p) {
        (Err(RsError::OutOfRange { .. }), Err(RsError::OutOfRange { .. })) => {
            // The documented limit: the poses are more than MAX_RANGE radii apart (or the
            // frame change overflowed). Check that it is not claimed for close poses.
            let reach = a.distance(b) / rho;
            assert!(
                !(reach < MAX_RANGE * 0.5),
                "{a:?} -> {b:?} rho {rho}: out of range at {reach} radii"
            );
        }
        (Ok(d), Ok(p)) => check_path(&rs, a, b, *d, p),
        _ => panic!("{a:?} -> {b:?} rho {rho}: distance {d:?} but shortest_path {p:?}"),
    }
}

fn check_path(rs: &ReedsShepp, a: &Pose, b: &Pose, d: f64, p: &rs_curves::RsPath) {
    let rho = rs.rho();
    assert!(d.is_finite() && d >= 0.0, "{a:?} -> {b:?} rho {rho}: distance {d}");
    let len = p.length();
    assert!(len.is_finite() && len >= 0.0, "{a:?} -> {b:?} rho {rho}: path length {len}");
    let scale = 1.0 + d.max(len);
    assert!(
        (d - len).abs() <= 1e-9 * scale,
        "{a:?} -> {b:?} rho {rho}: distance {d} but path length {len} ({p})"
    );
    for s in p.segments() {
        assert!(s.length.is_finite(), "{a:?} -> {b:?} rho {rho}: segment {s:?}");
    }
    let euclid = a.distance(b);
    assert!(
        len >= euclid * (1.0 - 1e-9) - 1e-9 * scale,
        "{a:?} -> {b:?}: length {len} < straight line {euclid}"
    );
    // The reversed query has the same optimal length (drive the path backwards).
    if let Ok(back) = rs.distance(b, a) {
        assert!(
            (back - d).abs() <= 1e-9 * scale,
            "{a:?} -> {b:?} rho {rho}: {d} forward but {back} backward"
        );
    } else {
        panic!("{a:?} -> {b:?} rho {rho}: forward {d} but the reversed query failed");
    }
    // Where f64 still resolves the geometry, the path must end at the goal.
    let reach = (euclid / rho).max(1.0);
    let coords = a.x.abs().max(a.y.abs()).max(b.x.abs()).max(b.y.abs()) / rho;
    if reach < 1e6 && coords < 1e6 && rho > 1e-6 && rho < 1e6 {
        let end = p.end(a);
        let tol = 1e-7 * rho * (1.0 + reach + coords);
        let dtheta = rs_curves::normalize_angle(end.theta - b.theta).abs();
        assert!(
            end.distance(b) <= tol && dtheta <= 1e-7 * (1.0 + len / rho),
            "{a:?} -> {b:?} rho {rho}: path {p} ends at {end:?}"
        );
    }
}
