//! Exact collision checks of poses, arcs and Reeds-Shepp paths against a workspace.
//!
//! Nothing here samples. A motion of constant curvature moves every point of the car along
//! a line segment (straight) or a circular arc about the instantaneous centre of rotation,
//! and moves every obstacle point, seen from the car, along the reverse motion. The checks:
//!
//! - point robot: the reference point's segment or arc against every polygon edge and every
//!   circle, analytically, plus containment and the bounds;
//! - disc robot: the same curve against the obstacles grown by the radius (exact curve–edge
//!   distances and curve–centre distances), and the bounds shrunk by the radius;
//! - rectangle robot: each corner's curve against every obstacle, each polygon vertex's
//!   relative curve against the rectangle at the start pose, and each circle centre's relative
//!   curve against that rectangle grown by the radius. Two convex sets that start apart first
//!   touch at a vertex of one lying on the other (or, for a circle, when its centre comes
//!   within its radius), so these tests together are exact, not a bound.
//!
//! Non-convex polygons are split into convex pieces once, and a map's blocked cells are
//! merged into rectangles once ([`crate::GridMap`]); each piece is a convex obstacle here,
//! and touching the union means touching a piece, so the checks stay exact.
//!
//! Candidate obstacles come from a uniform grid over the bounds; each motion is cut into
//! pieces of at most a quarter turn so that every piece has a tight bounding box.

use glam::DVec2;
use rand::Rng;
use rs_curves::{Pose, RsPath, Segment};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::bounds::Bounds;
use crate::error::WorldError;
use crate::footprint::Footprint;
use crate::geom::{Aabb, Arc, ConvexPoly, Curve, PolyRef, Quad};
use crate::obstacle::Obstacle;
use crate::workspace::Workspace;

/// An obstacle in checking form.
#[derive(Debug, Clone)]
enum Shape {
    Poly(ConvexPoly),
    /// An axis-aligned rectangle (a map's merged cells), kept as its box: its polygon form is
    /// built on the stack when a test needs it.
    Rect(Aabb),
    Circle {
        c: DVec2,
        r: f64,
    },
}

/// A uniform grid over the bounds; each cell lists the shapes whose (grown) boxes touch it.
#[derive(Debug, Clone)]
struct Grid {
    origin: DVec2,
    inv: DVec2,
    nx: usize,
    ny: usize,
    /// `start[i]..start[i + 1]` indexes `items` for cell `i = iy * nx + ix`.
    start: Vec<u32>,
    items: Vec<u32>,
    /// The lowest cell `(ix, iy)` each shape is listed in, to visit it once per query.
    first: Vec<(usize, usize)>,
    /// Each shape's (grown) bounding box, to skip far candidates before any exact test.
    boxes: Vec<Aabb>,
}

/// Cells per axis at most for up to 1024 obstacles; more obstacles (a map's rectangles) get
/// up to two cells per axis per √n, at most [`MAX_CELLS_MANY`].
const MAX_CELLS: usize = 64;
const MAX_CELLS_MANY: usize = 1024;

impl Grid {
    fn new(region: Aabb, boxes: &[Aabb]) -> Grid {
        let size = (region.max - region.min).max(DVec2::splat(f64::MIN_POSITIVE));
        let side = size.max_element();
        let max_cells =
            ((2.0 * (boxes.len() as f64).sqrt()) as usize).clamp(MAX_CELLS, MAX_CELLS_MANY);
        let mut extents: Vec<f64> = boxes.iter().map(|b| (b.max - b.min).max_element()).collect();
        extents.sort_by(f64::total_cmp);
        // Cells about the size of a typical obstacle keep both the lists and the walks short.
        let h = extents
            .get(extents.len() / 2)
            .copied()
            .unwrap_or(side)
            .max(side / max_cells as f64)
            .min(side);
        let nx = ((size.x / h).ceil() as usize).clamp(1, max_cells);
        let ny = ((size.y / h).ceil() as usize).clamp(1, max_cells);
        let mut grid = Grid {
            origin: region.min,
            inv: DVec2::new(nx as f64 / size.x, ny as f64 / size.y),
            nx,
            ny,
            start: Vec::new(),
            items: Vec::new(),
            first: Vec::with_capacity(boxes.len()),
            boxes: boxes.to_vec(),
        };
        // Two passes (count, then fill) keep it to two flat arrays however many cells.
        let mut count = vec![0u32; nx * ny + 1];
        for b in boxes {
            let (x0, x1, y0, y1) = grid.range(b);
            grid.first.push((x0, y0));
            for iy in y0..=y1 {
                for c in &mut count[iy * nx + x0..=iy * nx + x1] {
                    *c += 1;
                }
            }
        }
        let mut start = Vec::with_capacity(nx * ny + 1);
        let mut total = 0u32;
        for c in &count[..nx * ny] {
            start.push(total);
            total += c;
        }
        start.push(total);
        let mut fill = start.clone();
        let mut items = vec![0u32; total as usize];
        for (k, b) in boxes.iter().enumerate() {
            let (x0, x1, y0, y1) = grid.range(b);
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    let slot = &mut fill[iy * nx + ix];
                    items[*slot as usize] = k as u32;
                    *slot += 1;
                }
            }
        }
        grid.start = start;
        grid.items = items;
        grid
    }

    #[inline]
    fn ix(&self, x: f64) -> usize {
        // Saturating float-to-int casts send NaN and negatives to 0.
        (((x - self.origin.x) * self.inv.x) as usize).min(self.nx - 1)
    }

    #[inline]
    fn iy(&self, y: f64) -> usize {
        (((y - self.origin.y) * self.inv.y) as usize).min(self.ny - 1)
    }

    #[inline]
    fn range(&self, b: &Aabb) -> (usize, usize, usize, usize) {
        (self.ix(b.min.x), self.ix(b.max.x), self.iy(b.min.y), self.iy(b.max.y))
    }

    #[inline]
    fn cell(&self, ix: usize, iy: usize) -> &[u32] {
        let i = iy * self.nx + ix;
        &self.items[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Calls `hit` once for every shape listed in a cell that `b` touches; stops and returns
    /// `true` at the first call that does.
    #[inline]
    fn any(&self, b: &Aabb, mut hit: impl FnMut(usize) -> bool) -> bool {
        let (x0, x1, y0, y1) = self.range(b);
        if x0 == x1 && y0 == y1 {
            return self
                .cell(x0, y0)
                .iter()
                .any(|&k| self.boxes[k as usize].overlaps(b) && hit(k as usize));
        }
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                for &k in self.cell(ix, iy) {
                    let (fx, fy) = self.first[k as usize];
                    if fx.max(x0) == ix
                        && fy.max(y0) == iy
                        && self.boxes[k as usize].overlaps(b)
                        && hit(k as usize)
                    {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// The footprint in checking form.
#[derive(Debug, Clone, Copy)]
enum Robot {
    Point,
    Disc(f64),
    Rect(Footprint),
}

/// How every point moves during one piece of a motion (at most a quarter turn).
#[derive(Debug, Clone, Copy)]
enum Motion {
    /// Translation by `d`.
    Shift(DVec2),
    /// Rotation about `c` by the angle whose cosine and sine are `cs`, `sn`.
    Turn { c: DVec2, cs: f64, sn: f64, ccw: bool },
}

impl Motion {
    /// The curve a world point traces.
    #[inline]
    fn trace(&self, p: DVec2) -> Curve {
        match *self {
            Motion::Shift(d) => Curve::Line { a: p, b: p + d },
            Motion::Turn { c, cs, sn, ccw } => turn(c, p, cs, sn, ccw),
        }
    }

    /// The curve an obstacle point traces as seen from the car (the inverse motion).
    #[inline]
    fn trace_relative(&self, p: DVec2) -> Curve {
        match *self {
            Motion::Shift(d) => Curve::Line { a: p, b: p - d },
            Motion::Turn { c, cs, sn, ccw } => turn(c, p, cs, -sn, !ccw),
        }
    }
}

/// `v` rotated by the angle whose cosine and sine are `cs` and `sn`.
#[inline]
fn rotate(v: DVec2, cs: f64, sn: f64) -> DVec2 {
    DVec2::new(cs * v.x - sn * v.y, sn * v.x + cs * v.y)
}

/// The car's rectangle with its reference point at `p` and unit heading `u`.
#[inline]
fn rect_quad(fp: &Footprint, p: DVec2, u: DVec2) -> Quad {
    Quad::rectangle(fp.corners_at(p, u), u)
}

#[inline]
fn turn(c: DVec2, p: DVec2, cs: f64, sn: f64, ccw: bool) -> Curve {
    let w = p - c;
    let r = w.length();
    if r <= 1e-12 * c.length().max(1.0) {
        return Curve::Line { a: p, b: p };
    }
    let u0 = w / r;
    let u1 = DVec2::new(cs * u0.x - sn * u0.y, sn * u0.x + cs * u0.y);
    let (us, ue) = if ccw { (u0, u1) } else { (u1, u0) };
    Curve::Arc(Arc { c, r, us, ue })
}

/// Exact collision checks for one workspace, car footprint and turning radius.
///
/// Built once per workspace and shared by reference across threads (it is `Send + Sync`
/// and holds no interior mutability). Obstacles are closed (touching is a collision); the
/// bounds are closed too (a footprint touching the bounds from inside is free).
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    bounds: Bounds,
    /// The closed box the reference point's curve must stay in (bounds shrunk by a disc's
    /// radius; the bounds themselves otherwise).
    inner: Aabb,
    robot: Robot,
    footprint: Footprint,
    rho: f64,
    shapes: Vec<Shape>,
    grid: Grid,
}

/// Curvature times length below which a motion is treated as straight: its arc then
/// deviates from the checked segment by under 1e-9 of its length.
const STRAIGHT: f64 = 1e-9;

impl CollisionChecker {
    /// Builds the checker; fails when the workspace does not validate or `rho` is not finite
    /// and positive.
    pub fn new(workspace: &Workspace, rho: f64) -> Result<CollisionChecker, WorldError> {
        workspace.validate()?;
        WorldError::positive(|| "rho".into(), rho)?;
        let b = workspace.bounds;
        let outer = Aabb { min: DVec2::new(b.xmin, b.ymin), max: DVec2::new(b.xmax, b.ymax) };
        let (robot, pad) = match workspace.robot {
            Footprint::Point => (Robot::Point, 0.0),
            Footprint::Disc { radius } => (Robot::Disc(radius), radius),
            r @ Footprint::Rectangle { .. } => (Robot::Rect(r), 0.0),
        };
        let inner = Aabb { min: outer.min + DVec2::splat(pad), max: outer.max - DVec2::splat(pad) };
        let mut shapes = Vec::with_capacity(workspace.obstacles.len());
        let mut boxes = Vec::with_capacity(workspace.obstacles.len());
        for o in &workspace.obstacles {
            match o {
                Obstacle::Circle { center, radius } => {
                    let c = DVec2::from(*center);
                    shapes.push(Shape::Circle { c, r: *radius });
                    boxes.push(Aabb { min: c - *radius, max: c + *radius }.inflate(pad));
                }
                Obstacle::Grid(map) => {
                    for (min, max) in map.rectangles() {
                        let b = Aabb { min, max };
                        shapes.push(Shape::Rect(b));
                        boxes.push(b.inflate(pad));
                    }
                }
                _ => {
                    for piece in o.convex_pieces_unchecked() {
                        let poly = ConvexPoly::new(piece);
                        boxes.push(poly.as_ref().aabb.inflate(pad));
                        shapes.push(Shape::Poly(poly));
                    }
                }
            }
        }
        let grid = Grid::new(outer, &boxes);
        Ok(CollisionChecker {
            bounds: b,
            inner,
            robot,
            footprint: workspace.robot,
            rho,
            shapes,
            grid,
        })
    }

    /// The turning radius the checker was built with (used by [`Self::segments_free`]).
    #[must_use]
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The workspace bounds.
    #[must_use]
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// The car's footprint.
    #[must_use]
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// Whether the footprint at `pose` lies inside the bounds and touches no obstacle.
    /// Non-finite poses are never free.
    #[must_use]
    pub fn pose_free(&self, pose: &Pose) -> bool {
        let p = DVec2::new(pose.x, pose.y);
        match self.robot {
            Robot::Point => {
                if !(Aabb::point(p).inside(&self.inner)) {
                    return false;
                }
                let cell = self.grid.cell(self.grid.ix(p.x), self.grid.iy(p.y));
                !cell.iter().any(|&k| match &self.shapes[k as usize] {
                    Shape::Poly(poly) => poly.as_ref().contains(p),
                    Shape::Rect(b) => b.overlaps(&Aabb::point(p)),
                    Shape::Circle { c, r } => c.distance_squared(p) <= r * r,
                })
            }
            Robot::Disc(rr) => {
                if !(Aabb::point(p).inside(&self.inner)) {
                    return false;
                }
                let cell = self.grid.cell(self.grid.ix(p.x), self.grid.iy(p.y));
                !cell.iter().any(|&k| match &self.shapes[k as usize] {
                    Shape::Poly(poly) => poly.as_ref().within(p, rr),
                    Shape::Rect(b) => Quad::aabb(b).as_ref().within(p, rr),
                    Shape::Circle { c, r } => c.distance_squared(p) <= (r + rr) * (r + rr),
                })
            }
            Robot::Rect(fp) => {
                if !pose.theta.is_finite() {
                    return false;
                }
                let (s, c) = pose.theta.sin_cos();
                let quad = rect_quad(&fp, p, DVec2::new(c, s));
                if !quad.as_ref().aabb.inside(&self.inner) {
                    return false;
                }
                let q = quad.as_ref();
                !self.grid.any(&q.aabb, |k| match &self.shapes[k] {
                    Shape::Poly(poly) => q.overlaps(&poly.as_ref()),
                    Shape::Rect(b) => q.overlaps(&Quad::aabb(b).as_ref()),
                    Shape::Circle { c, r } => q.within(*c, *r),
                })
            }
        }
    }

    /// Whether driving `signed_length` metres from `pose` at constant signed `curvature`
    /// (1/m, left positive; negative lengths reverse) keeps the whole footprint free over the
    /// entire continuous motion, start and end included. Exact: no sampling, no clipped
    /// corners. Non-finite input is never free.
    #[must_use]
    pub fn arc_free(&self, pose: &Pose, curvature: f64, signed_length: f64) -> bool {
        if !(curvature.is_finite() && signed_length.is_finite() && self.pose_free(pose)) {
            return false;
        }
        let (s, c) = pose.theta.sin_cos();
        self.sweep(DVec2::new(pose.x, pose.y), DVec2::new(c, s), curvature, signed_length).is_some()
    }

    /// [`Self::arc_free`] of a straight motion (curvature 0) from a pose already known to
    /// be free, with the heading given as its `(sin, cos)`, the values `arc_free` takes
    /// from `pose.theta.sin_cos()`: the same answer without checking the start again.
    pub(crate) fn straight_free_from_free(&self, x: f64, y: f64, sc: (f64, f64), len: f64) -> bool {
        if !len.is_finite() {
            return false;
        }
        let (s, c) = sc;
        self.sweep(DVec2::new(x, y), DVec2::new(c, s), 0.0, len).is_some()
    }

    /// [`Self::straight_free_from_free`] of several straight motions from one free point
    /// at once, where that is cheap: for a point or disc robot, when no obstacle's grown
    /// box meets the box around all the motions, each is free exactly where its segment
    /// stays inside the bounds, and bit `e` of the answer says so for `fan[e]` (heading's
    /// `(sin, cos)`, length). `None` where an obstacle is near (or for a rectangle): then
    /// each motion needs its own check. Each motion's segment and box are computed as its
    /// own check computes them, and a box inside the whole one meets no obstacle box that
    /// the whole one does not, so the answer is the same.
    pub(crate) fn straight_fan_clear(
        &self,
        x: f64,
        y: f64,
        fan: &[((f64, f64), f64)],
    ) -> Option<u16> {
        if matches!(self.robot, Robot::Rect(_)) || fan.len() > 16 {
            return None;
        }
        let p = DVec2::new(x, y);
        let mut whole = Aabb::point(p);
        let mut inside = 0u16;
        for (e, &((s, c), len)) in fan.iter().enumerate() {
            if !len.is_finite() || len <= 0.0 {
                return None;
            }
            let b = Motion::Shift(DVec2::new(c, s) * len).trace(p).aabb();
            if b.inside(&self.inner) {
                inside |= 1 << e;
            }
            whole = whole.union(b);
        }
        (!self.grid.any(&whole, |_| true)).then_some(inside)
    }

    /// Whether the Reeds-Shepp `path` driven from `start` stays free throughout: each
    /// segment is an exact arc of curvature `kind.curvature(path.rho())`.
    #[must_use]
    pub fn path_free(&self, start: &Pose, path: &RsPath) -> bool {
        self.segments_free_with(start, path.segments(), path.rho())
    }

    /// Like [`Self::path_free`] for bare segments, turned with the checker's own ρ.
    #[must_use]
    pub fn segments_free(&self, start: &Pose, segments: &[Segment]) -> bool {
        self.segments_free_with(start, segments, self.rho)
    }

    fn segments_free_with(&self, start: &Pose, segments: &[Segment], rho: f64) -> bool {
        if !(rho.is_finite() && rho > 0.0 && self.pose_free(start)) {
            return false;
        }
        let (s, c) = start.theta.sin_cos();
        let mut state = (DVec2::new(start.x, start.y), DVec2::new(c, s));
        for seg in segments {
            if !seg.length.is_finite() {
                return false;
            }
            match self.sweep(state.0, state.1, seg.kind.curvature(rho), seg.length) {
                Some(next) => state = next,
                None => return false,
            }
        }
        true
    }

    /// The motion check without the start pose (known free): the reference point at `p`
    /// with unit heading `u` drives `length` at `curvature`. Returns the end state when the
    /// motion is free. The end state is the exact kinematics of
    /// [`rs_curves::advance`], carried as vectors so that no piece needs a trigonometric call.
    fn sweep(
        &self,
        mut p: DVec2,
        mut u: DVec2,
        curvature: f64,
        length: f64,
    ) -> Option<(DVec2, DVec2)> {
        if length == 0.0 {
            return Some((p, u));
        }
        let turn = curvature * length;
        if turn.abs() < STRAIGHT {
            let d = u * length;
            // The arc's end, to second order in the (tiny) turn, as `advance` computes it.
            let end = p + d + u.perp() * (0.5 * turn * length);
            let (sn, cs) = turn.sin_cos();
            return self.piece_free(p, u, Motion::Shift(d)).then(|| (end, rotate(u, cs, sn)));
        }
        // A turn of a full revolution or more visits every pose of one revolution: check
        // one, then land where the whole turn ends.
        let sweep = if turn.abs() >= TAU { TAU.copysign(turn) } else { turn };
        // Cut into pieces of at most a quarter turn, each a single arc per moving point.
        let pieces = (sweep.abs() / FRAC_PI_2).ceil().clamp(1.0, 4.0) as usize;
        let phi = sweep / pieces as f64;
        let (sn, cs) = phi.sin_cos();
        let centre = p + u.perp() / curvature;
        let motion = Motion::Turn { c: centre, cs, sn, ccw: phi > 0.0 };
        let (p0, u0) = (p, u);
        for _ in 0..pieces {
            if !self.piece_free(p, u, motion) {
                return None;
            }
            p = centre + rotate(p - centre, cs, sn);
            u = rotate(u, cs, sn);
        }
        if sweep != turn {
            let (sn, cs) = turn.sin_cos();
            return Some((centre + rotate(p0 - centre, cs, sn), rotate(u0, cs, sn)));
        }
        Some((p, u))
    }

    /// One piece of motion (at most a quarter turn) from a free state.
    fn piece_free(&self, p: DVec2, u: DVec2, motion: Motion) -> bool {
        match self.robot {
            Robot::Point | Robot::Disc(_) => {
                let rr = if let Robot::Disc(r) = self.robot { r } else { 0.0 };
                let curve = motion.trace(p);
                let b = curve.aabb();
                if !b.inside(&self.inner) {
                    return false;
                }
                !self.grid.any(&b, |k| match &self.shapes[k] {
                    Shape::Poly(poly) => curve.near_poly(&poly.as_ref(), &b, rr),
                    Shape::Rect(r) => curve.near_poly(&Quad::aabb(r).as_ref(), &b, rr),
                    Shape::Circle { c, r } => curve.distance_to_point(*c) <= r + rr,
                })
            }
            Robot::Rect(fp) => {
                let quad = rect_quad(&fp, p, u);
                let q = quad.as_ref();
                let corners = quad.corners().map(|c| motion.trace(c));
                let boxes = corners.map(|c| c.aabb());
                let swept = boxes[0].union(boxes[1]).union(boxes[2]).union(boxes[3]);
                if !swept.inside(&self.inner) {
                    return false;
                }
                let against = |poly: PolyRef<'_>| {
                    corners.iter().zip(&boxes).any(|(c, b)| c.hits_poly(&poly, b))
                        || poly.v.iter().any(|v| {
                            let rel = motion.trace_relative(*v);
                            rel.hits_poly(&q, &rel.aabb())
                        })
                };
                !self.grid.any(&swept, |k| match &self.shapes[k] {
                    Shape::Poly(poly) => against(poly.as_ref()),
                    Shape::Rect(r) => against(Quad::aabb(r).as_ref()),
                    Shape::Circle { c, r } => {
                        let rel = motion.trace_relative(*c);
                        rel.near_poly(&q, &rel.aabb(), *r)
                    }
                })
            }
        }
    }

    /// A pose drawn uniformly from bounds × (-π, π] that [`Self::pose_free`] accepts, or
    /// `None` after `max_tries` rejected draws.
    pub fn sample_free(&self, rng: &mut impl Rng, max_tries: usize) -> Option<Pose> {
        let b = &self.bounds;
        for _ in 0..max_tries {
            let x = b.xmin + rng.random::<f64>() * b.width();
            let y = b.ymin + rng.random::<f64>() * b.height();
            let theta = PI - rng.random::<f64>() * 2.0 * PI;
            let pose = Pose::new(x, y, theta);
            if self.pose_free(&pose) {
                return Some(pose);
            }
        }
        None
    }
}
