//! Exact 2-D primitives behind the collision checker: boxes, convex polygons, and curves
//! (line segments and circular arcs) with closed-set intersection and distance tests.
//!
//! Every test here is exact up to floating-point rounding: there is no sampling. Obstacles
//! are closed sets, so touching counts as intersecting.

use glam::DVec2;

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Aabb {
    /// Lower-left corner.
    pub min: DVec2,
    /// Upper-right corner.
    pub max: DVec2,
}

impl Aabb {
    /// The box holding exactly the given point.
    pub fn point(p: DVec2) -> Aabb {
        Aabb { min: p, max: p }
    }

    /// The smallest box holding both boxes.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// The smallest box holding this box and `p`.
    pub fn with(self, p: DVec2) -> Aabb {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }

    /// This box grown by `r` on every side.
    pub fn inflate(self, r: f64) -> Aabb {
        Aabb { min: self.min - DVec2::splat(r), max: self.max + DVec2::splat(r) }
    }

    /// Whether the two closed boxes share a point.
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x
            && o.min.x <= self.max.x
            && self.min.y <= o.max.y
            && o.min.y <= self.max.y
    }

    /// Whether this box lies inside the closed box `outer`.
    pub fn inside(&self, outer: &Aabb) -> bool {
        self.min.x >= outer.min.x
            && self.min.y >= outer.min.y
            && self.max.x <= outer.max.x
            && self.max.y <= outer.max.y
    }
}

/// The 2-D cross product (z component).
#[inline]
pub(crate) fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Distance from `p` to the closed segment `a`–`b`.
#[inline]
pub(crate) fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let dd = d.dot(d);
    let t = if dd > 0.0 { ((p - a).dot(d) / dd).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * t).distance(p)
}

/// Orientation of `c` relative to the directed line `a`→`b` (positive: left).
#[inline]
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    cross(b - a, c - a)
}

/// Whether the closed segments `a`–`b` and `c`–`d` share a point.
pub(crate) fn segments_intersect(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    if o1 * o2 > 0.0 || o3 * o4 > 0.0 {
        return false;
    }
    if o1 == 0.0 && o2 == 0.0 {
        // Collinear (or degenerate): overlap of the projections on the longer direction.
        let dir = if (b - a).length_squared() >= (d - c).length_squared() { b - a } else { d - c };
        if dir == DVec2::ZERO {
            return a == c;
        }
        let (p0, p1) = (a.dot(dir), b.dot(dir));
        let (q0, q1) = (c.dot(dir), d.dot(dir));
        return p0.min(p1) <= q0.max(q1) && q0.min(q1) <= p0.max(p1);
    }
    true
}

/// A convex polygon borrowed from somewhere: counter-clockwise vertices, outward unit
/// normals of the edges `v[i]`→`v[i+1]`, and offsets such that the inside is
/// `n[i]·p <= c[i]` for every `i`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PolyRef<'a> {
    pub v: &'a [DVec2],
    pub n: &'a [DVec2],
    pub c: &'a [f64],
    pub aabb: Aabb,
}

impl PolyRef<'_> {
    /// Whether the closed polygon holds `p`.
    #[inline]
    pub fn contains(&self, p: DVec2) -> bool {
        self.n.iter().zip(self.c).all(|(n, c)| n.dot(p) <= *c)
    }

    /// The edges as (start, end) pairs.
    #[inline]
    pub fn edges(&self) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
        let k = self.v.len();
        (0..k).map(move |i| (self.v[i], self.v[if i + 1 == k { 0 } else { i + 1 }]))
    }

    /// Whether `p` lies within distance `r` (≥ 0) of the closed polygon.
    #[inline]
    pub fn within(&self, p: DVec2, r: f64) -> bool {
        if !self.aabb.inflate(r).overlaps(&Aabb::point(p)) {
            return false;
        }
        let r2 = r * r;
        self.contains(p)
            || self.edges().any(|(a, b)| {
                let d = b - a;
                let dd = d.dot(d);
                let t = if dd > 0.0 { ((p - a).dot(d) / dd).clamp(0.0, 1.0) } else { 0.0 };
                (a + d * t).distance_squared(p) <= r2
            })
    }

    /// Whether the two closed convex polygons share a point (separating-axis test).
    pub fn overlaps(&self, o: &PolyRef<'_>) -> bool {
        if !self.aabb.overlaps(&o.aabb) {
            return false;
        }
        // An axis separates when one polygon lies strictly beyond the other's edge line.
        let separated = |a: &PolyRef<'_>, b: &PolyRef<'_>| {
            a.n.iter().zip(a.c).any(|(n, c)| b.v.iter().all(|p| n.dot(*p) > *c))
        };
        !(separated(self, o) || separated(o, self))
    }
}

/// An owned convex polygon in the layout of [`PolyRef`].
#[derive(Debug, Clone)]
pub(crate) struct ConvexPoly {
    v: Vec<DVec2>,
    n: Vec<DVec2>,
    c: Vec<f64>,
    aabb: Aabb,
}

impl ConvexPoly {
    /// Builds the polygon from counter-clockwise, strictly convex vertices (at least three,
    /// validated by the caller).
    pub fn new(v: Vec<DVec2>) -> ConvexPoly {
        let mut n = Vec::with_capacity(v.len());
        let mut c = Vec::with_capacity(v.len());
        let mut aabb = Aabb::point(v.first().copied().unwrap_or(DVec2::ZERO));
        let k = v.len();
        for i in 0..k {
            let (a, b) = (v[i], v[(i + 1) % k]);
            let e = b - a;
            let normal = DVec2::new(e.y, -e.x).normalize_or_zero();
            n.push(normal);
            c.push(normal.dot(a));
            aabb = aabb.with(a);
        }
        ConvexPoly { v, n, c, aabb }
    }

    /// A borrowed view.
    #[inline]
    pub fn as_ref(&self) -> PolyRef<'_> {
        PolyRef { v: &self.v, n: &self.n, c: &self.c, aabb: self.aabb }
    }
}

/// A convex quadrilateral on the stack (the car's rectangle at one pose).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Quad {
    v: [DVec2; 4],
    n: [DVec2; 4],
    c: [f64; 4],
    aabb: Aabb,
}

impl Quad {
    /// A rectangle from its counter-clockwise corners and its unit heading `u` (the
    /// direction of the first edge).
    pub fn rectangle(v: [DVec2; 4], u: DVec2) -> Quad {
        let w = u.perp();
        // Edges go along +u, +w, -u, -w; outward normals are those rotated clockwise.
        let n = [-w, u, w, -u];
        let c = [n[0].dot(v[0]), n[1].dot(v[1]), n[2].dot(v[2]), n[3].dot(v[3])];
        let aabb = Aabb::point(v[0]).with(v[1]).with(v[2]).with(v[3]);
        Quad { v, n, c, aabb }
    }

    /// The closed axis-aligned box as a polygon (normals and offsets exact).
    #[inline]
    pub fn aabb(b: &Aabb) -> Quad {
        let (lo, hi) = (b.min, b.max);
        Quad {
            v: [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)],
            n: [DVec2::NEG_Y, DVec2::X, DVec2::Y, DVec2::NEG_X],
            c: [-lo.y, hi.x, hi.y, -lo.x],
            aabb: *b,
        }
    }

    /// A borrowed view.
    #[inline]
    pub fn as_ref(&self) -> PolyRef<'_> {
        PolyRef { v: &self.v, n: &self.n, c: &self.c, aabb: self.aabb }
    }

    /// The corners, counter-clockwise.
    #[inline]
    pub fn corners(&self) -> &[DVec2; 4] {
        &self.v
    }
}

/// A circular arc of at most a quarter turn, stored counter-clockwise.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arc {
    /// Centre.
    pub c: DVec2,
    /// Radius (> 0).
    pub r: f64,
    /// Unit direction from the centre to the counter-clockwise first end.
    pub us: DVec2,
    /// Unit direction from the centre to the counter-clockwise last end.
    pub ue: DVec2,
}

impl Arc {
    /// Whether the direction `w` (any length) from the centre lies on the arc's angular
    /// range. Valid because the sweep is below π.
    #[inline]
    fn covers(&self, w: DVec2) -> bool {
        cross(self.us, w) >= 0.0 && cross(w, self.ue) >= 0.0
    }

    #[inline]
    fn start(&self) -> DVec2 {
        self.c + self.us * self.r
    }

    #[inline]
    fn end(&self) -> DVec2 {
        self.c + self.ue * self.r
    }

    fn aabb(&self) -> Aabb {
        let mut b = Aabb::point(self.start()).with(self.end());
        for d in [DVec2::X, DVec2::Y, DVec2::NEG_X, DVec2::NEG_Y] {
            if self.covers(d) {
                b = b.with(self.c + d * self.r);
            }
        }
        b
    }

    /// Distance from `p` to the arc.
    fn distance_to_point(&self, p: DVec2) -> f64 {
        let w = p - self.c;
        let len = w.length();
        if len <= 1e-300 {
            return self.r;
        }
        if self.covers(w) {
            (len - self.r).abs()
        } else {
            p.distance(self.start()).min(p.distance(self.end()))
        }
    }

    /// Whether the arc shares a point with the closed segment `a`–`b`.
    fn hits_segment(&self, a: DVec2, b: DVec2) -> bool {
        let d = b - a;
        let f = a - self.c;
        let dd = d.dot(d);
        if dd == 0.0 {
            return (f.length() - self.r).abs() <= 1e-12 * self.r.max(1.0) && self.covers(f);
        }
        let fd = f.dot(d);
        let ff = f.dot(f) - self.r * self.r;
        let disc = fd * fd - dd * ff;
        if disc < 0.0 {
            return false;
        }
        let sq = disc.sqrt();
        for t in [(-fd - sq) / dd, (-fd + sq) / dd] {
            if (0.0..=1.0).contains(&t) && self.covers(f + d * t) {
                return true;
            }
        }
        false
    }

    /// Distance from the arc to the closed segment `a`–`b` (zero when they meet).
    fn distance_to_segment(&self, a: DVec2, b: DVec2) -> f64 {
        if self.hits_segment(a, b) {
            return 0.0;
        }
        let mut best = point_segment_distance(self.start(), a, b)
            .min(point_segment_distance(self.end(), a, b))
            .min(self.distance_to_point(a))
            .min(self.distance_to_point(b));
        // An interior closest pair lies on the radius perpendicular to the segment.
        let n = (b - a).perp().normalize_or_zero();
        for w in [n, -n] {
            if w != DVec2::ZERO && self.covers(w) {
                best = best.min(point_segment_distance(self.c + w * self.r, a, b));
            }
        }
        best
    }
}

/// A piece of a swept path: a line segment or an arc of at most a quarter turn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Curve {
    /// The closed segment from `a` to `b` (a point when they are equal).
    Line { a: DVec2, b: DVec2 },
    /// A circular arc.
    Arc(Arc),
}

impl Curve {
    /// One end of the curve (the start for lines; either end for arcs).
    #[inline]
    pub fn some_point(&self) -> DVec2 {
        match self {
            Curve::Line { a, .. } => *a,
            Curve::Arc(arc) => arc.start(),
        }
    }

    /// The tight axis-aligned box of the curve.
    pub fn aabb(&self) -> Aabb {
        match self {
            Curve::Line { a, b } => Aabb::point(*a).with(*b),
            Curve::Arc(arc) => arc.aabb(),
        }
    }

    /// Distance from the curve to `p`.
    pub fn distance_to_point(&self, p: DVec2) -> f64 {
        match self {
            Curve::Line { a, b } => point_segment_distance(p, *a, *b),
            Curve::Arc(arc) => arc.distance_to_point(p),
        }
    }

    /// Whether the curve shares a point with the closed segment `a`–`b`.
    #[cfg(test)]
    fn hits_segment(&self, a: DVec2, b: DVec2) -> bool {
        match self {
            Curve::Line { a: p, b: q } => segments_intersect(*p, *q, a, b),
            Curve::Arc(arc) => arc.hits_segment(a, b),
        }
    }

    /// Distance from the curve to the closed segment `a`–`b`.
    fn distance_to_segment(&self, a: DVec2, b: DVec2) -> f64 {
        match self {
            Curve::Line { a: p, b: q } => {
                if segments_intersect(*p, *q, a, b) {
                    0.0
                } else {
                    point_segment_distance(*p, a, b)
                        .min(point_segment_distance(*q, a, b))
                        .min(point_segment_distance(a, *p, *q))
                        .min(point_segment_distance(b, *p, *q))
                }
            }
            Curve::Arc(arc) => arc.distance_to_segment(a, b),
        }
    }

    /// Whether the curve shares a point with the closed convex polygon.
    pub fn hits_poly(&self, poly: &PolyRef<'_>, aabb: &Aabb) -> bool {
        if !aabb.overlaps(&poly.aabb) {
            return false;
        }
        match self {
            Curve::Line { a, b } => {
                // Liang-Barsky clipping of the parameter interval against every half-plane.
                let d = *b - *a;
                let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
                for (n, c) in poly.n.iter().zip(poly.c) {
                    let num = c - n.dot(*a);
                    let den = n.dot(d);
                    if den == 0.0 {
                        if num < 0.0 {
                            return false;
                        }
                    } else if den > 0.0 {
                        t1 = t1.min(num / den);
                    } else {
                        t0 = t0.max(num / den);
                    }
                    if t0 > t1 {
                        return false;
                    }
                }
                true
            }
            Curve::Arc(arc) => {
                // A connected curve meets a convex set iff one end is inside or it crosses
                // the boundary.
                poly.contains(arc.start()) || poly.edges().any(|(p, q)| arc.hits_segment(p, q))
            }
        }
    }

    /// Whether the curve comes within `r` (≥ 0) of the closed convex polygon.
    pub fn near_poly(&self, poly: &PolyRef<'_>, aabb: &Aabb, r: f64) -> bool {
        if r == 0.0 {
            return self.hits_poly(poly, aabb);
        }
        if !aabb.inflate(r).overlaps(&poly.aabb) {
            return false;
        }
        poly.contains(self.some_point())
            || poly.edges().any(|(p, q)| self.distance_to_segment(p, q) <= r)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn unit_square() -> ConvexPoly {
        ConvexPoly::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ])
    }

    /// Appends to `out` the pieces of the curve traced by `p` rotating by `sweep` radians
    /// (counter-clockwise positive) about `centre`: arcs of at most a quarter turn, or a single
    /// point when `p` sits on the centre.
    fn push_rotation(out: &mut Vec<Curve>, centre: DVec2, p: DVec2, sweep: f64) {
        let w = p - centre;
        let r = w.length();
        if r <= 1e-12 * centre.length().max(1.0) || sweep == 0.0 {
            out.push(Curve::Line { a: p, b: p });
            return;
        }
        let u0 = w / r;
        // Store counter-clockwise: a clockwise sweep starts from its far end.
        let (start, total) = if sweep >= 0.0 {
            (u0, sweep)
        } else {
            let (s, c) = sweep.sin_cos();
            (DVec2::new(c * u0.x - s * u0.y, s * u0.x + c * u0.y), -sweep)
        };
        let pieces = (total / FRAC_PI_2).ceil().max(1.0);
        let step = total / pieces;
        let pieces = pieces as usize;
        let mut us = start;
        for k in 1..=pieces {
            let (s, c) = (step * k as f64).sin_cos();
            let ue = DVec2::new(c * start.x - s * start.y, s * start.x + c * start.y);
            out.push(Curve::Arc(Arc { c: centre, r, us, ue }));
            us = ue;
        }
    }

    fn arc_pieces(centre: DVec2, p: DVec2, sweep: f64) -> Vec<Curve> {
        let mut v = Vec::new();
        push_rotation(&mut v, centre, p, sweep);
        v
    }

    #[test]
    fn line_against_square_corner() {
        let sq = unit_square();
        let sq = sq.as_ref();
        // A diagonal line x + y = 2 + δ passes the corner (1, 1) on the outside.
        for (delta, hit) in [(1e-3, false), (0.0, true), (-1e-3, true)] {
            let c =
                Curve::Line { a: DVec2::new(2.0 + delta, 0.0), b: DVec2::new(0.0, 2.0 + delta) };
            assert_eq!(c.hits_poly(&sq, &c.aabb()), hit, "delta {delta}");
        }
    }

    #[test]
    fn arc_against_square_corner() {
        let sq = unit_square();
        let sq = sq.as_ref();
        // A circle about (2, 2) of radius √2 - δ stays clear of the corner (1, 1) when δ > 0.
        for (delta, hit) in [(1e-3, false), (-1e-3, true)] {
            let r = 2f64.sqrt() - delta;
            let pieces =
                arc_pieces(DVec2::new(2.0, 2.0), DVec2::new(2.0 + r, 2.0), std::f64::consts::TAU);
            assert_eq!(pieces.len(), 4);
            let any = pieces.iter().any(|c| c.hits_poly(&sq, &c.aabb()));
            assert_eq!(any, hit, "delta {delta}");
        }
    }

    #[test]
    fn arc_aabb_is_tight() {
        let pieces = arc_pieces(DVec2::ZERO, DVec2::new(1.0, 0.0), -std::f64::consts::PI);
        let b = pieces.iter().map(Curve::aabb).reduce(Aabb::union).unwrap();
        assert!((b.min - DVec2::new(-1.0, -1.0)).length() < 1e-12);
        assert!((b.max - DVec2::new(1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn arc_segment_distance_matches_dense_samples() {
        let arc = arc_pieces(DVec2::new(0.3, -0.2), DVec2::new(1.5, 0.1), 1.2);
        let (a, b) = (DVec2::new(2.0, -1.0), DVec2::new(3.0, 2.5));
        let exact = arc.iter().map(|c| c.distance_to_segment(a, b)).fold(f64::INFINITY, f64::min);
        let w0 = DVec2::new(1.2, 0.3);
        let mut dense = f64::INFINITY;
        for i in 0..=20000 {
            let t = 1.2 * i as f64 / 20000.0;
            let (s, c) = t.sin_cos();
            let p = DVec2::new(0.3, -0.2) + DVec2::new(c * w0.x - s * w0.y, s * w0.x + c * w0.y);
            dense = dense.min(point_segment_distance(p, a, b));
        }
        assert!((exact - dense).abs() < 1e-6, "exact {exact} dense {dense}");
    }

    #[test]
    fn touching_segments_intersect() {
        let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0));
        assert!(segments_intersect(a, b, DVec2::new(1.0, 0.0), DVec2::new(2.0, 5.0)));
        assert!(segments_intersect(a, b, DVec2::new(0.5, 0.0), DVec2::new(3.0, 0.0)));
        assert!(!segments_intersect(a, b, DVec2::new(1.5, 0.0), DVec2::new(3.0, 0.0)));
        let c = Curve::Line { a, b };
        assert!(!c.hits_segment(DVec2::new(0.5, 1e-3), DVec2::new(0.7, 1.0)));
    }

    #[test]
    fn polygon_overlap_is_closed() {
        let sq = unit_square();
        let u = DVec2::X;
        let touching = Quad::rectangle(
            [
                DVec2::new(1.0, 0.2),
                DVec2::new(2.0, 0.2),
                DVec2::new(2.0, 0.4),
                DVec2::new(1.0, 0.4),
            ],
            u,
        );
        assert!(sq.as_ref().overlaps(&touching.as_ref()));
        let apart = Quad::rectangle(
            [
                DVec2::new(1.001, 0.2),
                DVec2::new(2.0, 0.2),
                DVec2::new(2.0, 0.4),
                DVec2::new(1.001, 0.4),
            ],
            u,
        );
        assert!(!sq.as_ref().overlaps(&apart.as_ref()));
    }
}
