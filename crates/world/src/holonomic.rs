//! Holonomic distances among the obstacles: shortest paths of the footprint's inscribed disc
//! over a grid of the workspace, ignoring the car's turning radius.
//!
//! This is the second term of the classical Hybrid A* heuristic, and one of the inputs of
//! the obstacle-aware learned cost-to-go: where a wall stands between two poses, the
//! holonomic distance goes around it while the obstacle-free Reeds-Shepp distance does not.
//!
//! The grid's nodes sit at cell centres. Every node and every edge of a 16-neighbour stencil
//! (the eight neighbours and the eight knight moves) is checked once, exactly, with
//! [`CollisionChecker`] for the inscribed disc, so every grid path is a real collision-free
//! path of that disc. The stencil's distances overestimate straight lines by at most 2.7 %.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rs_curves::Pose;

use crate::{Bounds, CollisionChecker, Footprint, Workspace, WorldError};

/// The 16-neighbour stencil: the 8 neighbours counter-clockwise from +x, then the 8 knight
/// moves counter-clockwise; in each half, entry `k + 4` is the opposite of entry `k`.
const STENCIL: [(i32, i32); 16] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
    (2, 1),
    (1, 2),
    (-1, 2),
    (-2, 1),
    (-2, -1),
    (-1, -2),
    (1, -2),
    (2, -1),
];

/// Index of the stencil entry opposite to entry `k`.
const fn opposite(k: usize) -> usize {
    if k < 8 { (k + 4) % 8 } else { 8 + (k - 8 + 4) % 8 }
}

/// Most nodes a grid may have (a 4,096 × 4,096 grid).
pub const MAX_HOLONOMIC_NODES: usize = 1 << 24;

/// A workspace's free space as a grid graph for the footprint's inscribed disc.
///
/// Build it once per workspace with [`HolonomicGrid::new`]; then [`HolonomicGrid::field`]
/// runs one Dijkstra from a goal (a few tens of microseconds on a 40 × 40 grid).
#[derive(Debug, Clone)]
pub struct HolonomicGrid {
    bounds: Bounds,
    nx: usize,
    ny: usize,
    hx: f64,
    hy: f64,
    /// Length of each stencil edge, metres.
    lengths: [f64; 16],
    /// Bit `k` set: the edge from this node along `STENCIL[k]` is collision-free (which
    /// implies that both ends are free). A node with no bit set is unreachable from anywhere
    /// but itself.
    edges: Vec<u16>,
    /// Whether the node itself is free.
    free: Vec<bool>,
    /// The connected component of each node (its edges taken both ways): two nodes reach
    /// each other exactly when their labels are equal.
    component: Vec<u32>,
    checker: CollisionChecker,
}

impl HolonomicGrid {
    /// The grid of `workspace` with cells of about `resolution` metres (the cells fit the
    /// bounds exactly, so they are at most that size). The disc is the footprint's
    /// inscribed disc at the reference point ([`Footprint::inscribed_radius`]).
    ///
    /// Fails when the workspace does not validate, or `resolution` is not finite and
    /// positive or gives more than [`MAX_HOLONOMIC_NODES`] nodes.
    pub fn new(workspace: &Workspace, resolution: f64) -> Result<HolonomicGrid, WorldError> {
        HolonomicGrid::build(workspace, resolution, false)
    }

    /// [`HolonomicGrid::new`] the way it was built before it took each edge heading's sine
    /// and cosine once and skipped each edge's start check: every edge a full
    /// [`CollisionChecker::arc_free`] call. The same grid; kept for side-by-side benches
    /// and the test that the two agree.
    #[doc(hidden)]
    pub fn new_edge_by_edge(
        workspace: &Workspace,
        resolution: f64,
    ) -> Result<HolonomicGrid, WorldError> {
        HolonomicGrid::build(workspace, resolution, true)
    }

    fn build(
        workspace: &Workspace,
        resolution: f64,
        edge_by_edge: bool,
    ) -> Result<HolonomicGrid, WorldError> {
        WorldError::positive(|| "resolution".into(), resolution)?;
        let bounds = workspace.bounds;
        let cells = |extent: f64| (extent / resolution).ceil().max(1.0);
        let (fx, fy) = (cells(bounds.width()), cells(bounds.height()));
        if fx * fy > MAX_HOLONOMIC_NODES as f64 {
            return Err(WorldError::InvalidValue {
                field: "resolution".into(),
                value: resolution,
                expected: "coarse enough for at most 2^24 grid nodes",
            });
        }
        let (nx, ny) = (fx as usize, fy as usize);
        let (hx, hy) = (bounds.width() / fx, bounds.height() / fy);
        let r = workspace.robot.inscribed_radius();
        let mut disc = workspace.clone();
        disc.robot = if r > 0.0 { Footprint::Disc { radius: r } } else { Footprint::Point };
        // The turning radius does not matter to straight edges; 1 is always valid.
        let checker = CollisionChecker::new(&disc, 1.0)?;
        let lengths = STENCIL.map(|(dx, dy)| (f64::from(dx) * hx).hypot(f64::from(dy) * hy));
        let mut grid = HolonomicGrid {
            bounds,
            nx,
            ny,
            hx,
            hy,
            lengths,
            edges: vec![0; nx * ny],
            free: vec![false; nx * ny],
            component: Vec::new(),
            checker,
        };
        for j in 0..ny {
            for i in 0..nx {
                let [x, y] = grid.node_xy(i, j);
                grid.free[j * nx + i] = grid.checker.pose_free(&Pose::new(x, y, 0.0));
            }
        }
        // Each edge's heading as `arc_free` would take it from a pose: the same for every
        // node, so its sine and cosine are taken once.
        let headings = STENCIL.map(|(dx, dy)| {
            let heading = (f64::from(dy) * hy).atan2(f64::from(dx) * hx);
            Pose::new(0.0, 0.0, heading).theta.sin_cos()
        });
        // Each undirected edge once: the first half of each stencil half, both ends set. The
        // start node is free (checked above, for a disc whatever the heading), so each edge
        // is `arc_free` of its straight motion without the start's check, and where no
        // obstacle is near the node its edges need only their bounds.
        for j in 0..ny {
            for i in 0..nx {
                let a = j * nx + i;
                if !grid.free[a] {
                    continue;
                }
                let [x, y] = grid.node_xy(i, j);
                // The edges to free neighbours, then all of them at once where no obstacle
                // is near, else one by one.
                let mut fan = [((0.0, 0.0), 0.0); 8];
                let mut ends = [(0usize, 0usize); 8];
                let mut m = 0;
                for k in [0, 1, 2, 3, 8, 9, 10, 11] {
                    let Some(b) = grid.step(i, j, k) else { continue };
                    if grid.free[b] {
                        fan[m] = (headings[k], lengths[k]);
                        ends[m] = (k, b);
                        m += 1;
                    }
                }
                let clear = if edge_by_edge {
                    None
                } else {
                    grid.checker.straight_fan_clear(x, y, &fan[..m])
                };
                for (e, &(k, b)) in ends[..m].iter().enumerate() {
                    let free = match clear {
                        Some(mask) => mask & (1 << e) != 0,
                        None if edge_by_edge => {
                            let (dx, dy) = STENCIL[k];
                            let heading = (f64::from(dy) * hy).atan2(f64::from(dx) * hx);
                            grid.checker.arc_free(&Pose::new(x, y, heading), 0.0, lengths[k])
                        }
                        None => grid.checker.straight_free_from_free(x, y, headings[k], lengths[k]),
                    };
                    if free {
                        grid.edges[a] |= 1 << k;
                        grid.edges[b] |= 1 << opposite(k);
                    }
                }
            }
        }
        grid.component = grid.components();
        Ok(grid)
    }

    /// The index offset of the neighbour along each stencil entry: an edge's bit is set
    /// only where its far node is inside the grid, so that neighbour is a fixed offset away.
    fn offsets(&self) -> [isize; 16] {
        let nx = self.nx as isize;
        std::array::from_fn(|k| {
            let (dx, dy) = STENCIL[k];
            dx as isize + dy as isize * nx
        })
    }

    /// Labels the connected components of the edge graph (a flood fill from each node not
    /// yet labelled, in index order), so that [`HolonomicGrid::settle`] knows a node sealed
    /// off from the goal without running the whole Dijkstra.
    fn components(&self) -> Vec<u32> {
        let offsets = self.offsets();
        let mut label = vec![u32::MAX; self.edges.len()];
        let mut stack = Vec::new();
        let mut next = 0u32;
        for seed in 0..self.edges.len() {
            if label.get(seed) != Some(&u32::MAX) {
                continue;
            }
            stack.push(seed);
            if let Some(l) = label.get_mut(seed) {
                *l = next;
            }
            while let Some(a) = stack.pop() {
                let mut e = self.edges.get(a).copied().unwrap_or(0);
                while e != 0 {
                    let k = e.trailing_zeros() as usize;
                    e &= e - 1;
                    let b = a.wrapping_add_signed(offsets[k]);
                    if let Some(l) = label.get_mut(b)
                        && *l == u32::MAX
                    {
                        *l = next;
                        stack.push(b);
                    }
                }
            }
            next += 1;
        }
        label
    }

    /// Nodes along x and y.
    #[must_use]
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Cell sizes along x and y, metres.
    #[must_use]
    pub fn cell(&self) -> (f64, f64) {
        (self.hx, self.hy)
    }

    /// Radius of the disc the grid was checked for.
    #[must_use]
    pub fn disc_radius(&self) -> f64 {
        match *self.checker.footprint() {
            Footprint::Disc { radius } => radius,
            _ => 0.0,
        }
    }

    /// Position of node `(i, j)`: the centre of cell `(i, j)`.
    fn node_xy(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.bounds.xmin + (i as f64 + 0.5) * self.hx,
            self.bounds.ymin + (j as f64 + 0.5) * self.hy,
        ]
    }

    /// The node one stencil step `k` from `(i, j)`, if inside the grid.
    fn step(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let (dx, dy) = STENCIL.get(k).copied()?;
        let ii = usize::try_from(i as i64 + i64::from(dx)).ok()?;
        let jj = usize::try_from(j as i64 + i64::from(dy)).ok()?;
        (ii < self.nx && jj < self.ny).then_some(jj * self.nx + ii)
    }

    /// Continuous node coordinates of a position: node `(i, j)` sits at `(i, j)`.
    fn node_coords(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.bounds.xmin) / self.hx - 0.5, (y - self.bounds.ymin) / self.hy - 0.5)
    }

    /// The free node nearest to `(x, y)` among the (up to) 5 × 5 around it, preferring
    /// nodes with edges, then the nearer; `None` when there is none or the position is not
    /// finite.
    #[must_use]
    pub fn nearest_node(&self, x: f64, y: f64) -> Option<usize> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let (u, v) = self.node_coords(x, y);
        let (ci, cj) = (u.round(), v.round());
        let mut best: Option<(bool, f64, usize)> = None;
        for dj in -2..=2 {
            for di in -2..=2 {
                let (fi, fj) = (ci + f64::from(di), cj + f64::from(dj));
                if fi < 0.0 || fj < 0.0 || fi >= self.nx as f64 || fj >= self.ny as f64 {
                    continue;
                }
                let n = fj as usize * self.nx + fi as usize;
                if !self.free.get(n).copied().unwrap_or(false) {
                    continue;
                }
                let [px, py] = self.node_xy(fi as usize, fj as usize);
                let d = (px - x).hypot(py - y);
                let isolated = self.edges.get(n).is_none_or(|&e| e == 0);
                let key = (isolated, d, n);
                if best.is_none_or(|b| (key.0, key.1) < (b.0, b.1)) {
                    best = Some(key);
                }
            }
        }
        best.map(|b| b.2)
    }

    /// The distance field to the node nearest `goal` ([`HolonomicGrid::nearest_node`]):
    /// every node's grid distance to it, and `+∞` where it cannot be reached. A goal with
    /// no free node near it gives a field that is `+∞` everywhere
    /// ([`DistanceField::reachable`] is false).
    #[must_use]
    pub fn field(&self, goal: [f64; 2]) -> DistanceField {
        let mut f = DistanceField::empty(self);
        self.field_into(goal, &mut f);
        f
    }

    /// A field of this grid with no goal yet: `+∞` everywhere, for
    /// [`HolonomicGrid::field_into`] to fill.
    #[must_use]
    pub fn empty_field(&self) -> DistanceField {
        DistanceField::empty(self)
    }

    /// [`HolonomicGrid::field`] into an existing field of this grid, reusing its memory.
    pub fn field_into(&self, goal: [f64; 2], out: &mut DistanceField) {
        self.field_deferred_into(goal, out);
        self.run(out, |_| false);
    }

    /// [`HolonomicGrid::field_into`] that computes nothing yet: the Dijkstra from the goal
    /// waits, and [`HolonomicGrid::settle`] runs it only as far as a position needs, nodes
    /// nearest the goal first. Until it is complete ([`DistanceField::is_complete`]),
    /// [`DistanceField::sample`] is exact only at the positions passed to `settle`, and
    /// there it gives the complete field's bits.
    pub fn field_deferred_into(&self, goal: [f64; 2], out: &mut DistanceField) {
        out.reset(self);
        if let Some(n) = self.nearest_node(goal[0], goal[1]) {
            self.start(n, out);
        }
    }

    /// Runs the deferred Dijkstra of `out` (a field of this grid) until the four nodes
    /// around `(x, y)`, those [`DistanceField::sample`] reads, have their final distances.
    /// Nothing to do on a complete field, nor for nodes that cannot reach the goal (the
    /// grid's connected components say which).
    pub fn settle(&self, out: &mut DistanceField, x: f64, y: f64) {
        if out.is_complete() || !(x.is_finite() && y.is_finite()) {
            return;
        }
        let (corners, _, _) = out.cell_at(x, y);
        self.run(out, |f| {
            corners.iter().all(|&(i, j)| {
                let Some(n) = f.index(i, j) else { return true };
                let v = f.at(i, j);
                if v.is_finite() {
                    // Buckets before `current` are done. A node of bucket `current` is final
                    // too: what is left to settle lies in it or later, and an edge is two
                    // buckets long, so no relaxation can land in it.
                    f.queue.bucket_of(v) <= f.queue.current
                } else {
                    // Never reached: final for a node outside the source's component (a
                    // blocked or edgeless node, a pocket sealed off from the goal). One
                    // inside it is reached before the queue empties.
                    let source = f.source.and_then(|s| self.component.get(s));
                    source.is_none() || self.component.get(n) != source
                }
            })
        });
    }

    /// The field to node `node` (an index from [`HolonomicGrid::nearest_node`]); `+∞`
    /// everywhere for an index out of range or a blocked node.
    #[must_use]
    pub fn field_from_node(&self, node: usize) -> DistanceField {
        let mut f = DistanceField::empty(self);
        if self.free.get(node).copied().unwrap_or(false) {
            self.start(node, &mut f);
            self.run(&mut f, |_| false);
        }
        f
    }

    /// Seeds the Dijkstra from `source` with a bucket queue (Dial's): buckets half the
    /// shortest edge wide, so that no node of a bucket can lower another node of the same
    /// bucket, and those of a bucket may be settled in any order. Each relaxation computes
    /// the same sum `d + length` as a binary-heap Dijkstra, and each node ends at the least
    /// of its neighbours' sums, so the field is the heap's bit for bit
    /// ([`HolonomicGrid::field_with_heap`]), in a few times less time.
    fn start(&self, source: usize, out: &mut DistanceField) {
        let Ok(first) = u32::try_from(source) else { return };
        let Some(v) = out.values.get_mut(source) else { return };
        *v = 0.0;
        out.source = Some(source);
        let shortest = self.lengths.iter().copied().fold(f64::INFINITY, f64::min);
        let longest = self.lengths.iter().copied().fold(0.0, f64::max);
        let q = &mut out.queue;
        q.inv_width = 2.0 / shortest;
        // A relaxation lands at most `longest / width + 1` buckets after the current one; a
        // power of two of buckets makes the ring index a mask.
        let span = ((longest * q.inv_width).ceil() as usize + 2).next_power_of_two();
        q.mask = span - 1;
        q.buckets.iter_mut().for_each(Vec::clear);
        q.buckets.resize_with(span, Vec::new);
        if let Some(b) = q.buckets.first_mut() {
            b.push(first);
        }
        (q.pending, q.current) = (1, 0);
    }

    /// Settles the buckets of `out`'s queue in order until `done(out)` holds before one
    /// (checked before each) or the queue is empty.
    fn run(&self, out: &mut DistanceField, done: impl Fn(&DistanceField) -> bool) {
        let offsets = self.offsets();
        let mut bucket = std::mem::take(&mut out.queue.spare);
        while out.queue.pending > 0 && !done(out) {
            let q = &mut out.queue;
            let current = q.current;
            let Some(slot) = q.buckets.get_mut(current & q.mask) else { break };
            std::mem::swap(&mut bucket, slot);
            q.pending -= bucket.len();
            let (inv_width, mask) = (q.inv_width, q.mask);
            let bucket_of = |d: f64| (d * inv_width) as usize;
            for &a in &bucket {
                let a = a as usize;
                let Some(&d) = out.values.get(a) else { continue };
                // An entry left behind by a later improvement: the node is in an earlier
                // bucket now, and settled there.
                if bucket_of(d) != current {
                    continue;
                }
                let mut e = self.edges.get(a).copied().unwrap_or(0);
                while e != 0 {
                    let k = e.trailing_zeros() as usize;
                    e &= e - 1;
                    let b = a.wrapping_add_signed(offsets[k]);
                    let nd = d + self.lengths[k];
                    let Some(vb) = out.values.get_mut(b) else { continue };
                    if nd < *vb {
                        *vb = nd;
                        // Nodes number below 2^24 (`MAX_HOLONOMIC_NODES`).
                        if let Some(slot) = out.queue.buckets.get_mut(bucket_of(nd) & mask) {
                            slot.push(b as u32);
                            out.queue.pending += 1;
                        }
                    }
                }
            }
            bucket.clear();
            out.queue.current += 1;
        }
        out.queue.spare = bucket;
    }

    /// [`HolonomicGrid::field_into`] with the binary-heap Dijkstra it ran before the
    /// bucket queue: the same field, bit for bit; kept for side-by-side benches and the
    /// test that says so.
    #[doc(hidden)]
    pub fn field_with_heap(&self, goal: [f64; 2], out: &mut DistanceField) {
        out.reset(self);
        let Some(source) = self.nearest_node(goal[0], goal[1]) else { return };
        let Some(v) = out.values.get_mut(source) else { return };
        *v = 0.0;
        out.source = Some(source);
        // Non-negative f64 order like their bit patterns.
        let mut heap = BinaryHeap::new();
        heap.push(Reverse((0u64, source)));
        while let Some(Reverse((bits, a))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > out.values[a] {
                continue;
            }
            let (i, j) = (a % self.nx, a / self.nx);
            let mut e = self.edges[a];
            while e != 0 {
                let k = e.trailing_zeros() as usize;
                e &= e - 1;
                let Some(b) = self.step(i, j, k) else { continue };
                let nd = d + self.lengths[k];
                if nd < out.values[b] {
                    out.values[b] = nd;
                    heap.push(Reverse((nd.to_bits(), b)));
                }
            }
        }
    }
}

/// Grid distances to one goal node, interpolated between nodes. Two fields are equal when
/// their grids, goal nodes and distances are (whatever their queues hold).
#[derive(Debug, Clone)]
pub struct DistanceField {
    bounds: Bounds,
    nx: usize,
    ny: usize,
    hx: f64,
    hy: f64,
    values: Vec<f64>,
    source: Option<usize>,
    /// The Dijkstra's bucket queue, empty once the field is complete.
    queue: Queue,
}

impl PartialEq for DistanceField {
    fn eq(&self, other: &Self) -> bool {
        (self.bounds, self.nx, self.ny, self.hx, self.hy, self.source)
            == (other.bounds, other.nx, other.ny, other.hx, other.hy, other.source)
            && self.values == other.values
    }
}

/// A Dijkstra's bucket queue, kept in its field so that it can be resumed and its memory
/// reused by the next goal.
#[derive(Debug, Clone, Default)]
struct Queue {
    /// A ring of buckets of node indices, `mask + 1` of them.
    buckets: Vec<Vec<u32>>,
    /// The bucket being emptied, kept between runs.
    spare: Vec<u32>,
    /// Entries in the ring (stale ones included); 0 when the field is complete.
    pending: usize,
    /// The next bucket to settle: every node in an earlier one is final.
    current: usize,
    mask: usize,
    /// 1 / bucket width.
    inv_width: f64,
}

impl Queue {
    fn bucket_of(&self, d: f64) -> usize {
        (d * self.inv_width) as usize
    }
}

impl DistanceField {
    fn empty(grid: &HolonomicGrid) -> DistanceField {
        DistanceField {
            bounds: grid.bounds,
            nx: grid.nx,
            ny: grid.ny,
            hx: grid.hx,
            hy: grid.hy,
            values: vec![f64::INFINITY; grid.nx * grid.ny],
            source: None,
            queue: Queue::default(),
        }
    }

    fn reset(&mut self, grid: &HolonomicGrid) {
        self.bounds = grid.bounds;
        (self.nx, self.ny, self.hx, self.hy) = (grid.nx, grid.ny, grid.hx, grid.hy);
        self.values.clear();
        self.values.resize(grid.nx * grid.ny, f64::INFINITY);
        self.source = None;
        self.queue.pending = 0;
    }

    /// Whether every distance is final: always for [`HolonomicGrid::field`] and
    /// [`HolonomicGrid::field_into`], once the queue is empty for a deferred field.
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.queue.pending == 0
    }

    /// The node index of `(i, j)`, `None` outside the grid.
    fn index(&self, i: i64, j: i64) -> Option<usize> {
        let inside = i >= 0 && j >= 0 && i < self.nx as i64 && j < self.ny as i64;
        inside.then(|| j as usize * self.nx + i as usize)
    }

    /// The four nodes [`DistanceField::sample`] reads at `(x, y)`, with the fractions
    /// along x and y between them; the nodes may lie outside the grid.
    fn cell_at(&self, x: f64, y: f64) -> ([(i64, i64); 4], f64, f64) {
        let u = ((x - self.bounds.xmin) / self.hx - 0.5).clamp(0.0, (self.nx - 1) as f64);
        let v = ((y - self.bounds.ymin) / self.hy - 0.5).clamp(0.0, (self.ny - 1) as f64);
        let (i, j) = (u.floor() as i64, v.floor() as i64);
        ([(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)], u - i as f64, v - j as f64)
    }

    /// Whether the goal had a free node to start from.
    #[must_use]
    pub fn reachable(&self) -> bool {
        self.source.is_some()
    }

    /// The goal node's position, if any.
    #[must_use]
    pub fn source_xy(&self) -> Option<[f64; 2]> {
        let n = self.source?;
        let (i, j) = (n % self.nx, n / self.nx);
        Some([
            self.bounds.xmin + (i as f64 + 0.5) * self.hx,
            self.bounds.ymin + (j as f64 + 0.5) * self.hy,
        ])
    }

    /// The value at node `(i, j)`, `+∞` outside the grid.
    fn at(&self, i: i64, j: i64) -> f64 {
        self.index(i, j).and_then(|n| self.values.get(n).copied()).unwrap_or(f64::INFINITY)
    }

    /// The holonomic distance from `(x, y)` to the goal node: bilinear between the four
    /// nodes around the position, over those that can reach the goal (their weights
    /// renormalised), and `+∞` where none can. Positions outside the grid's node span
    /// clamp to its edge.
    #[must_use]
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.sample(x, y).0
    }

    /// The distance ([`DistanceField::distance`]) and the unit direction of steepest
    /// descent at `(x, y)`, `[0, 0]` where the field is flat or unreachable there.
    #[must_use]
    pub fn sample(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        if !(x.is_finite() && y.is_finite()) {
            return (f64::INFINITY, [0.0, 0.0]);
        }
        let ([(i, j), ..], fu, fv) = self.cell_at(x, y);
        let corners = [
            (self.at(i, j), (1.0 - fu) * (1.0 - fv)),
            (self.at(i + 1, j), fu * (1.0 - fv)),
            (self.at(i, j + 1), (1.0 - fu) * fv),
            (self.at(i + 1, j + 1), fu * fv),
        ];
        let (mut sum, mut weight) = (0.0, 0.0);
        for &(value, w) in &corners {
            if value.is_finite() {
                sum += value * w;
                weight += w;
            }
        }
        if weight <= 1e-12 {
            // Every corner with weight is unreachable: take the best reachable corner.
            let best = corners.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
            return (best, [0.0, 0.0]);
        }
        let d = sum / weight;
        let [c00, c10, c01, c11] = corners.map(|c| c.0);
        if !(c00.is_finite() && c10.is_finite() && c01.is_finite() && c11.is_finite()) {
            return (d, [0.0, 0.0]);
        }
        let gx = ((1.0 - fv) * (c10 - c00) + fv * (c11 - c01)) / self.hx;
        let gy = ((1.0 - fu) * (c01 - c00) + fu * (c11 - c10)) / self.hy;
        let norm = gx.hypot(gy);
        if norm <= 1e-12 {
            return (d, [0.0, 0.0]);
        }
        (d, [-gx / norm, -gy / norm])
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::Obstacle;
    use rand::{Rng, SeedableRng};

    fn room(obstacles: Vec<Obstacle>) -> Workspace {
        let mut ws = Workspace::open("t", Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 });
        ws.obstacles = obstacles;
        ws
    }

    #[test]
    fn edges_are_those_arc_free_gives_each_edge() {
        let mut config = crate::GeneratorConfig::cluttered();
        config.count = [6, 10];
        let mut seen_blocked = false;
        for seed in 0..6u64 {
            let mut ws = config.generate(seed).unwrap();
            // Point robots, discs, and a rectangle's inscribed disc.
            ws.robot = match seed % 3 {
                0 => Footprint::Point,
                1 => Footprint::Disc { radius: 0.3 },
                _ => Footprint::Rectangle { length: 0.8, width: 0.5, ref_to_center: 0.2 },
            };
            for res in [0.25, 0.37] {
                let grid = HolonomicGrid::new(&ws, res).unwrap();
                let want = HolonomicGrid::new_edge_by_edge(&ws, res).unwrap().edges;
                assert_eq!(grid.edges, want, "seed {seed}, resolution {res}");
                assert_eq!(grid.free, HolonomicGrid::new_edge_by_edge(&ws, res).unwrap().free);
                // Some edges between free nodes are blocked, so the check is not vacuous.
                seen_blocked |= want.iter().zip(&grid.free).any(|(e, f)| *f && e.count_ones() < 16);
            }
        }
        assert!(seen_blocked);
    }

    #[test]
    fn the_bucket_queue_gives_the_heaps_field_bit_for_bit() {
        let mut config = crate::GeneratorConfig::cluttered();
        config.count = [6, 14];
        let mut rng = crate::ChaCha8Rng::seed_from_u64(3);
        let (mut unreached, mut squashed) = (0, false);
        for seed in 0..8u64 {
            // Half the workspaces 10 m × 7 m, so that at 0.37 m the cells are 10 / 28 m wide
            // and 7 / 19 m high: edge lengths of three kinds of unequal sides.
            if seed == 4 {
                config.bounds = Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 7.0 };
            }
            let mut ws = config.generate(seed).unwrap();
            if seed % 2 == 1 {
                ws.robot = Footprint::Disc { radius: 0.3 };
            }
            for res in [0.25, 0.37] {
                let grid = HolonomicGrid::new(&ws, res).unwrap();
                squashed |= grid.hx != grid.hy;
                let (mut a, mut b) = (grid.empty_field(), grid.empty_field());
                for _ in 0..6 {
                    let area = ws.bounds;
                    let goal = [
                        rng.random_range(area.xmin..area.xmax),
                        rng.random_range(area.ymin..area.ymax),
                    ];
                    grid.field_into(goal, &mut a);
                    grid.field_with_heap(goal, &mut b);
                    let bits = |f: &DistanceField| {
                        f.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&a), bits(&b), "seed {seed}, resolution {res}, goal {goal:?}");
                    assert_eq!(a.source, b.source);
                    unreached += a.values.iter().filter(|v| v.is_infinite()).count();
                }
            }
        }
        // Blocked and sealed-off nodes stay at +∞ in both, and some cells were not square.
        assert!(unreached > 0 && squashed);
    }

    #[test]
    fn a_deferred_field_samples_the_complete_fields_bits_where_settled() {
        let mut config = crate::GeneratorConfig::cluttered();
        config.count = [6, 14];
        let mut rng = crate::ChaCha8Rng::seed_from_u64(4);
        let (mut partial, mut unreached) = (0, 0);
        for seed in 0..6u64 {
            let mut ws = config.generate(seed).unwrap();
            if seed % 2 == 1 {
                ws.robot = Footprint::Disc { radius: 0.3 };
            }
            let grid = HolonomicGrid::new(&ws, 0.25).unwrap();
            let (mut full, mut lazy) = (grid.empty_field(), grid.empty_field());
            for _ in 0..4 {
                let area = ws.bounds;
                let mut point = || {
                    [rng.random_range(area.xmin..area.xmax), rng.random_range(area.ymin..area.ymax)]
                };
                let goal = point();
                grid.field_into(goal, &mut full);
                grid.field_deferred_into(goal, &mut lazy);
                assert!(full.is_complete());
                for k in 0..40 {
                    // Points near the goal first, as a search asks for them, then anywhere.
                    let p = point();
                    let t = if k < 20 { 0.1 * k as f64 / 20.0 } else { 1.0 };
                    let (x, y) = (goal[0] + t * (p[0] - goal[0]), goal[1] + t * (p[1] - goal[1]));
                    grid.settle(&mut lazy, x, y);
                    let (a, b) = (full.sample(x, y), lazy.sample(x, y));
                    assert_eq!(a.0.to_bits(), b.0.to_bits(), "seed {seed}, ({x}, {y})");
                    assert_eq!(a.1.map(f64::to_bits), b.1.map(f64::to_bits));
                    unreached += usize::from(a.0.is_infinite());
                    if k == 0 && !lazy.is_complete() {
                        partial += 1;
                    }
                }
                // Every other goal: run to its end, the deferred field is the complete one.
                // The others leave their queue busy for the next goal to restart.
                if seed % 2 == 0 {
                    grid.run(&mut lazy, |_| false);
                    assert!(lazy.is_complete() && lazy == full, "seed {seed}");
                }
            }
        }
        // Most first queries near the goal left the field incomplete, and some points were
        // unreachable.
        assert!(partial > 12 && unreached > 0, "{partial} partial, {unreached} unreached");
    }

    #[test]
    fn open_space_distances_are_close_to_euclidean() {
        let grid = HolonomicGrid::new(&room(vec![]), 0.25).unwrap();
        assert_eq!(grid.dims(), (40, 40));
        let f = grid.field([5.125, 5.125]);
        assert!(f.reachable());
        for &(x, y) in &[(0.125, 0.125), (9.875, 5.125), (2.0, 8.0), (5.125, 5.125)] {
            let e = (x - 5.125f64).hypot(y - 5.125);
            let d = f.distance(x, y);
            assert!(d >= e - 1e-9 && d <= e * 1.03 + 1e-9, "{x} {y}: {d} vs {e}");
        }
        // The descent direction points at the goal, within the stencil's unevenness
        // (about 15°).
        let (_, u) = f.sample(1.0, 5.125);
        assert!(u[0] > 0.96, "{u:?}");
    }

    #[test]
    fn a_wall_makes_the_distance_go_around_it() {
        // A wall from y = 0 to y = 8 at x = 5; the way round is over its top.
        let wall = Obstacle::Aabb { min: [4.8, 0.0], max: [5.2, 8.0] };
        let grid = HolonomicGrid::new(&room(vec![wall]), 0.2).unwrap();
        let f = grid.field([7.0, 1.0]);
        let d = f.distance(3.0, 1.0);
        // Over the wall's top corners (4.8, 8) and (5.2, 8): 2·hypot(1.8, 7) + 0.4 metres.
        // The grid path keeps to nodes and edges clear of the wall, so it is a few per cent
        // longer, never shorter.
        let around = 2.0 * 1.8f64.hypot(7.0) + 0.4;
        assert!(d > around - 1e-9 && d < around * 1.06, "{d} vs {around}");
        // Descent from the left side leads up, towards the gap.
        let (_, u) = f.sample(3.0, 1.0);
        assert!(u[1] > 0.7, "{u:?}");
        // Inside the wall the field starts from the nearest free node beside it.
        let (i, j) = (grid.nearest_node(5.0, 4.0).unwrap() % 50, 0);
        assert!(i <= 23 || i >= 26, "{i} {j}");
    }

    #[test]
    fn a_sealed_goal_is_unreachable_and_a_bad_resolution_is_an_error() {
        let walls = vec![
            Obstacle::Aabb { min: [0.0, 4.0], max: [10.0, 4.5] },
            Obstacle::Aabb { min: [0.0, 5.5], max: [10.0, 6.0] },
        ];
        let grid = HolonomicGrid::new(&room(walls), 0.25).unwrap();
        let f = grid.field([5.0, 5.0]);
        assert!(f.reachable());
        assert!(f.distance(5.0, 1.0).is_infinite());
        assert!(f.distance(9.0, 5.0).is_finite());
        // Deferred, a query in the sealed part reads +∞ at once: the grid's components say
        // it cannot be reached, so the Dijkstra does not run to its end to find out.
        let mut lazy = grid.empty_field();
        grid.field_deferred_into([5.0, 5.0], &mut lazy);
        grid.settle(&mut lazy, 5.0, 1.0);
        assert!(lazy.distance(5.0, 1.0).is_infinite());
        assert!(!lazy.is_complete());
        grid.settle(&mut lazy, 9.0, 5.0);
        assert_eq!(lazy.distance(9.0, 5.0).to_bits(), f.distance(9.0, 5.0).to_bits());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-6] {
            assert!(HolonomicGrid::new(&room(vec![]), bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_inscribed_disc_closes_narrow_gaps() {
        // A 0.6 m gap: open to a point, closed to a disc of radius 0.4.
        let walls = vec![
            Obstacle::Aabb { min: [4.8, 0.0], max: [5.2, 4.7] },
            Obstacle::Aabb { min: [4.8, 5.3], max: [5.2, 10.0] },
        ];
        let mut ws = room(walls);
        let point = HolonomicGrid::new(&ws, 0.1).unwrap();
        assert!(point.field([8.0, 5.0]).distance(2.0, 5.0).is_finite());
        ws.robot = Footprint::Disc { radius: 0.4 };
        let disc = HolonomicGrid::new(&ws, 0.1).unwrap();
        assert!((disc.disc_radius() - 0.4).abs() < 1e-12);
        assert!(disc.field([8.0, 5.0]).distance(2.0, 5.0).is_infinite());
    }
}
