//! Fuzzes Reeds-Shepp `distance` and `shortest_path` on arbitrary f64 poses and radii.
//!
//! Asserted for every input: no panic; a non-finite pose or a radius that is not finite and
//! positive (or so extreme that its reciprocal or a few turns overflow) is an `Err`; for finite input with ρ > 0 the answer is a finite, non-negative
//! length (or the documented out-of-range error), the same from both queries and from the
//! reversed query, never shorter than the straight line, and the path ends at the goal; the
//! batched `distances` agrees with `distance` bit for bit.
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
    // A valid radius is finite and positive, with a finite reciprocal (not subnormal) and
    // room for a few turns' length in metres.
    let valid = rho.is_finite() && rho > 0.0 && (1.0 / rho).is_finite() && (rho * 64.0).is_finite();
    let rs = match ReedsShepp::new(rho) {
        Ok(rs) => rs,
        Err(e) => {
            assert!(!valid, "valid rho {rho} rejected: {e}");
            assert!(matches!(e, RsError::InvalidRadius { .. }), "rho {rho}: wrong error {e:?}");
            return;
        }
    };
    assert!(valid, "invalid rho {rho} accepted");
    // The batched query (four pairs: one vector where the CPU has AVX2) gives each pair's
    // `distance` bit for bit, NaN where `distance` fails.
    let pairs = [(*a, *b), (*b, *a), (*a, *a), (*b, *b)];
    let mut out = [0.0; 4];
    let _ = rs.distances(&pairs, &mut out);
    for ((p, q), got) in pairs.iter().zip(out) {
        match rs.distance(p, q) {
            Ok(one) => assert_eq!(got.to_bits(), one.to_bits(), "{p:?} -> {q:?} rho {rho}"),
            Err(e) => assert!(got.is_nan(), "{p:?} -> {q:?} rho {rho}: {e} but batched {got}"),
        }
    }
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
        // Known limit: where the length or the poses along the path exceed f64 (positions
        // near ±1.8e308, or a radius near 1e306 on top of a huge distance), the answer
        // overflows to infinity. The length must still never be NaN.
        (Ok(d), Ok(p)) if !extent(a, b, rho).is_finite() => {
            assert!(!d.is_nan() && !p.length().is_nan(), "{a:?} -> {b:?} rho {rho}: NaN length");
        }
        (Ok(d), Ok(p)) => check_path(&rs, a, b, *d, p),
        _ => panic!("{a:?} -> {b:?} rho {rho}: distance {d:?} but shortest_path {p:?}"),
    }
}

/// How far from the origin the path may reach, in metres: positions, distance and a few
/// turns. Infinite when f64 cannot hold the path.
fn extent(a: &Pose, b: &Pose, rho: f64) -> f64 {
    a.x.abs().max(a.y.abs()).max(b.x.abs()).max(b.y.abs()) + a.distance(b) + 64.0 * rho
}

/// The scale, in metres, that f64 resolves a query to: the turning radius, the coordinates
/// and the length (the solver works in units of ρ relative to the start, so its rounding is
/// relative to that scale: a centimetre offset is lost under a radius of 1e15 m).
fn scale(a: &Pose, b: &Pose, rho: f64, len: f64) -> f64 {
    rho + a.x.abs().max(a.y.abs()).max(b.x.abs()).max(b.y.abs()) + len
}

fn check_path(rs: &ReedsShepp, a: &Pose, b: &Pose, d: f64, p: &rs_curves::RsPath) {
    let rho = rs.rho();
    let q = format!("{a:?} -> {b:?} rho {rho:e}");
    assert!(d.is_finite() && d >= 0.0, "{q}: distance {d}");
    let len = p.length();
    assert!(len.is_finite() && len >= 0.0, "{q}: path length {len}");
    for s in p.segments() {
        assert!(s.length.is_finite(), "{q}: segment {s:?}");
    }
    let scale = scale(a, b, rho, d.max(len));
    // Relative to the scale, with an absolute floor where the values reach the subnormal
    // range (below 2.2e-308 f64 keeps fewer digits).
    let tol = 1e-9 * scale + 1e-290;
    assert!((d - len).abs() <= tol, "{q}: distance {d} but path length {len} ({p})");
    let euclid = a.distance(b);
    assert!(len >= euclid - tol, "{q}: length {len} < straight line {euclid}");
    // The reversed query has the same optimal length (drive the path backwards); near the
    // range limit one direction may be in range and the other not.
    let reach = euclid / rho;
    match rs.distance(b, a) {
        Ok(back) => assert!((back - d).abs() <= tol, "{q}: {d} forward but {back} backward"),
        Err(RsError::OutOfRange { .. }) if reach > 0.5 * MAX_RANGE => {}
        Err(e) => panic!("{q}: forward {d} but the reversed query failed: {e}"),
    }
    // The path ends on the goal, to the resolution of the scale.
    let end = p.end(a);
    assert!(
        end.x.is_finite() && end.y.is_finite() && end.theta.is_finite(),
        "{q}: path {p} ends at {end:?}"
    );
    // Headings may be huge (1e300): compare them after each is wrapped on its own.
    let dtheta = rs_curves::normalize_angle(
        rs_curves::normalize_angle(end.theta) - rs_curves::normalize_angle(b.theta),
    )
    .abs();
    assert!(
        end.distance(b) <= 1e-7 * scale + 1e-290 && dtheta <= 1e-7 * (1.0 + len / rho),
        "{q}: path {p} ends at {end:?}"
    );
}
