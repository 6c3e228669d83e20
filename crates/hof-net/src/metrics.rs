//! Error statistics of predicted against true costs: overall, on the hard pairs (cost /
//! Euclidean distance above 1.5) and on near pairs (closer than 2ρ), plus evaluation of a
//! model on a data source and on random obstacle-free pairs against exact Reeds-Shepp.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};

use crate::data::{Prepared, SampleSource, choose, mix};
use crate::features::CostScale;
use crate::step::predict_items;
use crate::{Loss, Model, NetError};

/// Ratio of cost to Euclidean distance above which a pair counts as hard.
pub const HARD_RATIO: f64 = 1.5;
/// Pairs closer than this many ρ count as near.
pub const NEAR_RHO: f64 = 2.0;

/// Errors of one set of pairs, in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Number of pairs.
    pub pairs: usize,
    /// Mean squared error, m².
    pub mse: f64,
    /// Mean absolute error, m.
    pub mae: f64,
    /// Median of |predicted − true| / true (pairs with a true cost above 1e-9).
    pub median_rel: f64,
    /// 90th percentile of the relative error.
    pub p90_rel: f64,
}

impl ErrorStats {
    /// Statistics of `pred` against `truth`.
    #[must_use]
    pub fn of(pred: &[f64], truth: &[f64]) -> ErrorStats {
        let n = pred.len().min(truth.len());
        if n == 0 {
            return ErrorStats::default();
        }
        let (mut se, mut ae) = (0.0, 0.0);
        let mut rel = Vec::with_capacity(n);
        for (p, t) in pred.iter().zip(truth) {
            let e = p - t;
            se += e * e;
            ae += e.abs();
            if *t > 1e-9 {
                rel.push(e.abs() / t);
            }
        }
        rel.sort_by(f64::total_cmp);
        ErrorStats {
            pairs: n,
            mse: se / n as f64,
            mae: ae / n as f64,
            median_rel: quantile(&rel, 0.5),
            p90_rel: quantile(&rel, 0.9),
        }
    }
}

/// The `q`-quantile of sorted values (nearest rank), NaN when empty.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 * q).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// Edges of the detour-capture bins of cost / RS(s, t): `< 1.02` (the obstacles do not
/// matter), `1.02–1.1`, `1.1–1.3`, `1.3–2.0` and `≥ 2.0`.
pub const DETOUR_EDGES: [f64; 4] = [1.02, 1.1, 1.3, 2.0];
/// Pairs with cost / RS at least this much are the detour pairs of
/// [`DetourCapture::ratio`].
pub const DETOUR_RATIO: f64 = 1.1;

/// How a model and the obstacle-free Reeds-Shepp distance err on one set of pairs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DetourBin {
    /// Lower edge of cost / RS (inclusive).
    pub lo: f64,
    /// Upper edge (exclusive; +∞ for the last bin).
    pub hi: f64,
    /// Pairs in the bin.
    pub pairs: usize,
    /// Median |RS − cost| / cost.
    pub rs_median_rel: f64,
    /// Median |prediction − cost| / cost.
    pub model_median_rel: f64,
    /// Share of the pairs whose prediction is strictly closer to the cost than RS is.
    pub model_closer: f64,
}

/// Detour capture: how much of the obstacle-free Reeds-Shepp distance's error a model
/// removes, by how much the obstacles lengthen each pair (cost / RS). A model that has
/// learned nothing about obstacles has a [`DetourCapture::ratio`] of 1 or more; a perfect
/// one, 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DetourCapture {
    /// The bins of [`DETOUR_EDGES`], in order.
    pub bins: Vec<DetourBin>,
    /// Every pair with cost / RS ≥ [`DETOUR_RATIO`], together.
    pub detour: DetourBin,
    /// `detour.model_median_rel / detour.rs_median_rel`: the model-to-RS error ratio on the
    /// detour pairs (NaN without detour pairs).
    pub ratio: f64,
}

impl DetourCapture {
    /// Detour capture of predictions `pred` against costs `truth`, with the obstacle-free
    /// RS distances `rs` of the same pairs. Pairs with a cost or RS of zero are left out.
    #[must_use]
    pub fn of(pred: &[f64], truth: &[f64], rs: &[f64]) -> DetourCapture {
        let rows: Vec<(f64, f64, f64)> = pred
            .iter()
            .zip(truth)
            .zip(rs)
            .filter(|((p, t), r)| p.is_finite() && **t > 1e-9 && **r > 1e-9)
            .map(|((&p, &t), &r)| (t / r, (r - t).abs() / t, (p - t).abs() / t))
            .collect();
        let bin = |lo: f64, hi: f64| -> DetourBin {
            let mut rs_err = Vec::new();
            let mut model_err = Vec::new();
            let mut closer = 0usize;
            for &(ratio, er, em) in &rows {
                if ratio >= lo && ratio < hi {
                    rs_err.push(er);
                    model_err.push(em);
                    closer += usize::from(em < er);
                }
            }
            rs_err.sort_by(f64::total_cmp);
            model_err.sort_by(f64::total_cmp);
            let n = rs_err.len();
            DetourBin {
                lo,
                hi,
                pairs: n,
                rs_median_rel: quantile(&rs_err, 0.5),
                model_median_rel: quantile(&model_err, 0.5),
                model_closer: if n == 0 { f64::NAN } else { closer as f64 / n as f64 },
            }
        };
        let mut edges = vec![f64::NEG_INFINITY];
        edges.extend(DETOUR_EDGES);
        edges.push(f64::INFINITY);
        let bins = edges.windows(2).map(|e| bin(e[0], e[1])).collect();
        let detour = bin(DETOUR_RATIO, f64::INFINITY);
        let ratio = detour.model_median_rel / detour.rs_median_rel;
        DetourCapture { bins, detour, ratio }
    }
}

/// Errors overall, on hard pairs and on near pairs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Every pair.
    pub all: ErrorStats,
    /// Pairs whose true cost exceeds [`HARD_RATIO`] × their Euclidean distance.
    pub hard: ErrorStats,
    /// Pairs closer than [`NEAR_RHO`] · ρ.
    pub near: ErrorStats,
    /// Mean squared error of the scaled costs (the training loss).
    pub scaled_mse: f64,
    /// Detour capture against the obstacle-free RS distance (absent in reports written
    /// before it existed).
    #[serde(default)]
    pub detour: Option<DetourCapture>,
}

/// Predictions and truths of a set of pairs, with what classifies them.
#[derive(Clone, Debug, Default)]
pub(crate) struct Collected {
    pub pred: Vec<f64>,
    pub truth: Vec<f64>,
    pub euclid: Vec<f64>,
    pub rho: Vec<f64>,
    /// Obstacle-free RS distance of each pair.
    pub rs: Vec<f64>,
    pub scaled_se: f64,
    /// The part of `scaled_se` from overestimates (the expectile loss's).
    pub scaled_se_over: f64,
}

impl Collected {
    pub fn report(&self) -> EvalReport {
        let pick = |f: &dyn Fn(usize) -> bool| -> ErrorStats {
            let idx: Vec<usize> = (0..self.pred.len()).filter(|&i| f(i)).collect();
            let p: Vec<f64> = idx.iter().map(|&i| self.pred[i]).collect();
            let t: Vec<f64> = idx.iter().map(|&i| self.truth[i]).collect();
            ErrorStats::of(&p, &t)
        };
        EvalReport {
            all: pick(&|_| true),
            hard: pick(&|i| self.truth[i] > HARD_RATIO * self.euclid[i]),
            near: pick(&|i| self.euclid[i] < NEAR_RHO * self.rho[i]),
            scaled_mse: self.scaled_mse(),
            detour: Some(DetourCapture::of(&self.pred, &self.truth, &self.rs)),
        }
    }

    /// Mean squared error of the scaled costs (the MSE training loss).
    fn scaled_mse(&self) -> f64 {
        self.scaled_se / self.pred.len().max(1) as f64
    }

    /// The value of `loss` over these pairs: the scaled MSE, or the mean squared relative
    /// error against the truth.
    pub fn loss(&self, loss: Loss) -> f64 {
        match loss {
            Loss::Mse => self.scaled_mse(),
            Loss::Expectile { over } => {
                (self.scaled_se + (over - 1.0) * self.scaled_se_over)
                    / self.pred.len().max(1) as f64
            }
            Loss::Relative { floor } => {
                let se: f64 = self
                    .pred
                    .iter()
                    .zip(&self.truth)
                    .map(|(p, t)| ((p - t) / t.max(floor)).powi(2))
                    .sum();
                se / self.pred.len().max(1) as f64
            }
        }
    }
}

/// A held-out workspace ready for repeated evaluation.
#[derive(Clone, Debug)]
pub(crate) struct ValWorkspace {
    pub prepared: Prepared,
    pub truth: Vec<f64>,
    pub euclid: Vec<f64>,
    /// Obstacle-free RS distance of each pair.
    pub rs: Vec<f64>,
    pub rho: f64,
    pub bounds: world::Bounds,
}

/// Loads every workspace of `source` with up to `pairs` seeded pairs each.
pub(crate) fn load_validation(
    source: &dyn SampleSource,
    only: Option<&[u32]>,
    pairs: usize,
    seed: u64,
    model: &crate::ModelConfig,
    rs_truth: bool,
) -> Result<Vec<ValWorkspace>, NetError> {
    let mut out = Vec::new();
    for (g, members) in source.groups().iter().enumerate() {
        if let Some(only) = only
            && !members.iter().any(|m| only.contains(m))
        {
            continue;
        }
        for ws in source.load_group(g)? {
            if only.is_some_and(|o| !o.contains(&ws.index)) {
                continue;
            }
            let rows = choose(ws.pairs.len(), pairs, mix(seed, 0x0076_616c, u64::from(ws.index)));
            let prepared = Prepared::new(
                &ws,
                Some(&rows),
                model,
                CostScale::WorkspaceDiagonal,
                &source.name(),
            )?;
            let rs = ReedsShepp::new(ws.rho).map_err(|e| NetError::InvalidConfig {
                field: "rho",
                value: format!("{} ({e})", ws.rho),
                reason: "rs-curves refuses this turning radius",
            })?;
            let rs_pairs: Vec<(Pose, Pose)> = rows
                .iter()
                .filter_map(|&r| ws.pairs.get(r))
                .map(|p| (Pose::new(p[0], p[1], p[2]), Pose::new(p[3], p[4], p[5])))
                .collect();
            // The batched query, bit-identical to `distance` per pair; a pair it cannot take
            // is NaN, as it always was here, so its error needs no handling of its own.
            let mut rs_len = vec![0.0; rs_pairs.len()];
            let _ = rs.distances(&rs_pairs, &mut rs_len);
            let truth: Vec<f64> = if rs_truth {
                rs_len.clone()
            } else {
                rows.iter().filter_map(|&r| ws.costs.get(r).copied()).collect()
            };
            let euclid: Vec<f64> = rows
                .iter()
                .filter_map(|&r| ws.pairs.get(r))
                .map(|p| (p[3] - p[0]).hypot(p[4] - p[1]))
                .collect();
            out.push(ValWorkspace {
                prepared,
                truth,
                euclid,
                rs: rs_len,
                rho: ws.rho,
                bounds: ws.bounds,
            });
        }
    }
    Ok(out)
}

/// Collects predictions for validation workspaces given a function from a workspace to its
/// scaled predictions.
pub(crate) fn collect(
    val: &[ValWorkspace],
    mut predict: impl FnMut(&ValWorkspace) -> Result<Vec<f32>, NetError>,
) -> Result<Collected, NetError> {
    let mut c = Collected::default();
    for v in val {
        let pred = predict(v)?;
        for (i, &ps) in pred.iter().enumerate() {
            let ys = v.prepared.item.y[i];
            let e = f64::from(ps) - f64::from(ys);
            c.scaled_se += e * e;
            if e > 0.0 {
                c.scaled_se_over += e * e;
            }
            c.pred.push(v.prepared.enc.unscale_cost(ps));
            c.truth.push(v.truth[i]);
            c.euclid.push(v.euclid[i]);
            c.rs.push(v.rs.get(i).copied().unwrap_or(f64::NAN));
            c.rho.push(v.rho);
        }
    }
    Ok(c)
}

/// What predictions are compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Truth {
    /// The costs stored with the data.
    Dataset,
    /// The exact obstacle-free Reeds-Shepp length of each pair (the true cost-to-go in
    /// obstacle-free workspaces).
    ReedsShepp,
}

/// Evaluates `model` on up to `pairs_per_workspace` seeded pairs of every workspace of
/// `source`, using the point clouds stored with the data, against `truth`.
pub fn evaluate(
    model: &Model,
    source: &dyn SampleSource,
    pairs_per_workspace: usize,
    seed: u64,
    truth: Truth,
) -> Result<EvalReport, NetError> {
    let val = load_validation(
        source,
        None,
        pairs_per_workspace,
        seed,
        model.config(),
        truth == Truth::ReedsShepp,
    )?;
    if val.is_empty() {
        return Err(NetError::NoData {
            what: "evaluation workspaces",
            reason: format!("{} is empty", source.name()),
        });
    }
    let lay = model.config().layout();
    let c = collect(&val, |v| {
        let pts: Vec<[f32; 2]> = v.prepared.cloud.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
        let theta = model.theta_for_cloud(&pts, "validation")?;
        let mut out =
            predict_items(model.config().head, lay, &theta, std::slice::from_ref(&v.prepared.item));
        Ok(out.pop().unwrap_or_default())
    })?;
    Ok(c.report())
}

/// Accuracy in free space against the exact Reeds-Shepp length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FreeSpaceReport {
    /// Every pair.
    pub all: ErrorStats,
    /// Pairs closer than [`NEAR_RHO`] · ρ.
    pub near: ErrorStats,
}

/// Compares `model` in the obstacle-free `workspace` with the exact Reeds-Shepp length on
/// `pairs` random pairs (uniform positions inside the bounds, uniform headings; `all`) and
/// on as many random pairs closer than 2ρ (`near`), through [`Model::function`] (the
/// planner's path).
pub fn evaluate_free_space(
    model: &Model,
    workspace: &world::Workspace,
    rho: f64,
    pairs: usize,
    seed: u64,
) -> Result<FreeSpaceReport, NetError> {
    let rs = ReedsShepp::new(rho).map_err(|e| NetError::InvalidConfig {
        field: "rho",
        value: format!("{rho} ({e})"),
        reason: "rs-curves refuses this turning radius",
    })?;
    let b = workspace.bounds;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pi = std::f64::consts::PI;
    let pose = |rng: &mut ChaCha8Rng| {
        Pose::new(
            b.xmin + rng.random::<f64>() * b.width(),
            b.ymin + rng.random::<f64>() * b.height(),
            rng.random::<f64>() * 2.0 * pi - pi,
        )
    };
    let mut far = Vec::with_capacity(pairs);
    let mut near = Vec::with_capacity(pairs);
    while far.len() < pairs {
        far.push((pose(&mut rng), pose(&mut rng)));
    }
    while near.len() < pairs {
        let s = pose(&mut rng);
        let r = rng.random::<f64>().sqrt() * NEAR_RHO * rho;
        let a = rng.random::<f64>() * 2.0 * pi;
        let t =
            Pose::new(s.x + r * a.cos(), s.y + r * a.sin(), rng.random::<f64>() * 2.0 * pi - pi);
        if b.contains([t.x, t.y]) {
            near.push((s, t));
        }
    }
    let f = model.function(workspace, rho)?;
    let score = |set: &[(Pose, Pose)]| -> ErrorStats {
        let truth: Vec<f64> =
            set.par_iter().map(|(s, t)| rs.distance(s, t).unwrap_or(f64::NAN)).collect();
        let pred: Vec<f64> = set
            .par_chunks(64)
            .map_init(
                || f.clone(),
                |f, chunk| {
                    chunk
                        .iter()
                        .map(|(s, t)| {
                            let mut out = [0.0];
                            f.set_goal(t);
                            f.costs(std::slice::from_ref(s), &mut out);
                            out[0]
                        })
                        .collect::<Vec<f64>>()
                },
            )
            .flatten()
            .collect();
        ErrorStats::of(&pred, &truth)
    };
    Ok(FreeSpaceReport { all: score(&far), near: score(&near) })
}
