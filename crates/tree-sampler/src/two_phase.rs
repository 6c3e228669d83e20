//! The paper's two-phase trees (§IV-A): phase 1 grows optimal collision-free Reeds-Shepp
//! branches from a seed pose; phase 2 runs RRT* from that tree into the C-space phase 1 did
//! not reach, rewiring only its own vertices, until a coverage target or a budget is met.
//!
//! Coverage is measured on a grid over (x, y, θ): a cell is *free* when the pose at its
//! centre is collision-free, and *covered* when it holds at least one vertex. The coverage
//! of a tree is the fraction of free cells it covers.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp, RsPath, advance};
use std::f64::consts::PI;
use world::{Bounds, CollisionChecker};

use crate::TreeError;
use crate::dataset::GenConfig;
use crate::grow::{Grower, free_pose, uniform_pose};
use crate::tree::Tree;

/// Tries allowed to find a free pose before the workspace counts as full.
pub(crate) const FREE_POSE_TRIES: usize = 10_000;

/// The (x, y, θ) coverage grid of one workspace.
#[derive(Debug, Clone)]
pub(crate) struct Coverage {
    xmin: f64,
    ymin: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    nh: usize,
    count: Vec<u32>,
    /// Free cells that hold no vertex yet.
    uncovered: Vec<u32>,
    /// Position of each cell in `uncovered`, `u32::MAX` when absent.
    slot: Vec<u32>,
    free_cells: usize,
}

impl Coverage {
    /// The grid of `bounds` with square cells of side `cell` and `nh` heading bins; a cell's
    /// freedom is decided by the pose at its centre.
    pub(crate) fn new(
        checker: &CollisionChecker,
        bounds: &Bounds,
        cell: f64,
        nh: usize,
    ) -> Coverage {
        let nx = (((bounds.xmax - bounds.xmin) / cell).ceil() as usize).max(1);
        let ny = (((bounds.ymax - bounds.ymin) / cell).ceil() as usize).max(1);
        let nh = nh.max(1);
        let n = nx * ny * nh;
        let mut cov = Coverage {
            xmin: bounds.xmin,
            ymin: bounds.ymin,
            cell,
            nx,
            ny,
            nh,
            count: vec![0; n],
            uncovered: Vec::new(),
            slot: vec![u32::MAX; n],
            free_cells: 0,
        };
        for i in 0..n {
            if checker.pose_free(&cov.centre(i)) {
                if let Some(s) = cov.slot.get_mut(i) {
                    *s = cov.uncovered.len() as u32;
                }
                cov.uncovered.push(i as u32);
            }
        }
        cov.free_cells = cov.uncovered.len();
        cov
    }

    fn heading_width(&self) -> f64 {
        2.0 * PI / self.nh as f64
    }

    /// The lower corner of cell `i` and its heading range start.
    fn corner(&self, i: usize) -> (f64, f64, f64) {
        let h = i % self.nh;
        let xy = i / self.nh;
        let (ix, iy) = (xy % self.nx, xy / self.nx);
        (
            self.xmin + ix as f64 * self.cell,
            self.ymin + iy as f64 * self.cell,
            -PI + h as f64 * self.heading_width(),
        )
    }

    fn centre(&self, i: usize) -> Pose {
        let (x, y, t) = self.corner(i);
        Pose::new(x + 0.5 * self.cell, y + 0.5 * self.cell, t + 0.5 * self.heading_width())
    }

    fn cell_of(&self, p: &Pose) -> Option<usize> {
        let fx = ((p.x - self.xmin) / self.cell).floor();
        let fy = ((p.y - self.ymin) / self.cell).floor();
        let fh = ((p.theta + PI) / self.heading_width()).floor();
        if !(fx >= 0.0 && fy >= 0.0 && fh.is_finite()) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        if ix >= self.nx || iy >= self.ny {
            return None;
        }
        let h = (fh.max(0.0) as usize).min(self.nh - 1);
        Some((iy * self.nx + ix) * self.nh + h)
    }

    /// Vertices recorded in `p`'s cell.
    pub(crate) fn count(&self, p: &Pose) -> u32 {
        self.cell_of(p).and_then(|i| self.count.get(i).copied()).unwrap_or(0)
    }

    /// Records a vertex at `p`.
    pub(crate) fn add(&mut self, p: &Pose) {
        let Some(i) = self.cell_of(p) else { return };
        if let Some(c) = self.count.get_mut(i) {
            *c += 1;
        }
        let pos = self.slot.get(i).copied().unwrap_or(u32::MAX);
        if pos != u32::MAX {
            // Swap-remove the cell from the uncovered list.
            let pos = pos as usize;
            self.uncovered.swap_remove(pos);
            if let Some(&moved) = self.uncovered.get(pos)
                && let Some(s) = self.slot.get_mut(moved as usize)
            {
                *s = pos as u32;
            }
            if let Some(s) = self.slot.get_mut(i) {
                *s = u32::MAX;
            }
        }
    }

    /// Free cells in the grid.
    pub(crate) fn free_cells(&self) -> usize {
        self.free_cells
    }

    /// Fraction of free cells that hold a vertex (1 when there are no free cells).
    pub(crate) fn fraction(&self) -> f64 {
        if self.free_cells == 0 {
            return 1.0;
        }
        (self.free_cells - self.uncovered.len()) as f64 / self.free_cells as f64
    }

    /// A uniform pose inside a uniformly chosen uncovered free cell.
    pub(crate) fn uncovered_pose(&self, rng: &mut impl Rng) -> Option<Pose> {
        if self.uncovered.is_empty() {
            return None;
        }
        let i = *self.uncovered.get(rng.random_range(0..self.uncovered.len()))? as usize;
        let (x, y, t) = self.corner(i);
        Some(Pose::new(
            x + self.cell * rng.random::<f64>(),
            y + self.cell * rng.random::<f64>(),
            t + self.heading_width() * rng.random::<f64>(),
        ))
    }
}

/// One constant-curvature piece of an RS path, placed along the path.
struct Piece {
    s0: f64,
    s1: f64,
    start: Pose,
    curvature: f64,
    sign: f64,
}

/// The pieces of `path` driven from `start`, with their start poses.
fn pieces(path: &RsPath, start: &Pose, rho: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(path.segments().len());
    let mut pose = *start;
    let mut s = 0.0;
    for seg in path.segments() {
        let len = seg.length.abs();
        if len <= 0.0 {
            continue;
        }
        let curvature = seg.kind.curvature(rho);
        out.push(Piece { s0: s, s1: s + len, start: pose, curvature, sign: seg.length.signum() });
        pose = advance(&pose, curvature, seg.length);
        s += len;
    }
    out
}

/// The pose at arc length `s` along the pieces.
fn pose_at(pieces: &[Piece], s: f64) -> Option<Pose> {
    let p = pieces.iter().find(|p| s <= p.s1).or(pieces.last())?;
    Some(advance(&p.start, p.curvature, p.sign * (s.min(p.s1) - p.s0)))
}

/// Whether the stretch `[a, b]` of the pieces is collision-free, checked exactly arc by arc.
fn stretch_free(checker: &CollisionChecker, pieces: &[Piece], a: f64, b: f64) -> bool {
    for p in pieces {
        let lo = a.max(p.s0);
        let hi = b.min(p.s1);
        if hi <= lo {
            continue;
        }
        let from = advance(&p.start, p.curvature, p.sign * (lo - p.s0));
        if !checker.arc_free(&from, p.curvature, p.sign * (hi - lo)) {
            return false;
        }
    }
    true
}

/// A tree grown in two phases, and how it was grown.
#[derive(Debug, Clone)]
pub struct TwoPhaseTree {
    /// The tree; vertices `0..phase1_vertices` come from phase 1 (optimal branches).
    pub tree: Tree,
    /// Number of vertices from phase 1, the root included.
    pub phase1_vertices: usize,
    /// RRT* iterations phase 2 used.
    pub phase2_iterations: usize,
    /// Fraction of the free coverage cells holding a vertex at the end.
    pub coverage: f64,
    /// Roots tried for this tree's slot (1 unless the first covered less than
    /// `reroot_below`); the kept tree is the best-covering one.
    pub roots_tried: usize,
    /// Vertices that the branch shortcut moved to a higher ancestor.
    pub branch_shortcuts: u64,
}

/// Grows one two-phase tree from `root`. Deterministic in `(cfg, workspace, rho, root, rng)`.
pub(crate) fn grow_tree(
    cfg: &GenConfig,
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    bounds: &Bounds,
    base_coverage: &Coverage,
    root: Pose,
    rng: &mut ChaCha8Rng,
) -> Result<TwoPhaseTree, TreeError> {
    let rho = rs.rho();
    let mut g = Grower::new(rs, checker, bounds, root);
    let mut cov = base_coverage.clone();
    cov.add(&root);

    // Phase 1: prefixes of optimal RS curves from the root are optimal branches as long as
    // they stay collision-free; keep vertices every `phase1_spacing`, thinned per cell.
    let spacing = cfg.phase1_spacing_rho * rho;
    for _ in 0..cfg.phase1_samples {
        let q = free_pose(checker, bounds, rng, FREE_POSE_TRIES)?;
        let path = rs.shortest_path(&root, &q)?;
        let ps = pieces(&path, &root, rho);
        let total = ps.last().map_or(0.0, |p| p.s1);
        let (mut last_id, mut last_s, mut prev_s) = (0usize, 0.0f64, 0.0f64);
        let mut k = 1u32;
        while prev_s < total {
            let s = (f64::from(k) * spacing).min(total);
            k += 1;
            if !stretch_free(checker, &ps, prev_s, s) {
                break;
            }
            prev_s = s;
            let Some(p) = pose_at(&ps, s) else { break };
            if cov.count(&p) < cfg.phase1_per_cell as u32 {
                last_id = g.insert(p, last_id, s - last_s);
                last_s = s;
                cov.add(&p);
            }
        }
    }
    let phase1_vertices = g.tree.len();

    // Phase 2: RRT* into what phase 1 missed, biased towards uncovered cells; only its own
    // vertices are rewired, so the optimal phase-1 branches stay as they are. It stops at the
    // coverage target (after a minimum of iterations that refine costs) or at the budget.
    let max_extension = cfg.max_extension_rho * rho;
    let mut phase2_iterations = 0;
    while phase2_iterations < cfg.phase2_iterations
        && (phase2_iterations < cfg.phase2_min_iterations || cov.fraction() < cfg.coverage_target)
    {
        phase2_iterations += 1;
        let sample = if rng.random::<f64>() < cfg.frontier_bias {
            cov.uncovered_pose(rng).unwrap_or_else(|| uniform_pose(bounds, rng))
        } else {
            uniform_pose(bounds, rng)
        };
        if let Some(v) = g.extend_star(&sample, max_extension, &cfg.neighbours, phase1_vertices)?
            && let Some(p) = g.tree.pose(v)
        {
            cov.add(&p);
        }
    }
    let mut tree = g.tree;
    let branch_shortcuts = shortcut_branches(&mut tree, rs, checker, cfg.branch_shortcut_levels)?;
    tree.refresh_costs();
    Ok(TwoPhaseTree {
        tree,
        phase1_vertices,
        phase2_iterations,
        coverage: cov.fraction(),
        roots_tried: 1,
        branch_shortcuts,
    })
}

/// Relative gain a shortcut must make on a vertex's cost (below it the two branches agree
/// up to rounding and nothing moves).
const BRANCH_SHORTCUT_GAIN: f64 = 1e-9;

/// Moves every vertex, from the root outwards, to the ancestor at most `levels` above its
/// parent whose collision-free RS curve gives it the lowest cost, when that beats its own
/// branch; returns how many moved. Costs stay valid upper bounds: each new edge is a
/// checked curve. Deterministic: the vertices are visited breadth first from the root, as
/// the tree stood before the pass. That order stays topological while vertices move, since
/// a vertex only ever moves to one of its ancestors.
fn shortcut_branches(
    tree: &mut Tree,
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    levels: usize,
) -> Result<u64, TreeError> {
    if levels == 0 {
        return Ok(0);
    }
    // Costs are kept current in that order: a vertex's ancestors, old or new, come before
    // it, so their costs are final by the time it is visited.
    let mut order = Vec::with_capacity(tree.len());
    order.push(0u32);
    let mut head = 0;
    while let Some(&u) = order.get(head) {
        head += 1;
        order.extend_from_slice(tree.children(u as usize));
    }
    let mut cost = vec![0.0f64; tree.len()];
    let mut candidates: Vec<(f64, usize)> = Vec::with_capacity(levels);
    let mut moved = 0;
    for &v in order.iter().skip(1) {
        let v = v as usize;
        let (Some(parent), Some(pv)) = (tree.parent(v), tree.pose(v)) else { continue };
        let own = cost.get(parent).copied().unwrap_or(f64::INFINITY) + tree.edge_length(v);
        candidates.clear();
        let mut a = parent;
        for _ in 0..levels {
            let Some(up) = tree.parent(a) else { break };
            a = up;
            let Some(pa) = tree.pose(a) else { break };
            let via = cost.get(a).copied().unwrap_or(f64::INFINITY) + rs.distance(&pa, &pv)?;
            if via < own * (1.0 - BRANCH_SHORTCUT_GAIN) {
                candidates.push((via, a));
            }
        }
        // Shortest first; the first collision-free candidate is the best one.
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut best = None;
        for &(_, a) in &candidates {
            let Some(pa) = tree.pose(a) else { continue };
            let path = rs.shortest_path(&pa, &pv)?;
            if checker.path_free(&pa, &path) {
                best = Some((a, path.length()));
                break;
            }
        }
        let new_cost = match best {
            Some((a, edge)) => {
                tree.relink(v, a, edge);
                moved += 1;
                cost.get(a).copied().unwrap_or(f64::INFINITY) + edge
            }
            None => own,
        };
        if let Some(c) = cost.get_mut(v) {
            *c = new_cost;
        }
    }
    Ok(moved)
}

/// Grows `cfg.trees` two-phase trees in `workspace`, each from its own random free seed
/// pose. Deterministic in `(cfg, workspace, rho, seed)`.
pub fn build_trees(
    cfg: &GenConfig,
    workspace: &world::Workspace,
    rho: f64,
    seed: u64,
) -> Result<Vec<TwoPhaseTree>, TreeError> {
    cfg.validate()?;
    let rs = ReedsShepp::new(rho)?;
    let checker = CollisionChecker::new(workspace, rho)?;
    Ok(build_trees_with(cfg, &rs, &checker, &workspace.bounds, seed)?.0)
}

/// [`build_trees`] with a ready checker; also returns the number of free coverage cells.
pub(crate) fn build_trees_with(
    cfg: &GenConfig,
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    bounds: &Bounds,
    seed: u64,
) -> Result<(Vec<TwoPhaseTree>, usize), TreeError> {
    let rho = rs.rho();
    let coverage =
        Coverage::new(checker, bounds, cfg.coverage_cell_rho * rho, cfg.coverage_headings);
    let mut trees = Vec::with_capacity(cfg.trees);
    for i in 0..cfg.trees {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(crate::dataset::TREE_STREAM + i as u64);
        let mut best: Option<TwoPhaseTree> = None;
        let mut tried = 0;
        while tried <= cfg.reroot_tries {
            tried += 1;
            let root = free_pose(checker, bounds, &mut rng, FREE_POSE_TRIES)?;
            let tree = grow_tree(cfg, rs, checker, bounds, &coverage, root, &mut rng)?;
            let enough = tree.coverage >= cfg.reroot_below;
            if best.as_ref().is_none_or(|b| tree.coverage > b.coverage) {
                best = Some(tree);
            }
            if enough {
                break;
            }
        }
        if let Some(tree) = best {
            trees.push(TwoPhaseTree { roots_tried: tried, ..tree });
        }
    }
    Ok((trees, coverage.free_cells()))
}
