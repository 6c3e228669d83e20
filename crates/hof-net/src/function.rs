//! `C2gFunction`: one workspace's generated c2g MLP as plain contiguous f32, evaluated for
//! many configurations against one goal, the planner's inner loop.

use std::sync::Arc;

use rs_curves::{Pose, ReedsShepp};
use world::{CollisionChecker, DistanceField, HolonomicGrid};

use crate::HeadKind;
use crate::features::{FeatureEncoding, PAIR_FEATURES, POSE_FEATURES};
use crate::gemm::{Mat, dot, gemm, gemm_sparse_a};
use crate::mlp::{self, Layout};

/// Configurations evaluated per block; the scratch buffers hold one block.
const BLOCK: usize = 256;

/// Each lane gets at least this many multiply-adds (configurations × W²; 8 configurations
/// at W = 256 are about 1 MFLOP, 10 µs of one core): below it, handing work to another
/// thread costs more than it saves.
const MIN_MACS_PER_LANE: usize = 8 * 256 * 256;

/// The cost-to-go function the network generated for one workspace.
///
/// [`C2gFunction::set_goal`] computes the goal's half of the first layer once; with
/// geodesic inputs, the `costs` calls after it run the workspace's holonomic distance field
/// to the goal (one Dijkstra) as far as their poses need. [`C2gFunction::costs`] evaluates
/// configurations in blocks of 256 with three `sgemm` calls per block. Its buffers grow to
/// the largest block it has been called with, so a call no larger than an earlier one
/// allocates nothing in this crate (the matrix kernel allocates its own packing buffer),
/// and a plan that asks for no cost allocates none.
///
/// [`C2gFunction::set_lanes`] splits large calls across threads of the current rayon pool,
/// each lane with its own buffers; the result is the same, bit for bit, whatever the lanes.
///
/// A clone shares the generated weights and the holonomic grid (both read-only) and gets
/// buffers of its own, so that cloning one for another thread or planner copies no weights
/// (0.5 MB at W = 256) through the caches.
#[derive(Clone, Debug)]
pub struct C2gFunction {
    net: Arc<Weights>,
    goal: Pose,
    /// `goal features · W1g + b1`.
    goal_h: Vec<f32>,
    /// The holonomic grid (geodesic inputs only) and its field to the goal.
    geodesic: Option<(Arc<HolonomicGrid>, DistanceField)>,
    /// Whether that field is still to be computed for `goal`: a goal gets its Dijkstra at
    /// the first [`C2gFunction::costs`] call after it is set, not before.
    field_pending: bool,
    /// One set of buffers per lane; never empty.
    lanes: Vec<Scratch>,
}

/// The generated MLP, read-only once made (shared by a function's clones).
#[derive(Clone, Debug)]
struct Weights {
    w: usize,
    enc: FeatureEncoding,
    head: HeadKind,
    rs: ReedsShepp,
    /// The workspace's exact checker, for the blocked-curve flag (its inputs only).
    checker: Option<CollisionChecker>,
    /// Features that change with the configuration: the start pose's 4, then the
    /// geodesic ones (0 or 5), then the blocked-curve flag (0 or 1).
    kc: usize,
    /// Rows of W1 for the configuration's features (`kc × W`) and the goal's (`4 × W`).
    w1s: Vec<f32>,
    w1g: Vec<f32>,
    b1: Vec<f32>,
    w2: Vec<f32>,
    b2: Vec<f32>,
    w3: Vec<f32>,
    b3: Vec<f32>,
    w4: Vec<f32>,
    b4: f32,
    /// Whether every weight of the two W × W layers is finite, so that their products may
    /// skip the zeros of the ReLU activations without changing a bit (`gemm_sparse_a`).
    skip_zeros: bool,
}

/// The buffers of one block of configurations, grown by the calls to the rows they use
/// ([`Scratch::ready`]): a plan that never asks for a cost (a free Reeds-Shepp curve from
/// the start) never allocates them, and the planner's batches of 8 to 36 poses get rows
/// for that many, not for a whole block.
#[derive(Debug, Default)]
struct Scratch {
    /// `rows × kc` configuration features.
    xs: Vec<f32>,
    ha: Vec<f32>,
    hb: Vec<f32>,
    rsd: Vec<f64>,
}

/// A clone gets buffers of its own, grown when it needs them: every call writes the part
/// it reads first, so nothing in them is worth copying.
impl Clone for Scratch {
    fn clone(&self) -> Scratch {
        Scratch::default()
    }
}

impl Scratch {
    /// Grows the buffers to hold `rows` configurations (at most a block) of `kc` features
    /// through layers of width `w`.
    fn ready(&mut self, rows: usize, w: usize, kc: usize) {
        let rows = rows.min(BLOCK);
        if self.rsd.len() < rows {
            self.xs.resize(rows * kc, 0.0);
            self.ha.resize(rows * w, 0.0);
            self.hb.resize(rows * w, 0.0);
            self.rsd.resize(rows, 0.0);
        }
    }
}

impl C2gFunction {
    /// Wraps generated weights θ (length `lay.params()`, layout of the crate's `mlp`
    /// module). `rs` is used by the lower-bound head and the geodesic features, `grid` (the
    /// workspace's holonomic grid) by the latter. The goal starts at the origin.
    pub(crate) fn new(
        theta: &[f32],
        lay: Layout,
        enc: FeatureEncoding,
        head: HeadKind,
        rs: ReedsShepp,
        grid: Option<HolonomicGrid>,
        checker: Option<CollisionChecker>,
    ) -> Self {
        let w = lay.w;
        let w1 = &theta[lay.w1()..lay.b1()];
        let kc = lay.d - POSE_FEATURES;
        let mut w1s = w1[..POSE_FEATURES * w].to_vec();
        w1s.extend_from_slice(&w1[PAIR_FEATURES * w..]);
        let net = Weights {
            w,
            enc,
            head,
            rs,
            checker,
            kc,
            w1s,
            w1g: w1[POSE_FEATURES * w..PAIR_FEATURES * w].to_vec(),
            b1: theta[lay.b1()..lay.w2()].to_vec(),
            w2: theta[lay.w2()..lay.b2()].to_vec(),
            b2: theta[lay.b2()..lay.w3()].to_vec(),
            w3: theta[lay.w3()..lay.b3()].to_vec(),
            b3: theta[lay.b3()..lay.w4()].to_vec(),
            w4: theta[lay.w4()..lay.b4()].to_vec(),
            b4: theta[lay.b4()],
            skip_zeros: theta[lay.w2()..lay.w4()].iter().all(|v| v.is_finite()),
        };
        let mut f = C2gFunction {
            net: Arc::new(net),
            goal: Pose::new(0.0, 0.0, 0.0),
            goal_h: vec![0.0; w],
            // The first `costs` call runs the first Dijkstra.
            geodesic: grid.map(|g| {
                let f = g.empty_field();
                (Arc::new(g), f)
            }),
            field_pending: false,
            lanes: vec![Scratch::default()],
        };
        // The default goal: its layer-1 half now, its field when first needed.
        f.set_goal(&Pose::new(0.0, 0.0, 0.0));
        f
    }

    /// Lets one [`C2gFunction::costs`] call use up to `lanes` threads of the current rayon
    /// pool (at least 1; 1, the default, keeps every call on the caller's thread). A call
    /// is split only when each lane gets enough work to pay for the hand-over: at W = 256
    /// from 16 configurations on two lanes, at W = 64 from 256.
    /// Each lane's buffers are allocated at its first use.
    pub fn set_lanes(&mut self, lanes: usize) {
        self.lanes.resize_with(lanes.max(1), Scratch::default);
    }

    /// Whether the two W × W layers skip the zeros of their ReLU inputs: on by default,
    /// and only ever on where every weight of those layers is finite. The costs are the
    /// same bits either way (`skipping_activation_zeros_changes_no_cost` checks it); off
    /// runs the dense kernels, for comparisons.
    pub fn set_skip_zeros(&mut self, on: bool) {
        let finite = self.net.w2.iter().chain(&self.net.w3).all(|v| v.is_finite());
        let skip = on && finite;
        if self.net.skip_zeros != skip {
            // Copy on write: the clones sharing the weights keep their setting.
            Arc::make_mut(&mut self.net).skip_zeros = skip;
        }
    }

    /// The lanes set by [`C2gFunction::set_lanes`].
    #[must_use]
    pub fn lanes(&self) -> usize {
        self.lanes.len()
    }

    /// Sets the goal of the following [`C2gFunction::costs`] calls and computes its half of
    /// the first layer. With geodesic inputs, its distance field (one Dijkstra) waits for
    /// the first `costs` call: a planner that reaches the goal without asking for a cost
    /// (a free Reeds-Shepp finish) never pays for it.
    pub fn set_goal(&mut self, goal: &Pose) {
        self.field_pending = self.geodesic.is_some();
        self.goal = *goal;
        let (w, g) = (self.net.w, self.net.enc.pose(goal));
        self.goal_h.copy_from_slice(&self.net.b1);
        for (k, &gk) in g.iter().enumerate() {
            for (h, wv) in self.goal_h.iter_mut().zip(&self.net.w1g[k * w..(k + 1) * w]) {
                *h += gk * wv;
            }
        }
    }

    /// Computes the whole distance field to the current goal, if it is still to be
    /// computed (the baseline path, as the field was made before it was deferred).
    pub(crate) fn settle_field(&mut self) {
        if self.field_pending {
            if let Some((grid, field)) = &mut self.geodesic {
                grid.field_into([self.goal.x, self.goal.y], field);
            }
            self.field_pending = false;
        }
    }

    /// Starts the distance field to the current goal, if it is still to be computed, and
    /// runs its Dijkstra as far as `configs` need (`HolonomicGrid::settle`): the nodes
    /// nearer the goal than the farthest of them, not the whole grid. The features read
    /// from it are the complete field's bits.
    fn settle_field_for(&mut self, configs: &[Pose]) {
        let Some((grid, field)) = &mut self.geodesic else { return };
        if self.field_pending {
            grid.field_deferred_into([self.goal.x, self.goal.y], field);
            self.field_pending = false;
        }
        if !field.is_complete() {
            for c in configs {
                grid.settle(field, c.x, c.y);
            }
        }
    }

    /// The goal set last.
    #[must_use]
    pub fn goal(&self) -> Pose {
        self.goal
    }

    /// Writes the predicted cost-to-go (metres) from `configs[i]` to the goal into
    /// `out[i]`, for every `i` below the shorter of the two lengths. A configuration with a
    /// non-finite coordinate gets `f64::INFINITY`. Never panics; allocates nothing once warm
    /// (the distance field's Dijkstra queue grows over the first goals, then is reused).
    pub fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        let n = configs.len().min(out.len());
        let (configs, out) = (&configs[..n], &mut out[..n]);
        self.settle_field_for(configs);
        let w = self.net.w;
        let worth = (n * w * w / MIN_MACS_PER_LANE).max(1);
        let lanes = self.lanes.len().min(worth).min(rayon::current_num_threads().max(1));
        let (net, goal, goal_h) = (&self.net, &self.goal, &self.goal_h);
        let field = self.geodesic.as_ref().map(|g| &g.1);
        if lanes <= 1 {
            if let Some(s) = self.lanes.first_mut() {
                net.run(s, goal, goal_h, field, configs, out);
            }
            return;
        }
        use rayon::prelude::*;
        let chunk = n.div_ceil(lanes);
        self.lanes
            .par_iter_mut()
            .zip(configs.par_chunks(chunk))
            .zip(out.par_chunks_mut(chunk))
            .for_each(|((s, c), o)| net.run(s, goal, goal_h, field, c, o));
    }

    /// Width W of the hidden layers.
    #[must_use]
    pub fn width(&self) -> usize {
        self.net.w
    }

    /// Number of generated weights and biases, `2W² + (d + 4)W + 1`.
    #[must_use]
    pub fn generated_params(&self) -> usize {
        Layout::new(self.net.w, self.net.kc + POSE_FEATURES).params()
    }

    /// The holonomic distance field to the current goal, with geodesic inputs, once the
    /// first [`C2gFunction::costs`] call after the goal was set has started it (`None`
    /// before). Its Dijkstra runs only as far as the poses costed so far need, so it is exact
    /// at those poses and complete only where `DistanceField::is_complete` says so.
    #[must_use]
    pub fn distance_field(&self) -> Option<&DistanceField> {
        if self.field_pending {
            return None;
        }
        self.geodesic.as_ref().map(|g| &g.1)
    }

    /// The head kind the function was generated with.
    #[must_use]
    pub fn head(&self) -> HeadKind {
        self.net.head
    }

    /// The feature encoding (bounds and cost scale) of its workspace.
    #[must_use]
    pub fn encoding(&self) -> &FeatureEncoding {
        &self.net.enc
    }
}

impl Weights {
    /// Evaluates `configs` block by block with the buffers `s`.
    fn run(
        &self,
        s: &mut Scratch,
        goal: &Pose,
        goal_h: &[f32],
        field: Option<&DistanceField>,
        configs: &[Pose],
        out: &mut [f64],
    ) {
        s.ready(configs.len(), self.w, self.kc);
        for (c, o) in configs.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
            self.block(s, goal, goal_h, field, c, o);
        }
    }

    fn block(
        &self,
        s: &mut Scratch,
        goal: &Pose,
        goal_h: &[f32],
        field: Option<&DistanceField>,
        configs: &[Pose],
        out: &mut [f64],
    ) {
        let (w, k, kc) = (self.w, configs.len(), self.kc);
        let need_rs = self.head == HeadKind::LowerBound || field.is_some();
        if need_rs {
            // The batched query: bit-identical to `distance` per pose; a pose it cannot take
            // comes back as NaN (a length never is) and costs infinity, as it always did.
            let n = configs.len().min(s.rsd.len());
            if let (Some(c), Some(d)) = (configs.get(..n), s.rsd.get_mut(..n))
                && self.rs.distances_to(c, goal, d).is_err()
            {
                for d in d.iter_mut().filter(|d| d.is_nan()) {
                    *d = f64::INFINITY;
                }
            }
        }
        for ((row, c), &rs) in s.xs.chunks_exact_mut(kc).zip(configs).zip(&s.rsd) {
            row[..POSE_FEATURES].copy_from_slice(&self.enc.pose(c));
            if let Some(f) = field {
                let g = self.enc.geodesic(f.sample(c.x, c.y), rs, c.theta);
                if let Some(slot) = row.get_mut(POSE_FEATURES..POSE_FEATURES + g.len()) {
                    slot.copy_from_slice(&g);
                }
            }
            if let (Some(checker), Some(last)) = (&self.checker, row.last_mut()) {
                *last = FeatureEncoding::blocked(&self.rs, checker, c, goal);
            }
        }
        let nk = k * w;
        gemm(
            1.0,
            Mat::rows(&s.xs, k, kc, kc),
            Mat::rows(&self.w1s, kc, w, w),
            0.0,
            &mut s.ha[..nk],
            w,
        );
        relu_add(&mut s.ha[..nk], goal_h, w);
        // The two W × W layers, skipping the zeros of the ReLU activations: the same bits.
        let layer = |x: &[f32], wm: &[f32], out: &mut [f32]| {
            let (x, wm) = (Mat::rows(x, k, w, w), Mat::rows(wm, w, w, w));
            if self.skip_zeros {
                gemm_sparse_a(x, wm, out, w)
            } else {
                gemm(1.0, x, wm, 0.0, out, w)
            }
        };
        layer(&s.ha, &self.w2, &mut s.hb[..nk]);
        relu_add(&mut s.hb[..nk], &self.b2, w);
        layer(&s.hb, &self.w3, &mut s.ha[..nk]);
        relu_add(&mut s.ha[..nk], &self.b3, w);
        for (i, (o, c)) in out.iter_mut().zip(configs).enumerate() {
            let raw = dot(&s.ha[i * w..(i + 1) * w], &self.w4) + self.b4;
            let finite = c.x.is_finite() && c.y.is_finite() && c.theta.is_finite();
            *o = if !finite {
                f64::INFINITY
            } else {
                match self.head {
                    HeadKind::Plain => self.enc.unscale_cost(raw),
                    HeadKind::LowerBound => {
                        s.rsd.get(i).copied().unwrap_or(f64::INFINITY)
                            * (1.0 + f64::from(mlp::softplus(raw)))
                    }
                }
            };
        }
    }
}

/// `h ← relu(h + b)` row by row.
fn relu_add(h: &mut [f32], b: &[f32], w: usize) {
    for row in h.chunks_exact_mut(w) {
        for (v, bj) in row.iter_mut().zip(b) {
            *v = (*v + bj).max(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::{Model, ModelConfig};

    #[test]
    fn skipping_activation_zeros_changes_no_cost() {
        let cfg = ModelConfig {
            width: 64,
            point_layers: vec![16, 32],
            global_layers: Vec::new(),
            points_per_cloud: 64,
            head: HeadKind::LowerBound,
            ..ModelConfig::default()
        };
        let ws = world::Workspace::open(
            "open",
            world::Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 },
        );
        let mut fast = Model::init(&cfg, 9).unwrap().function(&ws, 1.0).unwrap();
        assert!(fast.net.skip_zeros);
        let mut dense = fast.clone();
        dense.set_skip_zeros(false);
        assert!(!dense.net.skip_zeros);
        // The clone shared the weights until it changed its setting, which is its own.
        assert!(fast.net.skip_zeros && !Arc::ptr_eq(&fast.net, &dense.net));
        // Blocks of the planner's size, of more than the small kernel's 64 rows, and a
        // whole block of 256 with a remainder.
        for count in [10usize, 36, 100, 300] {
            let configs: Vec<Pose> = (0..count)
                .map(|i| {
                    let t = i as f64;
                    Pose::new((t * 0.37) % 10.0, (t * 0.73) % 10.0, t * 0.29 - 3.0)
                })
                .collect();
            let goal = Pose::new(9.0, 1.0, 2.0);
            fast.set_goal(&goal);
            dense.set_goal(&goal);
            let (mut a, mut b) = (vec![0.0; count], vec![0.0; count]);
            fast.costs(&configs, &mut a);
            dense.costs(&configs, &mut b);
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "{count} configurations, {i}");
                assert!(x.is_finite());
            }
        }
    }

    #[test]
    fn a_clone_shares_the_weights_and_costs_the_same_bits_after_other_goals() {
        let cfg = ModelConfig {
            width: 32,
            point_layers: vec![16, 32],
            global_layers: Vec::new(),
            points_per_cloud: 64,
            inputs: crate::Inputs::GeodesicBlocked { resolution: 0.5 },
            head: HeadKind::LowerBound,
            ..ModelConfig::default()
        };
        let mut ws = world::Workspace::open(
            "one box",
            world::Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 },
        );
        ws.obstacles.push(world::Obstacle::Aabb { min: [4.0, 3.0], max: [6.0, 7.0] });
        let mut a = Model::init(&cfg, 3).unwrap().function(&ws, 1.0).unwrap();
        let configs: Vec<Pose> =
            (0..40).map(|i| Pose::new(0.5 + 0.2 * i as f64, 1.0 + 0.1 * i as f64, 0.3)).collect();
        let (first, second) = (Pose::new(9.0, 9.0, 1.0), Pose::new(1.0, 8.0, -2.0));
        let mut want = vec![0.0; configs.len()];
        a.set_goal(&first);
        a.costs(&configs, &mut want);
        // A clone made after the original moved on to another goal, and used on that one
        // first, gives the first goal's costs bit for bit once set back to it.
        a.set_goal(&second);
        a.costs(&configs, &mut vec![0.0; configs.len()]);
        let mut b = a.clone();
        assert!(Arc::ptr_eq(&a.net, &b.net));
        // Its buffers wait for its first call, and hold the rows the calls used.
        assert!(b.lanes.iter().all(|l| l.ha.is_empty()));
        assert!(a.lanes.iter().all(|l| l.ha.len() == configs.len() * a.net.w));
        b.costs(&configs, &mut vec![0.0; configs.len()]);
        b.set_goal(&first);
        let mut got = vec![0.0; configs.len()];
        b.costs(&configs, &mut got);
        for (i, (x, y)) in want.iter().zip(&got).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "configuration {i}");
        }
        assert!(want.iter().all(|c| c.is_finite()) && want.windows(2).any(|w| w[0] != w[1]));
    }
}
