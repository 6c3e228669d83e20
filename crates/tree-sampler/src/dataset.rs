//! The paper's dataset generation for one workspace (§IV): two-phase trees, then an
//! adaptive and a uniform set of training triplets drawn from the same trees.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rs_curves::ReedsShepp;
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, Workspace};

use crate::TreeError;
use crate::grow::{Neighbours, rs_length};
use crate::samples::{
    BranchRef, Forest, SamplerCounts, Triplet, adaptive_pick, adaptive_pick_indices, shuffle,
};
use crate::shorten::Shorten;
use crate::two_phase::{TwoPhaseTree, build_trees_with};

/// Random stream of the adaptive dataset's draws.
const ADAPTIVE_STREAM: u64 = 1;
/// Random stream of the uniform dataset's draws.
const UNIFORM_STREAM: u64 = 2;
/// Random stream of tree `i` is `TREE_STREAM + i`.
pub(crate) const TREE_STREAM: u64 = 16;
/// Cross-vertex attempts allowed per wanted cross-vertex pair before giving up.
const CROSS_ATTEMPTS_PER_PAIR: usize = 20;
/// Same-branch draws allowed per wanted pair (a draw fails only on a root-only tree).
const SAME_ATTEMPTS_PER_PAIR: usize = 4;

/// Everything that shapes one workspace's trees and triplets. Lengths marked "in units of
/// ρ" are multiplied by the turning radius given to [`generate_samples`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GenConfig {
    /// Two-phase trees per workspace, each from its own random seed pose. Default 4.
    pub trees: usize,
    /// Phase 1: random free poses each tree tries to reach from its root by one optimal RS
    /// curve; the collision-free prefix of each curve becomes a branch. Default 300.
    pub phase1_samples: usize,
    /// Phase 1: arc length between vertices along a branch, in units of ρ. Default 0.25.
    pub phase1_spacing_rho: f64,
    /// Phase 1: a vertex is kept only while its coverage cell holds fewer vertices than
    /// this (thins the crowd near the root). Default 2.
    pub phase1_per_cell: usize,
    /// Phase 2: RRT* iteration budget per tree. Default 30,000.
    pub phase2_iterations: usize,
    /// Phase 2 runs at least this many iterations even once the coverage target is met, so
    /// that rewiring brings the branch costs closer to optimal. Default 10,000.
    pub phase2_min_iterations: usize,
    /// Phase 2 stops once this fraction of the free coverage cells holds a vertex.
    /// Default 0.95.
    pub coverage_target: f64,
    /// Side of a coverage cell in x and y, in units of ρ. Default 0.5.
    pub coverage_cell_rho: f64,
    /// Heading bins of the coverage grid. Default 8.
    pub coverage_headings: usize,
    /// Phase 2: probability that a sample is drawn inside a random uncovered free cell
    /// rather than uniformly. Default 0.5.
    pub frontier_bias: f64,
    /// Phase 2: longest RRT* extension, in units of ρ. Default 1.0.
    pub max_extension_rho: f64,
    /// Phase 2: the RRT* neighbourhood. Default: `ScaledRadius { factor: 1.0 }`.
    pub neighbours: Neighbours,
    /// A tree whose coverage ends below this fraction (its root sat in a pocket it could
    /// not grow out of) is grown again from another random root, up to `reroot_tries`
    /// times; the best-covering attempt is kept. Default 0.05.
    pub reroot_below: f64,
    /// Extra roots tried for a tree under `reroot_below`; 0 keeps the first. Default 3.
    pub reroot_tries: usize,
    /// Triplets per workspace in each dataset (adaptive and uniform). Default 50,000 (the
    /// paper's figure).
    pub pairs: usize,
    /// Cross-vertex pairs join vertices closer than `alpha · ρ`. Default 1.5 (the paper's).
    pub alpha: f64,
    /// Fraction of the adaptive dataset that is cross-vertex pairs. Default 0.3.
    pub cross_fraction: f64,
    /// Fraction of the uniform dataset that is cross-vertex pairs (the paper's baseline
    /// has none). Default 0.0.
    pub uniform_cross_fraction: f64,
    /// The adaptive dataset picks its pairs of each kind from a pool this many times
    /// larger. Default 4.0.
    pub pool_factor: f64,
    /// Adaptive weights are `count(ratio bin)^-flatten`: 0 is uniform, 1 aims at a flat
    /// ratio histogram. Default 1.0.
    pub flatten: f64,
    /// Edges of the ratio (cost / Euclidean distance) bins used by the adaptive weights and
    /// the histograms. Default 1.0, 1.1, …, 3.0 (values ≥ 3 fall in one overflow bin).
    pub histogram_bins: Vec<f64>,
    /// Which ratio the adaptive weights flatten (the histograms stay on cost / Euclidean).
    /// Default [`RatioBasis::Euclidean`], the paper's.
    #[serde(skip_serializing_if = "RatioBasis::is_euclidean")]
    pub weigh_by: RatioBasis,
    /// Beyond the paper: a same-branch pair whose direct RS curve is collision-free gets
    /// its RS length as cost instead of the difference of tree costs. That length is the
    /// true cost-to-go (nothing is shorter than RS), while the tree's branch is only an
    /// upper bound: in free space, a median 3 % above RS on pairs more than 2ρ apart. Costs
    /// one RS curve and collision check per drawn pair. Default false (the paper's costs).
    pub shortcut: bool,
    /// Beyond the paper: once a tree is grown, every vertex, from the root outwards, may
    /// leave its parent for an ancestor up to this many levels higher when the RS curve from
    /// that ancestor is collision-free and shortens its branch (the shortest such candidate
    /// wins). The tree's branches, and so its same-branch costs, come closer to the true
    /// cost-to-go: RRT* only rewires within its neighbour radius. Costs up to this many RS
    /// lengths per vertex, and a collision check for each candidate that shortens.
    /// Default 0 (off, the paper's trees).
    #[serde(skip_serializing_if = "is_zero")]
    pub branch_shortcut_levels: usize,
    /// Beyond the paper: a drawn same-branch pair whose cost is above its RS length (its RS
    /// curve collides) gets the length of its tree branch shortened by RS shortcuts between
    /// poses along it ([`Shorten`]), when that is shorter. The pairs are drawn, and the
    /// adaptive weights computed, on the tree costs as before; only the picked pairs' costs
    /// fall. Default none (off, the paper's costs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shorten: Option<Shorten>,
}

/// The ratio whose histogram the adaptive dataset flattens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RatioBasis {
    /// `cost / Euclidean distance` (the paper's): turning-dominated short pairs and
    /// detours both score high.
    #[default]
    Euclidean,
    /// `cost / RS(s, t)` (beyond the paper): 1 wherever the obstacles do not lengthen the
    /// pair, so flattening it moves the picks toward the pairs the obstacles make detour.
    /// Costs one RS length per pooled pair.
    ReedsShepp,
}

impl RatioBasis {
    fn is_euclidean(&self) -> bool {
        *self == RatioBasis::Euclidean
    }
}

/// Keeps a default-off field out of serialised profiles, so that their fingerprints (and
/// the manifests that record them) stay what they were before the field existed.
#[allow(clippy::trivially_copy_pass_by_ref)] // serde's `skip_serializing_if` passes a reference
fn is_zero(v: &usize) -> bool {
    *v == 0
}

#[allow(clippy::trivially_copy_pass_by_ref)] // as `is_zero`
fn is_zero_u64(v: &u64) -> bool {
    *v == 0
}

impl Default for GenConfig {
    fn default() -> GenConfig {
        GenConfig {
            trees: 4,
            phase1_samples: 300,
            phase1_spacing_rho: 0.25,
            phase1_per_cell: 2,
            phase2_iterations: 30_000,
            phase2_min_iterations: 10_000,
            coverage_target: 0.95,
            coverage_cell_rho: 0.5,
            coverage_headings: 8,
            frontier_bias: 0.5,
            max_extension_rho: 1.0,
            neighbours: Neighbours::default(),
            reroot_below: 0.05,
            reroot_tries: 3,
            pairs: 50_000,
            alpha: 1.5,
            cross_fraction: 0.3,
            uniform_cross_fraction: 0.0,
            pool_factor: 4.0,
            flatten: 1.0,
            histogram_bins: (10..=30).map(|i| f64::from(i) / 10.0).collect(),
            weigh_by: RatioBasis::Euclidean,
            shortcut: false,
            branch_shortcut_levels: 0,
            shorten: None,
        }
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), TreeError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(TreeError::config(field, v, "must be finite and > 0"))
    }
}

fn fraction(field: &'static str, v: f64) -> Result<(), TreeError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(TreeError::config(field, v, "must lie in [0, 1]"))
    }
}

fn at_least_one(field: &'static str, v: usize) -> Result<(), TreeError> {
    if v >= 1 { Ok(()) } else { Err(TreeError::config(field, v, "must be at least 1")) }
}

impl GenConfig {
    /// Checks every field; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), TreeError> {
        at_least_one("trees", self.trees)?;
        positive("phase1_spacing_rho", self.phase1_spacing_rho)?;
        at_least_one("phase1_per_cell", self.phase1_per_cell)?;
        if self.phase2_min_iterations > self.phase2_iterations {
            return Err(TreeError::config(
                "phase2_min_iterations",
                self.phase2_min_iterations,
                "must not exceed phase2_iterations",
            ));
        }
        fraction("coverage_target", self.coverage_target)?;
        positive("coverage_cell_rho", self.coverage_cell_rho)?;
        at_least_one("coverage_headings", self.coverage_headings)?;
        fraction("frontier_bias", self.frontier_bias)?;
        positive("max_extension_rho", self.max_extension_rho)?;
        self.neighbours.validate()?;
        if let Some(s) = &self.shorten {
            s.validate()?;
        }
        fraction("reroot_below", self.reroot_below)?;
        at_least_one("pairs", self.pairs)?;
        positive("alpha", self.alpha)?;
        fraction("cross_fraction", self.cross_fraction)?;
        fraction("uniform_cross_fraction", self.uniform_cross_fraction)?;
        if !(self.pool_factor.is_finite() && self.pool_factor >= 1.0) {
            return Err(TreeError::config(
                "pool_factor",
                self.pool_factor,
                "must be finite and >= 1",
            ));
        }
        if !(self.flatten.is_finite() && self.flatten >= 0.0) {
            return Err(TreeError::config("flatten", self.flatten, "must be finite and >= 0"));
        }
        let b = &self.histogram_bins;
        if b.len() < 2 {
            return Err(TreeError::config(
                "histogram_bins",
                format!("{b:?}"),
                "needs at least two edges",
            ));
        }
        if b.iter().any(|e| !e.is_finite())
            || b.windows(2).any(|w| matches!(w, [lo, hi] if lo >= hi))
        {
            return Err(TreeError::config(
                "histogram_bins",
                format!("{b:?}"),
                "edges must be finite and increasing",
            ));
        }
        Ok(())
    }
}

/// What generating one workspace's samples did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenStats {
    /// Trees grown.
    pub trees: usize,
    /// Vertices over all trees.
    pub vertices: usize,
    /// Of which from phase 1 (optimal branches), roots included.
    pub phase1_vertices: usize,
    /// RRT* iterations phase 2 used over all trees.
    pub phase2_iterations: usize,
    /// Free cells of the coverage grid.
    pub free_cells: usize,
    /// Lowest coverage reached by a tree.
    pub min_coverage: f64,
    /// Trees grown again from another root because their first one covered too little.
    #[serde(default)]
    pub rerooted: usize,
    /// Vertices that moved to a higher ancestor (`GenConfig::branch_shortcut_levels`).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub branch_shortcuts: u64,
    /// Mean coverage over the trees.
    pub mean_coverage: f64,
    /// Cross-vertex pairs the adaptive dataset wanted but could not find (replaced by
    /// same-branch pairs).
    pub cross_shortfall: usize,
    /// Sampler counters over both datasets.
    pub sampler: SamplerCounts,
}

/// One workspace's two datasets, drawn from the same trees.
#[derive(Debug, Clone)]
pub struct WorkspaceSamples {
    /// Same-branch and cross-vertex pairs resampled to favour high cost/Euclidean ratios.
    pub adaptive: Vec<Triplet>,
    /// The paper's baseline: pairs drawn uniformly (same-branch only by default).
    pub uniform: Vec<Triplet>,
    /// How the trees and draws went.
    pub stats: GenStats,
}

/// Draws up to `n` same-branch triplets, each with the branch it came from.
fn draw_same(
    forest: &mut Forest<'_>,
    rs: &ReedsShepp,
    shortcut: Option<&CollisionChecker>,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Triplet>, Vec<BranchRef>), TreeError> {
    let mut from = Vec::with_capacity(n);
    let mut out = Vec::with_capacity(n);
    let mut attempts = 0;
    while out.len() < n && attempts < SAME_ATTEMPTS_PER_PAIR * n {
        attempts += 1;
        if let Some((t, f)) = forest.same_branch(rs, shortcut, rng)? {
            out.push(t);
            from.push(f);
        }
    }
    Ok((out, from))
}

/// Draws up to `n` cross-vertex triplets.
fn draw_cross(
    forest: &mut Forest<'_>,
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    radius: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Triplet>, TreeError> {
    let mut out = Vec::with_capacity(n);
    let mut attempts = 0;
    while out.len() < n && attempts < CROSS_ATTEMPTS_PER_PAIR * n {
        attempts += 1;
        if let Some(t) = forest.cross_vertex(rs, checker, radius, rng)? {
            out.push(t);
        }
    }
    Ok(out)
}

/// How one dataset is drawn.
struct Draw {
    /// Cross-vertex pairs wanted.
    n_cross: usize,
    /// Pool size per kind, as a multiple of the pairs picked.
    pool_factor: f64,
    /// Exponent of the inverse bin-count weights (0 = uniform pick).
    flatten: f64,
}

/// One dataset: `draw.n_cross` cross-vertex pairs (fewer if they cannot be found;
/// same-branch pairs make up the difference) and same-branch pairs, each kind picked from a
/// pool `pool_factor` times larger with weights `count(bin)^-flatten`. Returns the
/// triplets and the cross-vertex shortfall.
fn dataset(
    cfg: &GenConfig,
    forest: &mut Forest<'_>,
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    draw: &Draw,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Triplet>, usize), TreeError> {
    let radius = cfg.alpha * rs.rho();
    let pool_size = |n: usize| (n as f64 * draw.pool_factor).ceil() as usize;
    let cross_pool = draw_cross(forest, rs, checker, radius, pool_size(draw.n_cross), rng)?;
    let got_cross = draw.n_cross.min(cross_pool.len());
    let n_same = cfg.pairs - got_cross;
    let shortcut = cfg.shortcut.then_some(checker);
    let (same_pool, same_from) = draw_same(forest, rs, shortcut, pool_size(n_same), rng)?;
    if same_pool.len() < n_same {
        return Err(TreeError::NoPairs {
            vertices: forest.vertices(),
            wanted: n_same,
            found: same_pool.len(),
        });
    }
    let ratio = |t: &Triplet| match cfg.weigh_by {
        RatioBasis::Euclidean => t.ratio(),
        RatioBasis::ReedsShepp => t.rs_ratio(rs),
    };
    let picked =
        adaptive_pick_indices(&same_pool, n_same, &cfg.histogram_bins, draw.flatten, ratio, rng);
    let mut out = Vec::with_capacity(cfg.pairs);
    for i in picked {
        let (Some(&t), Some(&from)) = (same_pool.get(i), same_from.get(i)) else { continue };
        let mut t = t;
        if let Some(sh) = &cfg.shorten {
            forest.shorten(rs, checker, sh, &mut t, from)?;
        }
        out.push(t);
    }
    out.extend(adaptive_pick(
        &cross_pool,
        got_cross,
        &cfg.histogram_bins,
        draw.flatten,
        ratio,
        rng,
    ));
    shuffle(&mut out, rng);
    Ok((out, draw.n_cross - got_cross))
}

/// Grows `cfg.trees` two-phase trees in `workspace` and draws both datasets from them.
///
/// Pure and single-threaded: the result depends only on `(cfg, workspace, rho, seed)`,
/// whatever thread runs it; callers parallelise across workspaces.
pub fn generate_samples(
    cfg: &GenConfig,
    workspace: &Workspace,
    rho: f64,
    seed: u64,
) -> Result<WorkspaceSamples, TreeError> {
    cfg.validate()?;
    let rs = ReedsShepp::new(rho)?;
    let checker = CollisionChecker::new(workspace, rho)?;
    let (trees, free_cells) = build_trees_with(cfg, &rs, &checker, &workspace.bounds, seed)?;
    let mut forest = Forest::new(&trees, &workspace.bounds, rho);

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(ADAPTIVE_STREAM);
    let n_cross = (cfg.pairs as f64 * cfg.cross_fraction).round() as usize;
    let draw = Draw { n_cross, pool_factor: cfg.pool_factor, flatten: cfg.flatten };
    let (adaptive, cross_shortfall) = dataset(cfg, &mut forest, &rs, &checker, &draw, &mut rng)?;

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(UNIFORM_STREAM);
    let n_cross = (cfg.pairs as f64 * cfg.uniform_cross_fraction).round() as usize;
    let draw = Draw { n_cross, pool_factor: 1.0, flatten: 0.0 };
    let (uniform, _) = dataset(cfg, &mut forest, &rs, &checker, &draw, &mut rng)?;

    let stats = stats_of(&trees, free_cells, cross_shortfall, forest.counts);
    Ok(WorkspaceSamples { adaptive, uniform, stats })
}

fn stats_of(
    trees: &[TwoPhaseTree],
    free_cells: usize,
    cross_shortfall: usize,
    sampler: SamplerCounts,
) -> GenStats {
    let n = trees.len().max(1) as f64;
    GenStats {
        trees: trees.len(),
        vertices: trees.iter().map(|t| t.tree.len()).sum(),
        phase1_vertices: trees.iter().map(|t| t.phase1_vertices).sum(),
        phase2_iterations: trees.iter().map(|t| t.phase2_iterations).sum(),
        free_cells,
        min_coverage: trees.iter().map(|t| t.coverage).fold(1.0, f64::min),
        mean_coverage: trees.iter().map(|t| t.coverage).sum::<f64>() / n,
        rerooted: trees.iter().filter(|t| t.roots_tried > 1).count(),
        branch_shortcuts: trees.iter().map(|t| t.branch_shortcuts).sum(),
        cross_shortfall,
        sampler,
    }
}

/// Checks the dataset invariants on one triplet: finite poses and cost, cost at least the
/// obstacle-free Reeds-Shepp length minus 1e-9 (the length taken as the shorter of the two
/// directions, which are equal in exact arithmetic), both poses collision-free.
pub fn check_triplet(
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    t: &Triplet,
) -> Result<(), TreeError> {
    let bad = |reason: String| Err(TreeError::InvalidTriplet { reason });
    for (name, p) in [("s", &t.s), ("t", &t.t)] {
        if p.check_finite().is_err() {
            return bad(format!("{name} = {p:?} is not finite"));
        }
    }
    if !(t.cost.is_finite() && t.cost >= 0.0) {
        return bad(format!("cost {} is not a finite length", t.cost));
    }
    // The forward length first; the reverse one only when the forward one is not reached.
    let mut d = rs.distance(&t.s, &t.t)?;
    if t.cost < d - 1e-9 {
        d = rs_length(rs, &t.s, &t.t)?;
    }
    if t.cost < d - 1e-9 {
        return bad(format!(
            "cost {} is below the Reeds-Shepp length {d} of {:?} -> {:?}",
            t.cost, t.s, t.t
        ));
    }
    for (name, p) in [("s", &t.s), ("t", &t.t)] {
        if !checker.pose_free(p) {
            return bad(format!("{name} = {p:?} is in collision or outside the bounds"));
        }
    }
    Ok(())
}
