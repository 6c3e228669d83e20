//! A uniform grid over (x, y) that answers exact k-nearest and radius queries in the
//! Reeds-Shepp metric without a linear scan.
//!
//! The Reeds-Shepp length between two poses is bounded below by cheap quantities (see
//! [`rs_lower_bound`]): the Euclidean distance, `ρ·|Δθ|`, and the length needed to shift
//! sideways relative to either heading. The grid visits cells in
//! rings of growing Chebyshev radius, keeps only entries whose lower bound can still beat
//! the current k-th best, evaluates the exact metric on those in order of their lower
//! bound, and stops once a whole ring lies beyond the k-th best. The answer is therefore
//! exactly what a linear scan would return.

use rs_curves::Pose;
use std::f64::consts::PI;

/// Cells hold this many entries on average before the grid is refined.
const MAX_MEAN_OCCUPANCY: usize = 6;
/// The grid is never refined into more cells than this.
const MAX_CELLS: usize = 1 << 20;

/// One indexed pose (with its heading's sine and cosine) and the caller's identifier.
#[derive(Debug, Clone, Copy)]
struct Entry {
    x: f64,
    y: f64,
    theta: f64,
    sin: f64,
    cos: f64,
    id: u32,
}

impl Entry {
    fn new(pose: &Pose, id: u32) -> Entry {
        let (sin, cos) = pose.theta.sin_cos();
        Entry { x: pose.x, y: pose.y, theta: pose.theta, sin, cos, id }
    }

    fn pose(&self) -> Pose {
        Pose { x: self.x, y: self.y, theta: self.theta }
    }
}

/// A lower bound of the arc length a car of turning radius `rho` needs to move `lateral`
/// metres sideways of its initial heading. Its heading deviates by at most `s/ρ` after `s`
/// metres, so its sideways reach is at most `ρ(1 − cos(s/ρ))` up to a quarter turn and
/// grows at most one for one after; the exact inverse `ρ·acos(1 − y/ρ)` is replaced by the
/// cheaper `√(2ρy) ≤ ρ·acos(1 − y/ρ)` below `y = ρ`.
fn lateral_bound(rho: f64, lateral: f64) -> f64 {
    if lateral <= rho { (2.0 * rho * lateral).sqrt() } else { 0.5 * PI * rho + (lateral - rho) }
}

/// A lower bound of the Reeds-Shepp length between two poses for turning radius `rho`:
/// the largest of the Euclidean distance, `ρ·|Δθ|` (heading turns at most `1/ρ` per
/// metre) and the [`lateral_bound`] of the sideways offset in either pose's frame (the
/// car is reversible, so both ends count). Cheap: no Reeds-Shepp word is solved.
#[cfg(test)]
pub(crate) fn rs_lower_bound(rho: f64, a: &Pose, b: &Pose) -> f64 {
    lower_bound_parts(rho, &Entry::new(a, 0), &Entry::new(b, 0))
}

fn lower_bound_parts(rho: f64, q: &Entry, e: &Entry) -> f64 {
    let (dx, dy) = (e.x - q.x, e.y - q.y);
    let euclid = (dx * dx + dy * dy).sqrt();
    let mut dt = (q.theta - e.theta).abs();
    if dt > PI {
        dt = 2.0 * PI - dt;
    }
    let lat_q = (q.cos * dy - q.sin * dx).abs();
    let lat_e = (e.cos * dy - e.sin * dx).abs();
    let lat = lateral_bound(rho, lat_q.max(lat_e));
    // A hair of slack keeps rounding from ever putting the bound above the exact length.
    euclid.max(rho * dt).max(lat) * (1.0 - 1e-12)
}

/// A candidate found in a ring, with its lower bound.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    lb: f64,
    entry: Entry,
}

/// An entry found by [`PoseIndex::within_lower_bound`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Near {
    /// Lower bound of the Reeds-Shepp length from the query.
    pub(crate) lb: f64,
    /// The entry's identifier.
    pub(crate) id: u32,
    /// The entry's pose.
    pub(crate) pose: Pose,
}

/// Reusable buffers of one query, so that the hot loop allocates nothing.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    candidates: Vec<Candidate>,
}

/// A grid of buckets over a rectangle of the plane.
#[derive(Debug, Clone)]
pub(crate) struct PoseIndex {
    xmin: f64,
    ymin: f64,
    width: f64,
    height: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<Entry>>,
    len: usize,
    rho: f64,
}

impl PoseIndex {
    /// An empty index over `[xmin, xmax] × [ymin, ymax]` for the Reeds-Shepp metric of
    /// turning radius `rho`; poses outside the rectangle are kept in the border cells, so
    /// queries stay exact for them too.
    pub(crate) fn new(xmin: f64, xmax: f64, ymin: f64, ymax: f64, rho: f64) -> PoseIndex {
        let width = (xmax - xmin).max(f64::MIN_POSITIVE);
        let height = (ymax - ymin).max(f64::MIN_POSITIVE);
        // Start coarse: a handful of cells; refinement follows the number of entries.
        let cell = width.max(height) / 4.0;
        let mut index = PoseIndex {
            xmin,
            ymin,
            width,
            height,
            cell,
            nx: 1,
            ny: 1,
            cells: Vec::new(),
            len: 0,
            rho: rho.max(0.0),
        };
        index.layout(cell);
        index
    }

    /// Number of indexed poses.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    fn layout(&mut self, cell: f64) {
        self.cell = cell;
        self.nx = ((self.width / cell).ceil() as usize).max(1);
        self.ny = ((self.height / cell).ceil() as usize).max(1);
        self.cells = vec![Vec::new(); self.nx * self.ny];
    }

    fn cell_coords(&self, x: f64, y: f64) -> (usize, usize) {
        let fx = ((x - self.xmin) / self.cell).floor();
        let fy = ((y - self.ymin) / self.cell).floor();
        // NaN and negative values land in cell 0; large values in the last cell.
        let cx = if fx > 0.0 { (fx as usize).min(self.nx - 1) } else { 0 };
        let cy = if fy > 0.0 { (fy as usize).min(self.ny - 1) } else { 0 };
        (cx, cy)
    }

    /// Adds a pose under identifier `id`.
    pub(crate) fn insert(&mut self, id: u32, pose: &Pose) {
        if self.len >= MAX_MEAN_OCCUPANCY * self.cells.len() && self.cells.len() * 4 <= MAX_CELLS {
            self.refine();
        }
        let (cx, cy) = self.cell_coords(pose.x, pose.y);
        let entry = Entry::new(pose, id);
        if let Some(bucket) = self.cells.get_mut(cy * self.nx + cx) {
            bucket.push(entry);
            self.len += 1;
        }
    }

    /// Halves the cell size and re-buckets every entry (amortised O(1) per insert).
    fn refine(&mut self) {
        let old = std::mem::take(&mut self.cells);
        self.layout(self.cell / 2.0);
        for bucket in old {
            for e in bucket {
                let (cx, cy) = self.cell_coords(e.x, e.y);
                if let Some(b) = self.cells.get_mut(cy * self.nx + cx) {
                    b.push(e);
                }
            }
        }
    }

    /// The smallest distance from `q` to any cell of ring `r` around its own cell.
    fn ring_lower_bound(&self, q: &Pose, cx: usize, cy: usize, r: usize) -> f64 {
        if r == 0 {
            return 0.0;
        }
        let x0 = self.xmin + cx as f64 * self.cell;
        let y0 = self.ymin + cy as f64 * self.cell;
        let m =
            (q.x - x0).min(x0 + self.cell - q.x).min(q.y - y0).min(y0 + self.cell - q.y).max(0.0);
        (r - 1) as f64 * self.cell + m
    }

    /// Calls `f` on every cell bucket of ring `r` around `(cx, cy)`.
    fn for_ring(&self, cx: usize, cy: usize, r: usize, mut f: impl FnMut(&[Entry])) {
        let (cx, cy, r) = (cx as isize, cy as isize, r as isize);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        let mut visit = |ix: isize, iy: isize| {
            if ix >= 0
                && iy >= 0
                && ix < nx
                && iy < ny
                && let Some(b) = self.cells.get((iy * nx + ix) as usize)
            {
                f(b);
            }
        };
        if r == 0 {
            visit(cx, cy);
            return;
        }
        for iy in (cy - r).max(0)..=(cy + r).min(ny - 1) {
            if iy == cy - r || iy == cy + r {
                for ix in (cx - r).max(0)..=(cx + r).min(nx - 1) {
                    visit(ix, iy);
                }
            } else {
                visit(cx - r, iy);
                visit(cx + r, iy);
            }
        }
    }

    /// The up to `k` entries nearest to `q` in the metric `dist` whose distance is at most
    /// `max_dist`, written to `out` sorted by increasing distance as `(id, distance)`.
    ///
    /// `dist` must never be smaller than [`rs_lower_bound`]; the Reeds-Shepp length of the
    /// index's ρ satisfies it.
    pub(crate) fn query<E>(
        &self,
        q: &Pose,
        k: usize,
        max_dist: f64,
        scratch: &mut Scratch,
        out: &mut Vec<(u32, f64)>,
        mut dist: impl FnMut(&Pose) -> Result<f64, E>,
    ) -> Result<(), E> {
        out.clear();
        if k == 0 || self.len == 0 {
            return Ok(());
        }
        let qe = Entry::new(q, 0);
        let (cx, cy) = self.cell_coords(q.x, q.y);
        let max_ring = cx.max(self.nx - 1 - cx).max(cy).max(self.ny - 1 - cy);
        let bound = |out: &Vec<(u32, f64)>| match out.get(k.wrapping_sub(1)) {
            Some(&(_, d)) if out.len() >= k => d.min(max_dist),
            _ => max_dist,
        };
        for r in 0..=max_ring {
            if self.ring_lower_bound(q, cx, cy, r) > bound(out) {
                break;
            }
            let b = bound(out);
            let candidates = &mut scratch.candidates;
            candidates.clear();
            self.for_ring(cx, cy, r, |bucket| {
                for e in bucket {
                    let lb = lower_bound_parts(self.rho, &qe, e);
                    if lb <= b {
                        candidates.push(Candidate { lb, entry: *e });
                    }
                }
            });
            candidates
                .sort_unstable_by(|a, c| a.lb.total_cmp(&c.lb).then(a.entry.id.cmp(&c.entry.id)));
            for c in candidates.iter() {
                if c.lb > bound(out) {
                    break;
                }
                let d = dist(&c.entry.pose())?;
                if d > max_dist || (out.len() >= k && d >= bound(out)) {
                    continue;
                }
                let at = out.partition_point(|&(id, od)| od < d || (od == d && id < c.entry.id));
                out.insert(at, (c.entry.id, d));
                out.truncate(k);
            }
        }
        Ok(())
    }

    /// Every entry whose Reeds-Shepp lower bound from `q` is at most `radius`, written to
    /// `out` (cleared first). Exact RS lengths are left to the caller, who can often skip
    /// them: an entry whose bound already loses needs no exact length.
    pub(crate) fn within_lower_bound(&self, q: &Pose, radius: f64, out: &mut Vec<Near>) {
        out.clear();
        let qe = Entry::new(q, 0);
        let (x0, y0) = self.cell_coords(q.x - radius, q.y - radius);
        let (x1, y1) = self.cell_coords(q.x + radius, q.y + radius);
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                if let Some(bucket) = self.cells.get(iy * self.nx + ix) {
                    for e in bucket {
                        let lb = lower_bound_parts(self.rho, &qe, e);
                        if lb <= radius {
                            out.push(Near { lb, id: e.id, pose: e.pose() });
                        }
                    }
                }
            }
        }
    }

    /// A uniformly random entry other than `exclude` whose position lies within Euclidean
    /// distance `radius` of `q`, by rejection from the entries of the cells that overlap the
    /// square around the disc (`None` after `tries` rejections, or when those cells are empty).
    pub(crate) fn random_within(
        &self,
        q: &Pose,
        radius: f64,
        exclude: u32,
        tries: usize,
        rng: &mut impl rand::Rng,
    ) -> Option<(u32, Pose)> {
        let (x0, y0) = self.cell_coords(q.x - radius, q.y - radius);
        let (x1, y1) = self.cell_coords(q.x + radius, q.y + radius);
        let buckets = || {
            (y0..=y1).flat_map(move |iy| {
                (x0..=x1).filter_map(move |ix| self.cells.get(iy * self.nx + ix))
            })
        };
        let total: usize = buckets().map(Vec::len).sum();
        if total == 0 {
            return None;
        }
        let r2 = radius * radius;
        for _ in 0..tries {
            let mut k = rng.random_range(0..total);
            for b in buckets() {
                if k < b.len() {
                    let e = b.get(k)?;
                    let (dx, dy) = (e.x - q.x, e.y - q.y);
                    if e.id != exclude && dx * dx + dy * dy <= r2 {
                        return Some((e.id, e.pose()));
                    }
                    break;
                }
                k -= b.len();
            }
        }
        None
    }

    /// Calls `f(id, pose)` for every entry whose position lies within Euclidean distance
    /// `radius` of `q` (headings ignored).
    #[cfg(test)]
    pub(crate) fn for_each_within(&self, q: &Pose, radius: f64, mut f: impl FnMut(u32, &Pose)) {
        let (x0, y0) = self.cell_coords(q.x - radius, q.y - radius);
        let (x1, y1) = self.cell_coords(q.x + radius, q.y + radius);
        let r2 = radius * radius;
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                if let Some(bucket) = self.cells.get(iy * self.nx + ix) {
                    for e in bucket {
                        let (dx, dy) = (e.x - q.x, e.y - q.y);
                        if dx * dx + dy * dy <= r2 {
                            f(e.id, &e.pose());
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn metric(a: &Pose, b: &Pose) -> f64 {
        rs_curves::ReedsShepp::new(0.7).unwrap().distance(a, b).unwrap()
    }

    #[test]
    fn lower_bound_never_exceeds_the_rs_length() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for rho in [0.3, 1.0, 2.5] {
            let rs = rs_curves::ReedsShepp::new(rho).unwrap();
            for i in 0..20_000 {
                let scale = [0.05, 0.5, 2.0, 8.0][i % 4] * rho;
                let a = Pose::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-PI..PI),
                );
                let b = Pose::new(
                    a.x + rng.random_range(-scale..scale),
                    a.y + rng.random_range(-scale..scale),
                    rng.random_range(-PI..PI),
                );
                let d = rs.distance(&a, &b).unwrap().min(rs.distance(&b, &a).unwrap());
                let lb = rs_lower_bound(rho, &a, &b);
                assert!(lb <= d, "rho {rho}: bound {lb} > RS {d} for {a:?} -> {b:?}");
            }
        }
        // A sideways shift costs far more than its Euclidean length, and the bound sees it.
        let (a, b) = (Pose::new(0.0, 0.0, 0.0), Pose::new(0.0, 0.1, 0.0));
        assert!(rs_lower_bound(1.0, &a, &b) > 0.4);
    }

    fn brute(poses: &[Pose], q: &Pose, k: usize, max_dist: f64) -> Vec<(u32, f64)> {
        let mut all: Vec<(u32, f64)> = poses
            .iter()
            .enumerate()
            .map(|(i, p)| (i as u32, metric(p, q)))
            .filter(|&(_, d)| d <= max_dist)
            .collect();
        all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        all.truncate(k);
        all
    }

    #[test]
    fn query_matches_a_linear_scan() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut index = PoseIndex::new(0.0, 10.0, -2.0, 3.0, 0.7);
        let mut poses = Vec::new();
        let mut scratch = Scratch::default();
        let mut out = Vec::new();
        for i in 0..3000u32 {
            // Some poses fall outside the rectangle on purpose.
            let p = Pose::new(
                rng.random_range(-1.0..11.0),
                rng.random_range(-3.0..4.0),
                rng.random_range(-PI..PI),
            );
            index.insert(i, &p);
            poses.push(p);
            if i % 97 == 0 {
                for (k, max_dist) in
                    [(1, f64::INFINITY), (12, f64::INFINITY), (usize::MAX, 1.5), (5, 0.4)]
                {
                    let q = Pose::new(
                        rng.random_range(-2.0..12.0),
                        rng.random_range(-3.0..4.0),
                        rng.random_range(-PI..PI),
                    );
                    index
                        .query(&q, k, max_dist, &mut scratch, &mut out, |p| {
                            Ok::<f64, ()>(metric(p, &q))
                        })
                        .unwrap();
                    assert_eq!(
                        out,
                        brute(&poses, &q, k, max_dist),
                        "n = {} k = {k} r = {max_dist}",
                        i + 1
                    );
                }
            }
        }
        assert_eq!(index.len(), 3000);
    }

    #[test]
    fn within_matches_a_linear_scan() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut index = PoseIndex::new(0.0, 5.0, 0.0, 5.0, 1.0);
        let poses: Vec<Pose> = (0..500)
            .map(|_| Pose::new(rng.random_range(0.0..5.0), rng.random_range(0.0..5.0), 0.0))
            .collect();
        for (i, p) in poses.iter().enumerate() {
            index.insert(i as u32, p);
        }
        let q = Pose::new(2.2, 4.9, 0.0);
        let mut got = Vec::new();
        index.for_each_within(&q, 0.8, |id, _| got.push(id));
        got.sort_unstable();
        let want: Vec<u32> =
            (0..500u32).filter(|&i| poses[i as usize].distance(&q) <= 0.8).collect();
        assert_eq!(got, want);

        // Random partners: always inside the disc, never the excluded id, and every entry
        // of the disc turns up with about equal frequency.
        let exclude = *want.first().unwrap();
        let mut hits = std::collections::BTreeMap::new();
        let draws = 400 * want.len();
        for _ in 0..draws {
            let (id, p) = index.random_within(&q, 0.8, exclude, 16, &mut rng).unwrap();
            assert!(p.distance(&q) <= 0.8 && id != exclude);
            *hits.entry(id).or_insert(0usize) += 1;
        }
        assert_eq!(hits.len(), want.len() - 1);
        let expected = draws as f64 / (want.len() - 1) as f64;
        assert!(hits.values().all(|&h| (h as f64 - expected).abs() < 0.3 * expected), "{hits:?}");
        assert!(index.random_within(&Pose::new(-50.0, -50.0, 0.0), 0.1, 0, 16, &mut rng).is_none());
    }
}
