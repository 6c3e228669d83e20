//! Training and validation data: where workspaces come from ([`SampleSource`], implemented
//! for a `dataset_io::Dataset` and for in-memory samples), their conversion to network
//! input through the `features` module, and the seeded choice of pairs.

use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rs_curves::{Pose, ReedsShepp};

use crate::features::{CostScale, FeatureEncoding, PAIR_FEATURES};
use crate::step::WorkItem;
use crate::{HeadKind, Inputs, Loss, ModelConfig, NetError};

/// One workspace with its pairs, as a data source provides it.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceSamples {
    /// Global workspace index.
    pub index: u32,
    /// The workspace's bounds (the feature encoding normalises by them).
    pub bounds: world::Bounds,
    /// Turning radius the costs were computed with.
    pub rho: f64,
    /// Whether the workspace has no obstacles (then the true cost is the RS distance).
    pub obstacle_free: bool,
    /// Obstacle point cloud in [0, 1]².
    pub points: Vec<[f32; 2]>,
    /// Pairs `x0, y0, θ0, x1, y1, θ1`.
    pub pairs: Vec<[f64; 6]>,
    /// Cost-to-go of each pair, metres.
    pub costs: Vec<f64>,
    /// The workspace itself, which [`Inputs::Geodesic`] needs for its distance fields
    /// (`None`: only the bounds and the point cloud are known).
    pub workspace: Option<world::Workspace>,
}

impl WorkspaceSamples {
    /// The samples of one workspace entry of a dataset.
    #[must_use]
    pub fn from_entry(
        entry: &dataset_io::WorkspaceEntry,
        pairs: Vec<[f64; 6]>,
        costs: Vec<f64>,
    ) -> Self {
        WorkspaceSamples {
            index: entry.index,
            bounds: entry.workspace.bounds,
            rho: entry.rho,
            obstacle_free: entry.workspace.obstacles.is_empty(),
            points: entry.points.clone(),
            pairs,
            costs,
            workspace: Some(entry.workspace.clone()),
        }
    }
}

/// A source of workspaces, read a group (a dataset shard) at a time.
pub trait SampleSource: Sync {
    /// A name for messages (the dataset folder).
    fn name(&self) -> String;
    /// The workspace indices of every group, in a fixed order.
    fn groups(&self) -> Vec<Vec<u32>>;
    /// Reads one group.
    fn load_group(&self, group: usize) -> Result<Vec<WorkspaceSamples>, NetError>;
}

/// The first `count` workspaces (by global index) of another source: a smaller training
/// set from the same dataset, for learning curves over the number of workspaces.
pub struct FirstWorkspaces<'a> {
    source: &'a dyn SampleSource,
    count: usize,
    /// The highest kept global index plus one.
    end: u32,
}

impl<'a> FirstWorkspaces<'a> {
    /// The workspaces of `source` whose global index is among its `count` lowest.
    #[must_use]
    pub fn new(source: &'a dyn SampleSource, count: usize) -> FirstWorkspaces<'a> {
        let mut all: Vec<u32> = source.groups().into_iter().flatten().collect();
        all.sort_unstable();
        let end = match count.checked_sub(1).map(|i| all.get(i)) {
            None => 0,
            Some(Some(&last)) => last + 1,
            Some(None) => u32::MAX,
        };
        FirstWorkspaces { source, count, end }
    }
}

impl SampleSource for FirstWorkspaces<'_> {
    fn name(&self) -> String {
        format!("{} (first {} workspaces)", self.source.name(), self.count)
    }

    fn groups(&self) -> Vec<Vec<u32>> {
        let end = self.end;
        let mut groups: Vec<Vec<u32>> = self
            .source
            .groups()
            .into_iter()
            .map(|mut g| {
                g.retain(|&w| w < end);
                g
            })
            .collect();
        // Group indices must stay those of the source; only empty trailing groups go.
        while groups.last().is_some_and(Vec::is_empty) {
            groups.pop();
        }
        groups
    }

    fn load_group(&self, group: usize) -> Result<Vec<WorkspaceSamples>, NetError> {
        let end = self.end;
        let mut ws = self.source.load_group(group)?;
        ws.retain(|w| w.index < end);
        Ok(ws)
    }
}

impl SampleSource for dataset_io::Dataset {
    fn name(&self) -> String {
        self.dir().display().to_string()
    }

    fn groups(&self) -> Vec<Vec<u32>> {
        self.manifest()
            .shards
            .iter()
            .map(|e| (e.first_workspace..e.end_workspace).collect())
            .collect()
    }

    fn load_group(&self, group: usize) -> Result<Vec<WorkspaceSamples>, NetError> {
        let data = self.read_shard(group)?;
        let mut by_ws: HashMap<u32, (Vec<[f64; 6]>, Vec<f64>)> = HashMap::new();
        for ((p, c), w) in data.pairs.iter().zip(&data.costs).zip(&data.workspace_index) {
            let e = by_ws.entry(*w).or_default();
            e.0.push(*p);
            e.1.push(*c);
        }
        Ok(data
            .workspaces
            .iter()
            .map(|entry| {
                let (pairs, costs) = by_ws.remove(&entry.index).unwrap_or_default();
                WorkspaceSamples::from_entry(entry, pairs, costs)
            })
            .collect())
    }
}

/// Index stride of [`Mirrored`]'s reflected copies: copy `k` of workspace `w` is
/// `w + k · MIRROR_STRIDE`, so a source's own indices must stay below it.
pub const MIRROR_STRIDE: u32 = 1 << 28;

/// Another source with each workspace also reflected onto its own bounds
/// ([`world::Mirror::ALL`]: left–right, top–bottom, both), its pairs with it and the same
/// costs, since a reflected path is as long as the original (`TrainConfig::mirrors`). Every
/// group holds its workspaces, then their three reflections; copy `k` of workspace `w` has
/// index `w + k · MIRROR_STRIDE`. A workspace with an occupancy grid is not reflected: its
/// three copies are the workspace itself, so that it trains four times as often as it
/// would without reflections, like every other workspace, on the same samples.
pub struct Mirrored<'a> {
    source: &'a dyn SampleSource,
}

impl<'a> Mirrored<'a> {
    /// `source`, each workspace with its reflections.
    #[must_use]
    pub fn new(source: &'a dyn SampleSource) -> Mirrored<'a> {
        Mirrored { source }
    }
}

/// The error for a workspace index that [`Mirrored`]'s copies cannot be numbered after.
pub(crate) fn stride_error(source: &str, index: u32) -> NetError {
    NetError::NoData {
        what: "reflected workspaces",
        reason: format!(
            "{source}: workspace index {index} is not below {MIRROR_STRIDE}, the reflections' stride"
        ),
    }
}

/// Copy `k` of a workspace's samples, reflected by `m`. A workspace that cannot be reflected
/// (an occupancy grid) is copied as it is, so that the groups keep the indices they list.
fn reflect(ws: &WorkspaceSamples, m: world::Mirror, k: u32) -> WorkspaceSamples {
    let index = ws.index + k * MIRROR_STRIDE;
    let workspace = match &ws.workspace {
        None => None,
        Some(w) => match m.workspace(w) {
            Some(reflected) => Some(reflected),
            None => return WorkspaceSamples { index, ..ws.clone() },
        },
    };
    let b = ws.bounds;
    let pairs = ws
        .pairs
        .iter()
        .map(|p| {
            let s = m.pose(&b, &Pose::new(p[0], p[1], p[2]));
            let t = m.pose(&b, &Pose::new(p[3], p[4], p[5]));
            [s.x, s.y, s.theta, t.x, t.y, t.theta]
        })
        .collect();
    WorkspaceSamples {
        index,
        bounds: b,
        rho: ws.rho,
        obstacle_free: ws.obstacle_free,
        points: ws.points.iter().map(|&p| m.unit_point(p)).collect(),
        pairs,
        costs: ws.costs.clone(),
        workspace,
    }
}

impl SampleSource for Mirrored<'_> {
    fn name(&self) -> String {
        format!("{} (with reflections)", self.source.name())
    }

    fn groups(&self) -> Vec<Vec<u32>> {
        self.source
            .groups()
            .into_iter()
            .map(|g| {
                // An index at or above the stride wraps here and is refused by
                // `load_group`.
                (0..4u32)
                    .flat_map(|k| g.iter().map(move |&w| w.wrapping_add(k * MIRROR_STRIDE)))
                    .collect()
            })
            .collect()
    }

    fn load_group(&self, group: usize) -> Result<Vec<WorkspaceSamples>, NetError> {
        let mut ws = self.source.load_group(group)?;
        if let Some(w) = ws.iter().find(|w| w.index >= MIRROR_STRIDE) {
            return Err(stride_error(&self.source.name(), w.index));
        }
        let mut copies = Vec::with_capacity(3 * ws.len());
        for (k, m) in (1u32..).zip(world::Mirror::ALL.into_iter().skip(1)) {
            copies.extend(ws.iter().map(|w| reflect(w, m, k)));
        }
        ws.append(&mut copies);
        Ok(ws)
    }
}

/// Workspaces held in memory, in groups (for tests, synthetic data and small runs).
#[derive(Clone, Debug, Default)]
pub struct MemorySource {
    /// A name for messages.
    pub name: String,
    /// The groups.
    pub groups: Vec<Vec<WorkspaceSamples>>,
}

impl SampleSource for MemorySource {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn groups(&self) -> Vec<Vec<u32>> {
        self.groups.iter().map(|g| g.iter().map(|w| w.index).collect()).collect()
    }
    fn load_group(&self, group: usize) -> Result<Vec<WorkspaceSamples>, NetError> {
        self.groups.get(group).cloned().ok_or_else(|| NetError::NoData {
            what: "memory source",
            reason: format!("no group {group} of {}", self.groups.len()),
        })
    }
}

/// Flattens a point cloud to `n × 2`, repeating its points cyclically when it has another
/// count (max pooling is unchanged by repeated points). Errors on an empty cloud or a
/// non-finite coordinate.
pub(crate) fn cloud_input(cloud: &[[f32; 2]], n: usize, name: &str) -> Result<Vec<f32>, NetError> {
    if cloud.is_empty() {
        return Err(NetError::BadCloud {
            source_name: name.to_string(),
            reason: "is empty".into(),
        });
    }
    if let Some((i, p)) =
        cloud.iter().enumerate().find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(NetError::BadCloud {
            source_name: name.to_string(),
            reason: format!("point {i} is ({}, {})", p[0], p[1]),
        });
    }
    Ok((0..n).flat_map(|i| cloud[i % cloud.len()]).collect())
}

/// One workspace as network input.
#[derive(Clone, Debug)]
pub(crate) struct Prepared {
    pub index: u32,
    pub cloud: Vec<f32>,
    pub item: WorkItem,
    pub enc: FeatureEncoding,
}

const FIELDS: [&str; 6] = ["x0", "y0", "theta0", "x1", "y1", "theta1"];

impl Prepared {
    /// Converts the pairs `rows` (all when `None`) of `ws` to the input of a network of
    /// architecture `cfg`. The lower-bound head also gets each pair's scaled Reeds-Shepp
    /// distance; [`Inputs::Geodesic`] adds each pair's holonomic features, from one
    /// distance field per goal node.
    pub fn new(
        ws: &WorkspaceSamples,
        rows: Option<&[usize]>,
        cfg: &ModelConfig,
        scale: CostScale,
        source: &str,
    ) -> Result<Prepared, NetError> {
        let (points, head, d) = (cfg.points_per_cloud, cfg.head, cfg.pair_features());
        let name = format!("{source} workspace {}", ws.index);
        if ws.pairs.len() != ws.costs.len() {
            return Err(NetError::NoData {
                what: "workspace samples",
                reason: format!("{name}: {} pairs but {} costs", ws.pairs.len(), ws.costs.len()),
            });
        }
        let enc = FeatureEncoding::new(&ws.bounds, scale);
        let all: Vec<usize>;
        let rows = match rows {
            Some(r) => r,
            None => {
                all = (0..ws.pairs.len()).collect();
                &all
            }
        };
        let geodesic = match (&ws.workspace, cfg.inputs) {
            (_, Inputs::Poses) => None,
            (Some(workspace), inputs) => inputs.grid(workspace)?,
            (None, Inputs::Geodesic { .. } | Inputs::GeodesicBlocked { .. }) => {
                return Err(NetError::NoData {
                    what: "workspace obstacles",
                    reason: format!(
                        "{name}: geodesic inputs need the workspace, not only its point cloud"
                    ),
                });
            }
        };
        let rs = if head == HeadKind::LowerBound || geodesic.is_some() {
            Some(ReedsShepp::new(ws.rho).map_err(|e| NetError::InvalidConfig {
                field: "rho",
                value: format!("{} ({e})", ws.rho),
                reason: "rs-curves refuses this turning radius",
            })?)
        } else {
            None
        };
        let checker = match &ws.workspace {
            Some(workspace) => cfg.inputs.checker(workspace, ws.rho)?,
            None => None,
        };
        let mut fields: HashMap<usize, world::DistanceField> = HashMap::new();
        let mut item = WorkItem {
            x: Vec::with_capacity(rows.len() * d),
            y: Vec::with_capacity(rows.len()),
            rs: Vec::new(),
            floor: 0.0,
            over: 0.0,
        };
        for &r in rows {
            let (Some(p), Some(&c)) = (ws.pairs.get(r), ws.costs.get(r)) else { continue };
            for (field, v) in FIELDS.iter().zip(p) {
                if !v.is_finite() {
                    return Err(NetError::NonFiniteInput {
                        source_name: name,
                        pair: r,
                        field,
                        value: *v,
                    });
                }
            }
            if !c.is_finite() {
                return Err(NetError::NonFiniteInput {
                    source_name: name,
                    pair: r,
                    field: "cost",
                    value: c,
                });
            }
            item.x.extend_from_slice(&enc.row(p));
            item.y.push(enc.scale_cost(c));
            let rs_len = rs.as_ref().map(|rs| {
                rs.distance(&Pose::new(p[0], p[1], p[2]), &Pose::new(p[3], p[4], p[5]))
                    .unwrap_or(0.0)
            });
            if let (Some(grid), Some(rs_len)) = (&geodesic, rs_len) {
                let sample = match grid.nearest_node(p[3], p[4]) {
                    Some(node) => fields
                        .entry(node)
                        .or_insert_with(|| grid.field_from_node(node))
                        .sample(p[0], p[1]),
                    None => (f64::INFINITY, [0.0, 0.0]),
                };
                item.x.extend_from_slice(&enc.geodesic(sample, rs_len, p[2]));
            }
            if let (Some(checker), Some(rs)) = (&checker, &rs) {
                let (s, t) = (Pose::new(p[0], p[1], p[2]), Pose::new(p[3], p[4], p[5]));
                item.x.push(FeatureEncoding::blocked(rs, checker, &s, &t));
            }
            if head == HeadKind::LowerBound
                && let Some(rs_len) = rs_len
            {
                item.rs.push(enc.scale_cost(rs_len));
            }
        }
        Ok(Prepared { index: ws.index, cloud: cloud_input(&ws.points, points, &name)?, item, enc })
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        4 * (self.cloud.len() + self.item.x.len() + self.item.y.len() + self.item.rs.len())
    }
}

/// SplitMix64-style mixing of a seed with two stream numbers.
#[must_use]
pub(crate) fn mix(seed: u64, a: u64, b: u64) -> u64 {
    let mut z =
        seed ^ a.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ b.wrapping_mul(0xd1b5_4a32_d192_ed03);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// `k` distinct indices of `0..n` (all of them, in order, when `k ≥ n`), seeded.
#[must_use]
pub(crate) fn choose(n: usize, k: usize, seed: u64) -> Vec<usize> {
    if k >= n {
        return (0..n).collect();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut idx: Vec<usize> = (0..n).collect();
    for i in 0..k {
        let j = rng.random_range(i..n);
        idx.swap(i, j);
    }
    idx.truncate(k);
    idx
}

/// A seeded permutation of `0..n`.
#[must_use]
pub(crate) fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        idx.swap(i, j);
    }
    idx
}

/// Prepared groups of a source, kept up to a memory budget (oldest loaded dropped first).
pub(crate) struct GroupCache<'a> {
    source: &'a dyn SampleSource,
    cfg: ModelConfig,
    scale: CostScale,
    budget: usize,
    held: usize,
    map: HashMap<usize, Arc<Vec<Prepared>>>,
    order: VecDeque<usize>,
}

impl<'a> GroupCache<'a> {
    pub fn new(
        source: &'a dyn SampleSource,
        cfg: &ModelConfig,
        scale: CostScale,
        budget: usize,
    ) -> Self {
        GroupCache {
            source,
            cfg: cfg.clone(),
            scale,
            budget,
            held: 0,
            map: HashMap::new(),
            order: VecDeque::new(),
        }
    }

    /// The prepared workspaces of `group`.
    pub fn get(&mut self, group: usize) -> Result<Arc<Vec<Prepared>>, NetError> {
        if let Some(g) = self.map.get(&group) {
            return Ok(Arc::clone(g));
        }
        let raw = self.source.load_group(group)?;
        let name = self.source.name();
        let prepared: Vec<Prepared> = raw
            .par_iter()
            .map(|ws| Prepared::new(ws, None, &self.cfg, self.scale, &name))
            .collect::<Result<_, _>>()?;
        let bytes: usize = prepared.iter().map(Prepared::bytes).sum();
        let g = Arc::new(prepared);
        while self.held + bytes > self.budget && !self.order.is_empty() {
            if let Some(old) = self.order.pop_front()
                && let Some(v) = self.map.remove(&old)
            {
                self.held -= v.iter().map(Prepared::bytes).sum::<usize>();
            }
        }
        self.held += bytes;
        self.map.insert(group, Arc::clone(&g));
        self.order.push_back(group);
        Ok(g)
    }
}

/// The relative loss's floor in `enc`'s scaled costs (0 for the other losses).
pub(crate) fn loss_floor(loss: Loss, enc: &FeatureEncoding) -> f32 {
    match loss {
        Loss::Mse | Loss::Expectile { .. } => 0.0,
        Loss::Relative { floor } => enc.scale_cost(floor),
    }
}

/// The expectile loss's weight of an overestimate, less 1 (0 for the other losses).
pub(crate) fn loss_over(loss: Loss) -> f32 {
    match loss {
        Loss::Expectile { over } => (over - 1.0) as f32,
        Loss::Mse | Loss::Relative { .. } => 0.0,
    }
}

/// The pairs of workspace `p` chosen for one visit, `k` rows seeded by `seed`, to be
/// trained with `loss`.
pub(crate) fn visit(p: &Prepared, k: usize, seed: u64, loss: Loss) -> WorkItem {
    let rows = choose(p.item.len(), k, seed);
    let d = p.item.x.len().checked_div(p.item.len()).unwrap_or(PAIR_FEATURES);
    let mut it = WorkItem {
        x: Vec::with_capacity(rows.len() * d),
        y: Vec::with_capacity(rows.len()),
        rs: Vec::new(),
        floor: loss_floor(loss, &p.enc),
        over: loss_over(loss),
    };
    for &r in &rows {
        it.x.extend_from_slice(&p.item.x[r * d..(r + 1) * d]);
        it.y.push(p.item.y[r]);
        if let Some(&d) = p.item.rs.get(r) {
            it.rs.push(d);
        }
    }
    it
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn ws(index: u32) -> WorkspaceSamples {
        WorkspaceSamples {
            index,
            bounds: world::Bounds::new(0.0, 1.0, 0.0, 1.0).unwrap(),
            rho: 1.0,
            obstacle_free: true,
            points: vec![[0.5, 0.5]],
            pairs: vec![[0.0; 6]],
            costs: vec![0.0],
            workspace: None,
        }
    }

    #[test]
    fn first_workspaces_keeps_a_prefix_and_the_group_indices() {
        let source = MemorySource {
            name: "m".into(),
            groups: vec![vec![ws(0), ws(1), ws(2)], vec![ws(3), ws(4), ws(5)], vec![ws(6)]],
        };
        let first = FirstWorkspaces::new(&source, 4);
        assert_eq!(first.groups(), vec![vec![0, 1, 2], vec![3]]);
        let loaded: Vec<u32> = first.load_group(1).unwrap().iter().map(|w| w.index).collect();
        assert_eq!(loaded, vec![3]);
        assert!(first.name().contains("first 4"));
        // More than there are keeps everything; none keeps nothing.
        let all = FirstWorkspaces::new(&source, 10);
        assert_eq!(all.groups(), source.groups());
        assert!(FirstWorkspaces::new(&source, 0).groups().is_empty());
    }

    #[test]
    fn reflections_keep_the_costs_and_every_invariant_feature() {
        // A cluttered workspace, its pairs and costs as a dataset would hold them.
        let mut generator = world::GeneratorConfig::cluttered();
        generator.count = [6, 8];
        let workspace = generator.generate(3).unwrap();
        let b = workspace.bounds;
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let pairs: Vec<[f64; 6]> = (0..64)
            .map(|_| {
                let mut p = [0.0; 6];
                for (i, v) in p.iter_mut().enumerate() {
                    *v = match i % 3 {
                        0 => rng.random_range(b.xmin..b.xmax),
                        1 => rng.random_range(b.ymin..b.ymax),
                        _ => rng.random_range(-3.0..3.0),
                    };
                }
                p
            })
            .collect();
        let costs: Vec<f64> = (0..64).map(|i| 3.0 + f64::from(i) * 0.1).collect();
        let samples = WorkspaceSamples {
            index: 7,
            bounds: b,
            rho: 1.0,
            obstacle_free: false,
            points: vec![[0.25, 0.5], [0.75, 0.125]],
            pairs,
            costs,
            workspace: Some(workspace),
        };
        let source = MemorySource { name: "m".into(), groups: vec![vec![samples.clone()]] };
        let mirrored = Mirrored::new(&source);
        let s = MIRROR_STRIDE;
        assert_eq!(mirrored.groups(), vec![vec![7, 7 + s, 7 + 2 * s, 7 + 3 * s]]);
        let loaded = mirrored.load_group(0).unwrap();
        let indices: Vec<u32> = loaded.iter().map(|w| w.index).collect();
        assert_eq!(indices, mirrored.groups()[0]);
        assert_eq!(loaded[0], samples, "the workspace itself comes first, unchanged");
        assert_eq!(loaded[1].points, vec![[0.75, 0.5], [0.25, 0.125]]);
        assert_eq!(loaded[2].points[1], [0.75, 0.875]);
        assert_eq!(loaded[3].points[1], [0.25, 0.875]);

        // What the network sees: the RS distance, the holonomic distance and detour, and the
        // blocked flag are the same for a pair and its reflection; the poses are not.
        let cfg = ModelConfig {
            head: HeadKind::LowerBound,
            inputs: Inputs::GeodesicBlocked { resolution: 0.25 },
            ..ModelConfig::default()
        };
        let d = cfg.pair_features();
        let prepared: Vec<Prepared> = loaded
            .iter()
            .map(|w| Prepared::new(w, None, &cfg, CostScale::WorkspaceDiagonal, "m").unwrap())
            .collect();
        let (mut blocked, mut moved) = (0, 0);
        for p in &prepared[1..] {
            assert_eq!(p.item.y, prepared[0].item.y, "the same costs");
            for (a, b) in p.item.rs.iter().zip(&prepared[0].item.rs) {
                assert!((a - b).abs() < 1e-5, "RS {a} against {b}");
            }
            for (row, orig) in p.item.x.chunks(d).zip(prepared[0].item.x.chunks(d)) {
                moved += usize::from(row[..PAIR_FEATURES] != orig[..PAIR_FEATURES]);
                // The holonomic distance and the RS distance (scaled), and their ratio.
                for k in PAIR_FEATURES..PAIR_FEATURES + 3 {
                    assert!((row[k] - orig[k]).abs() < 1e-4, "feature {k}: {row:?} {orig:?}");
                }
                assert_eq!(row[d - 1], orig[d - 1], "the blocked flag");
                blocked += usize::from(orig[d - 1] > 0.5);
            }
        }
        assert!(blocked > 0 && moved > 0, "{blocked} blocked, {moved} moved");

        // An index the copies' stride cannot hold is an error, not a wrapped index.
        let big = MemorySource { name: "big".into(), groups: vec![vec![ws(u32::MAX - 1)]] };
        let err = Mirrored::new(&big).load_group(0).unwrap_err().to_string();
        assert!(err.contains("not below"), "{err}");
    }
}
