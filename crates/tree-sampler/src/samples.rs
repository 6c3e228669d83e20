//! Training triplets and the pair samplers over a forest of two-phase trees: same-branch
//! pairs (cost = difference of tree costs), cross-vertex pairs (cost = a collision-free RS
//! curve between vertices closer than α·ρ) and the adaptive, ratio-flattening resampling.

use rand::Rng;
use rand::seq::SliceRandom;
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use world::{Bounds, CollisionChecker};

use crate::TreeError;
use crate::grow::rs_path;
use crate::histogram::slot;
use crate::index::PoseIndex;
use crate::shorten::{Shorten, shorten_branch};
use crate::two_phase::TwoPhaseTree;

/// How a triplet was obtained. The discriminant is what datasets store.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleKind {
    /// Two vertices on one root-to-leaf branch; cost = difference of their tree costs, or
    /// their RS length when [`GenConfig::shortcut`](crate::GenConfig::shortcut) is set and
    /// their RS curve is collision-free.
    SameBranch = 0,
    /// Two vertices closer than α·ρ joined by a collision-free RS curve; cost = its length.
    CrossVertex = 1,
}

impl SampleKind {
    /// The stored code of this kind.
    #[must_use]
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The kind stored as `code`, if any.
    #[must_use]
    pub fn from_code(code: u8) -> Option<SampleKind> {
        match code {
            0 => Some(SampleKind::SameBranch),
            1 => Some(SampleKind::CrossVertex),
            _ => None,
        }
    }
}

/// One training example: the cost to go from `s` to `t` (the same from `t` to `s`: the car
/// is reversible).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Triplet {
    /// Source pose.
    pub s: Pose,
    /// Target pose.
    pub t: Pose,
    /// Length of a collision-free path from `s` to `t`, metres; never below RS(s, t).
    pub cost: f64,
    /// Which sampler produced it.
    pub kind: SampleKind,
}

impl Triplet {
    /// Euclidean distance between the positions of `s` and `t`.
    #[must_use]
    pub fn euclidean(&self) -> f64 {
        self.s.distance(&self.t)
    }

    /// `cost / euclidean`, +∞ when the positions coincide. The invariant cost ≥ RS ≥
    /// Euclidean makes it at least 1; a value that rounding leaves within 1e-9 below 1
    /// (straight same-branch pairs) is reported as 1.
    #[must_use]
    pub fn ratio(&self) -> f64 {
        let e = self.euclidean();
        if e <= 0.0 {
            return f64::INFINITY;
        }
        snap_to_one(self.cost / e)
    }

    /// `cost / RS(s, t)`: 1 where the obstacles do not lengthen the pair (up to the tree's
    /// slack), above where they make it detour; infinite where the RS length is 0 or
    /// cannot be computed, as [`Triplet::ratio`] for a zero distance.
    pub fn rs_ratio(&self, rs: &ReedsShepp) -> f64 {
        match rs.distance(&self.s, &self.t) {
            Ok(d) if d > 0.0 => snap_to_one(self.cost / d),
            _ => f64::INFINITY,
        }
    }
}

/// A cost ratio to a lower bound, with rounding's hair below 1 taken up to 1.
fn snap_to_one(r: f64) -> f64 {
    if (1.0 - 1e-9..1.0).contains(&r) { 1.0 } else { r }
}

/// Counters of the samplers, for the generation statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SamplerCounts {
    /// Cross-vertex attempts made.
    pub cross_attempts: u64,
    /// Attempts whose vertex had no other vertex within α·ρ.
    pub cross_no_neighbour: u64,
    /// Attempts whose RS curve collided (discarded, as the paper does).
    pub cross_collisions: u64,
    /// Costs raised to the RS length because rounding left them a hair below it.
    pub costs_raised: u64,
    /// Same-branch costs lowered to the RS length because the RS curve between the two
    /// vertices is collision-free (only with [`GenConfig::shortcut`](crate::GenConfig::shortcut)).
    #[serde(default)]
    pub costs_shortcut: u64,
    /// Same-branch costs lowered by shortcuts along the branch (only with
    /// [`GenConfig::shorten`](crate::GenConfig::shorten)).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub costs_shortened: u64,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's `skip_serializing_if` passes a reference
fn is_zero_u64(v: &u64) -> bool {
    *v == 0
}

/// Where a same-branch pair came from: the tree, and the ancestor and descendant vertex.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BranchRef {
    tree: usize,
    ancestor: usize,
    descendant: usize,
}

/// Rejection draws allowed when picking a cross-vertex partner in the α·ρ disc.
const NEIGHBOUR_TRIES: usize = 16;

/// Relative slack between a tree cost and the RS length above which a cost below the RS
/// length is a bug rather than rounding.
const SETTLE_TOLERANCE: f64 = 1e-6;

/// Relative margin by which a tree cost must exceed the RS length before the shortcut
/// replaces it (below it the two agree up to rounding, and the collision check is skipped).
const SHORTCUT_SLACK: f64 = 1e-9;

/// All vertices of a workspace's trees, indexed for both samplers.
pub(crate) struct Forest<'a> {
    trees: &'a [TwoPhaseTree],
    /// First global id of each tree.
    offsets: Vec<usize>,
    depths: Vec<Vec<u32>>,
    /// `cum[g]` = number of (ancestor, descendant) pairs ending at global ids `0..=g`.
    cum: Vec<u64>,
    index: PoseIndex,
    pub(crate) counts: SamplerCounts,
}

impl<'a> Forest<'a> {
    pub(crate) fn new(trees: &'a [TwoPhaseTree], bounds: &Bounds, rho: f64) -> Forest<'a> {
        let mut offsets = Vec::with_capacity(trees.len());
        let mut depths = Vec::with_capacity(trees.len());
        let mut cum = Vec::new();
        let mut index = PoseIndex::new(bounds.xmin, bounds.xmax, bounds.ymin, bounds.ymax, rho);
        let mut total = 0u64;
        for t in trees {
            offsets.push(cum.len());
            let d = t.tree.depths();
            for (v, &dv) in d.iter().enumerate() {
                total += u64::from(dv);
                if let Some(p) = t.tree.pose(v) {
                    index.insert(cum.len() as u32, &p);
                }
                cum.push(total);
            }
            depths.push(d);
        }
        Forest { trees, offsets, depths, cum, index, counts: SamplerCounts::default() }
    }

    /// Total vertices over all trees.
    pub(crate) fn vertices(&self) -> usize {
        self.cum.len()
    }

    /// Number of (ancestor, descendant) pairs over all trees.
    pub(crate) fn branch_pairs(&self) -> u64 {
        self.cum.last().copied().unwrap_or(0)
    }

    /// (tree, local vertex) of a global id.
    fn locate(&self, g: usize) -> Option<(usize, usize)> {
        let t = self.offsets.partition_point(|&o| o <= g).checked_sub(1)?;
        Some((t, g - self.offsets.get(t)?))
    }

    fn pose(&self, g: usize) -> Option<Pose> {
        let (t, v) = self.locate(g)?;
        self.trees.get(t)?.tree.pose(v)
    }

    /// Raises `cost` to RS(s, t) when rounding left it just below; errors when it is
    /// clearly below (a bug).
    fn settle(&mut self, rs: &ReedsShepp, s: &Pose, t: &Pose, cost: f64) -> Result<f64, TreeError> {
        // One direction first: when the cost already reaches it, the shorter of the two
        // directions is reached too.
        let forward = rs.distance(s, t)?;
        if cost >= forward {
            return Ok(cost);
        }
        let d = forward.min(rs.distance(t, s)?);
        if cost >= d {
            return Ok(cost);
        }
        if cost < d - SETTLE_TOLERANCE * d.max(1.0) {
            return Err(TreeError::Inconsistent {
                reason: format!(
                    "pair cost {cost} is below its Reeds-Shepp length {d} for {s:?} -> {t:?}"
                ),
            });
        }
        self.counts.costs_raised += 1;
        Ok(d)
    }

    /// The RS length of `s → t` when it is below `cost` and its curve is collision-free
    /// (the true cost-to-go is never below it, so it is then exact), else `cost`.
    fn shortcut(
        &mut self,
        rs: &ReedsShepp,
        checker: &CollisionChecker,
        s: &Pose,
        t: &Pose,
        cost: f64,
    ) -> Result<f64, TreeError> {
        // `settle` measured this curve by length only; the collision check needs the curve.
        // (Settling against this path's length instead would save that work but move some
        // rounding-level costs, so datasets would no longer match earlier runs byte for byte.)
        let path = rs_path(rs, s, t)?;
        let d = path.length();
        if cost <= d * (1.0 + SHORTCUT_SLACK) || !checker.path_free(s, &path) {
            return Ok(cost);
        }
        self.counts.costs_shortcut += 1;
        Ok(d)
    }

    /// A pair drawn uniformly among all (ancestor, descendant) vertex pairs of the trees,
    /// in random order. With a `shortcut` checker, a cost above the RS length drops to it
    /// when the RS curve is collision-free.
    pub(crate) fn same_branch(
        &mut self,
        rs: &ReedsShepp,
        shortcut: Option<&CollisionChecker>,
        rng: &mut impl Rng,
    ) -> Result<Option<(Triplet, BranchRef)>, TreeError> {
        let total = self.branch_pairs();
        if total == 0 {
            return Ok(None);
        }
        let r = rng.random_range(0..total);
        let g = self.cum.partition_point(|&c| c <= r);
        let Some((ti, v)) = self.locate(g) else { return Ok(None) };
        let (Some(tree), Some(depth)) =
            (self.trees.get(ti), self.depths.get(ti).and_then(|d| d.get(v)).copied())
        else {
            return Ok(None);
        };
        let tree = &tree.tree;
        if depth == 0 {
            return Ok(None);
        }
        let up = rng.random_range(1..=depth);
        let mut a = v;
        for _ in 0..up {
            match tree.parent(a) {
                Some(p) => a = p,
                None => break,
            }
        }
        let (Some(pa), Some(pv)) = (tree.pose(a), tree.pose(v)) else { return Ok(None) };
        let cost = tree.cost(v) - tree.cost(a);
        let (s, t) = if rng.random::<bool>() { (pa, pv) } else { (pv, pa) };
        let mut cost = self.settle(rs, &s, &t, cost)?;
        if let Some(checker) = shortcut {
            cost = self.shortcut(rs, checker, &s, &t, cost)?;
        }
        let from = BranchRef { tree: ti, ancestor: a, descendant: v };
        Ok(Some((Triplet { s, t, cost, kind: SampleKind::SameBranch }, from)))
    }

    /// Lowers `triplet`'s cost to the shortest chain that shortcuts along its branch find
    /// ([`crate::shorten`]), when that beats it; pairs already at their RS length are left
    /// as they are.
    pub(crate) fn shorten(
        &mut self,
        rs: &ReedsShepp,
        checker: &CollisionChecker,
        cfg: &Shorten,
        triplet: &mut Triplet,
        from: BranchRef,
    ) -> Result<(), TreeError> {
        if triplet.cost <= rs.distance(&triplet.s, &triplet.t)? * (1.0 + SHORTCUT_SLACK) {
            return Ok(());
        }
        let Some(tree) = self.trees.get(from.tree) else { return Ok(()) };
        let tree = &tree.tree;
        let branch = tree.branch(from.descendant);
        let Some(k) = branch.iter().position(|&u| u == from.ancestor) else { return Ok(()) };
        let chain: Vec<Pose> = branch.iter().skip(k).filter_map(|&u| tree.pose(u)).collect();
        if let Some(len) = shorten_branch(rs, checker, cfg, &chain, triplet.cost)? {
            // A chain of exact RS curves is never shorter than the RS length, but rounding
            // could leave it a hair below; settle it as the tree costs are.
            let (s, t) = (triplet.s, triplet.t);
            triplet.cost = self.settle(rs, &s, &t, len)?;
            self.counts.costs_shortened += 1;
        }
        Ok(())
    }

    /// One cross-vertex attempt: a uniform vertex, a uniform other vertex within Euclidean
    /// distance `radius` (by rejection; an attempt with no partner after a few draws counts
    /// as having none), costed by their RS curve if it is collision-free.
    pub(crate) fn cross_vertex(
        &mut self,
        rs: &ReedsShepp,
        checker: &CollisionChecker,
        radius: f64,
        rng: &mut impl Rng,
    ) -> Result<Option<Triplet>, TreeError> {
        self.counts.cross_attempts += 1;
        let n = self.vertices();
        if n < 2 {
            self.counts.cross_no_neighbour += 1;
            return Ok(None);
        }
        let u = rng.random_range(0..n);
        let Some(pu) = self.pose(u) else { return Ok(None) };
        let Some((_, pv)) = self.index.random_within(&pu, radius, u as u32, NEIGHBOUR_TRIES, rng)
        else {
            self.counts.cross_no_neighbour += 1;
            return Ok(None);
        };
        let (s, t) = if rng.random::<bool>() { (pu, pv) } else { (pv, pu) };
        let path = rs_path(rs, &s, &t)?;
        if path.length() < 1e-9 {
            self.counts.cross_no_neighbour += 1;
            return Ok(None);
        }
        if !checker.path_free(&s, &path) {
            self.counts.cross_collisions += 1;
            return Ok(None);
        }
        // The cost is an RS path length, the shorter of both directions: no settling needed.
        Ok(Some(Triplet { s, t, cost: path.length(), kind: SampleKind::CrossVertex }))
    }
}

/// Picks `n` of `pool` without replacement, each with weight `count(bin)^-flatten` where
/// `count(bin)` is how many pool members share the bin of their `ratio` (Efraimidis-Spirakis
/// keys). `flatten = 0` is a uniform pick; `flatten = 1` aims at a flat ratio histogram.
pub(crate) fn adaptive_pick(
    pool: &[Triplet],
    n: usize,
    edges: &[f64],
    flatten: f64,
    ratio: impl Fn(&Triplet) -> f64,
    rng: &mut impl Rng,
) -> Vec<Triplet> {
    adaptive_pick_indices(pool, n, edges, flatten, ratio, rng)
        .into_iter()
        .filter_map(|i| pool.get(i).copied())
        .collect()
}

/// [`adaptive_pick`]'s choice as indices into `pool`, increasing.
pub(crate) fn adaptive_pick_indices(
    pool: &[Triplet],
    n: usize,
    edges: &[f64],
    flatten: f64,
    ratio: impl Fn(&Triplet) -> f64,
    rng: &mut impl Rng,
) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    if pool.len() <= n {
        return (0..pool.len()).collect();
    }
    // A uniform pick needs no ratios (and computes none: the RS basis costs a length each).
    let slots: Vec<usize> = if flatten == 0.0 {
        vec![0; pool.len()]
    } else {
        pool.iter().map(|t| slot(edges, ratio(t))).collect()
    };
    let mut counts = vec![0u64; edges.len() + 1];
    for &s in &slots {
        if let Some(c) = counts.get_mut(s) {
            *c += 1;
        }
    }
    let mut keys: Vec<(f64, usize)> = slots
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let c = counts.get(s).copied().unwrap_or(1).max(1) as f64;
            let w = c.powf(-flatten);
            let u: f64 = 1.0 - rng.random::<f64>();
            (u.ln() / w, i)
        })
        .collect();
    // The n largest keys win; ties broken by index, so the pick is deterministic.
    keys.select_nth_unstable_by(n - 1, |a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut chosen: Vec<usize> = keys.iter().take(n).map(|&(_, i)| i).collect();
    chosen.sort_unstable();
    chosen
}

/// Shuffles triplets in place (deterministic in the rng).
pub(crate) fn shuffle(triplets: &mut [Triplet], rng: &mut impl Rng) {
    triplets.shuffle(rng);
}
