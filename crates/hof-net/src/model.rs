//! `Model`: a trained (or freshly initialised) network with its sidecar, the model files
//! on disk, and the factory of per-workspace [`C2gFunction`]s.
//!
//! A model folder holds `model.safetensors` (every parameter, f32) and `model.ron`, the
//! sidecar: format version, architecture, feature encoding, cost scale, workspace bounds,
//! ρ, the dataset it was trained on, the weights file's SHA-256.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rs_curves::ReedsShepp;
use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};

use crate::features::{CostScale, FeatureEncoding, encoding_name};
use crate::function::C2gFunction;
use crate::head::BlockedHead;
use crate::params::{F32View, HEAD_WEIGHT, Params, read_file, to_safetensors, write_atomic};
use crate::pointnet::{self, Plan};
use crate::{ModelConfig, NetError};

/// The model file format this build reads and writes.
pub const MODEL_FORMAT_VERSION: u32 = 1;
/// File name of the weights in a model folder.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// File name of the sidecar in a model folder.
pub const SIDECAR_FILE: &str = "model.ron";

/// The sidecar `model.ron`: everything needed to use the weights correctly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCard {
    /// [`MODEL_FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// The architecture (encoder sizes, width, head kind, points per cloud and cloud seed).
    pub architecture: ModelConfig,
    /// The feature encoding's name ([`crate::FEATURE_ENCODING`], or
    /// [`crate::GEODESIC_ENCODING`] with geodesic inputs).
    pub feature_encoding: String,
    /// Inputs of the generated MLP (8, or 13 with geodesic inputs).
    pub input_features: usize,
    /// How costs were scaled for the network.
    pub cost_scale: CostScale,
    /// Bounds `[xmin, xmax, ymin, ymax]` of the training workspaces, if known.
    pub bounds: Option<[f64; 4]>,
    /// Turning radius of the training data, if known.
    pub rho: Option<f64>,
    /// The dataset trained on (folder and profile), if any.
    pub dataset: Option<String>,
    /// Which sampler made that dataset (adaptive or uniform), when known; absent in cards
    /// written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dataset_kind: Option<dataset_io::DatasetKind>,
    /// Optimiser steps taken.
    pub trained_steps: u64,
    /// Validation loss (MSE of scaled costs) of these weights, if measured.
    pub validation_loss: Option<f64>,
    /// Weights and biases of the generated MLP.
    pub generated_params: usize,
    /// The weights file, a plain name inside the folder.
    pub weights_file: String,
    /// SHA-256 of the weights file.
    pub weights_sha256: String,
}

impl ModelCard {
    fn new(cfg: &ModelConfig) -> ModelCard {
        ModelCard {
            format_version: MODEL_FORMAT_VERSION,
            architecture: cfg.clone(),
            feature_encoding: encoding_name(&cfg.inputs).into(),
            input_features: cfg.pair_features(),
            cost_scale: CostScale::WorkspaceDiagonal,
            bounds: None,
            rho: None,
            dataset: None,
            dataset_kind: None,
            trained_steps: 0,
            validation_loss: None,
            generated_params: cfg.generated_params(),
            weights_file: WEIGHTS_FILE.into(),
            weights_sha256: String::new(),
        }
    }
}

/// Where and on what a model was trained; recorded in the sidecar.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// Bounds of the training workspaces.
    pub bounds: Option<world::Bounds>,
    /// Turning radius of the training data.
    pub rho: Option<f64>,
    /// The dataset (folder and profile).
    pub dataset: Option<String>,
    /// Which sampler made it.
    pub dataset_kind: Option<dataset_io::DatasetKind>,
}

/// A network: PointNet encoder plus linear HOF head, with its sidecar.
pub struct Model {
    card: ModelCard,
    /// Every parameter but the head's weights, which `head` holds (`params.head_w` is empty).
    params: Params,
    /// The head's weights, in the column blocks the inference product streams.
    head: BlockedHead,
    /// The encoder's layers, for the hand-written forward pass (`pointnet::encode`).
    plan: Plan,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model").field("card", &self.card).finish_non_exhaustive()
    }
}

impl Model {
    /// An untrained model with every weight drawn from `ChaCha8Rng::seed_from_u64(seed)`.
    pub fn init(cfg: &ModelConfig, seed: u64) -> Result<Model, NetError> {
        cfg.validate()?;
        Model::from_params(ModelCard::new(cfg), Params::init(cfg, seed))
    }

    pub(crate) fn from_params(card: ModelCard, mut params: Params) -> Result<Model, NetError> {
        let plan = Plan::new(&card.architecture);
        let head = BlockedHead::from_rows(&params.head_w, params.latent, params.generated);
        params.head_w = Vec::new();
        Ok(Model { card, params, head, plan })
    }

    /// Builds a model from trained parameters and what it was trained on.
    pub(crate) fn trained(
        cfg: &ModelConfig,
        params: Params,
        prov: &Provenance,
        steps: u64,
        val: Option<f64>,
    ) -> Result<Model, NetError> {
        let mut card = ModelCard::new(cfg);
        card.bounds = prov.bounds.map(|b| [b.xmin, b.xmax, b.ymin, b.ymax]);
        card.rho = prov.rho;
        card.dataset.clone_from(&prov.dataset);
        card.dataset_kind = prov.dataset_kind;
        card.trained_steps = steps;
        card.validation_loss = val;
        Model::from_params(card, params)
    }

    /// The architecture.
    #[must_use]
    pub fn config(&self) -> &ModelConfig {
        &self.card.architecture
    }

    /// The sidecar as it would be written (its checksum is filled in by [`Model::save`]).
    #[must_use]
    pub fn card(&self) -> &ModelCard {
        &self.card
    }

    /// Writes `model.safetensors` and then `model.ron` into `dir` (created if missing),
    /// each atomically.
    pub fn save(&self, dir: &Path) -> Result<(), NetError> {
        let weights = dir.join(WEIGHTS_FILE);
        let rows = self.head.to_rows();
        let tensors = self
            .params
            .views()
            .into_iter()
            .map(|(n, shape, data)| {
                let data = if n == HEAD_WEIGHT { rows.as_slice() } else { data };
                (n.to_string(), F32View { shape, data })
            })
            .collect();
        let meta =
            HashMap::from([("format_version".to_string(), MODEL_FORMAT_VERSION.to_string())]);
        let bytes = to_safetensors(tensors, meta, &weights)?;
        let mut card = self.card.clone();
        card.weights_file = WEIGHTS_FILE.into();
        card.weights_sha256 = dataset_io::sha256_hex(&bytes);
        let sidecar = dir.join(SIDECAR_FILE);
        let text = ron::ser::to_string_pretty(&card, ron::ser::PrettyConfig::default())
            .map_err(|e| NetError::BadFile { path: sidecar.clone(), reason: e.to_string() })?;
        write_atomic(&weights, &bytes)?;
        write_atomic(&sidecar, format!("{text}\n").as_bytes())
    }

    /// Reads a model folder written by [`Model::save`]: checks the sidecar's format
    /// version and feature encoding, the architecture, the weights' checksum and every
    /// tensor's name, shape and dtype. Errors name the file and what does not match.
    pub fn load(dir: &Path) -> Result<Model, NetError> {
        let sidecar = dir.join(SIDECAR_FILE);
        let text = String::from_utf8(read_file(
            &sidecar,
            "`cargo xtask train` writes it next to the weights",
        )?)
        .map_err(|e| NetError::BadFile { path: sidecar.clone(), reason: e.to_string() })?;
        let card = parse_card(&text, &sidecar)?;
        card.architecture
            .validate()
            .map_err(|e| NetError::BadFile { path: sidecar.clone(), reason: e.to_string() })?;
        let (want, inputs) =
            (encoding_name(&card.architecture.inputs), card.architecture.pair_features());
        if card.feature_encoding != want || card.input_features != inputs {
            return Err(NetError::BadFile {
                path: sidecar,
                reason: format!(
                    "feature encoding {} with {} inputs; this build reads its architecture as {want} with {inputs}",
                    card.feature_encoding, card.input_features
                ),
            });
        }
        if card.generated_params != card.architecture.generated_params() {
            return Err(NetError::BadFile {
                path: sidecar,
                reason: format!(
                    "generated_params = {} but width {} implies {}",
                    card.generated_params,
                    card.architecture.width,
                    card.architecture.generated_params()
                ),
            });
        }
        let plain = !card.weights_file.is_empty()
            && Path::new(&card.weights_file)
                .file_name()
                .is_some_and(|n| n == card.weights_file.as_str());
        if !plain {
            return Err(NetError::BadFile {
                path: sidecar,
                reason: format!(
                    "weights_file {:?} must be a plain file name in the folder",
                    card.weights_file
                ),
            });
        }
        let weights = dir.join(&card.weights_file);
        let bytes = read_file(&weights, "the sidecar names it; copy the whole model folder")?;
        let sha = dataset_io::sha256_hex(&bytes);
        if sha != card.weights_sha256 {
            return Err(NetError::ChecksumMismatch {
                path: weights,
                expected: card.weights_sha256,
                found: sha,
            });
        }
        let st = SafeTensors::deserialize(&bytes).map_err(|e| NetError::BadFile {
            path: weights.clone(),
            reason: format!("not safetensors: {e}"),
        })?;
        let params = Params::from_safetensors(&st, "", &card.architecture, &weights)?;
        Model::from_params(card, params)
    }

    /// The cost-to-go function of `workspace` for turning radius `rho`: draws the obstacle
    /// point cloud (`points_per_cloud` points, seeded by `cloud_seed` of the architecture),
    /// runs the encoder and head once, and keeps the generated MLP as plain f32.
    ///
    /// The encoder is the hand-written forward pass training uses (the same bits as
    /// training's), split over the current rayon pool, and so is the head's product; with
    /// geodesic inputs the workspace's holonomic grid is built on another thread meanwhile.
    ///
    /// Fails when the model was trained for another ρ or another workspace size.
    pub fn function(
        &self,
        workspace: &world::Workspace,
        rho: f64,
    ) -> Result<C2gFunction, NetError> {
        let mut all = self.functions(&[workspace], rho)?;
        all.pop().ok_or(NetError::InvalidConfig {
            field: "workspaces",
            value: "[]".into(),
            reason: "no workspace was given",
        })
    }

    /// [`Model::function`] for several workspaces at once, in their order: the head's
    /// weights are read once for all of them, so that `n` workspaces take far less than `n`
    /// calls where the head is larger than the caches (W = 256). Each function is the same,
    /// bit for bit, as [`Model::function`] makes for its workspace alone.
    pub fn functions(
        &self,
        workspaces: &[&world::Workspace],
        rho: f64,
    ) -> Result<Vec<C2gFunction>, NetError> {
        self.functions_with(workspaces, rho, false)
    }

    /// [`Model::function`] as it was made before issue 18's kernels: the head's product one
    /// latent row at a time for the baseline CPU, the holonomic grid with a full collision
    /// check per edge, and the default goal's distance field computed at once. The same
    /// function, bit for bit; kept for side-by-side benches and the test that says so.
    #[doc(hidden)]
    pub fn function_baseline(
        &self,
        workspace: &world::Workspace,
        rho: f64,
    ) -> Result<C2gFunction, NetError> {
        let mut all = self.functions_with(&[workspace], rho, true)?;
        all.pop().ok_or(NetError::InvalidConfig {
            field: "workspaces",
            value: "[]".into(),
            reason: "no workspace was given",
        })
    }

    fn functions_with(
        &self,
        workspaces: &[&world::Workspace],
        rho: f64,
        baseline: bool,
    ) -> Result<Vec<C2gFunction>, NetError> {
        use rayon::prelude::*;
        let cfg = &self.card.architecture;
        let rs = self.check(workspaces, rho)?;
        let n = cfg.points_per_cloud;
        let make_theta = || -> Result<Vec<f32>, NetError> {
            let z: Vec<Vec<f32>> = workspaces
                .par_iter()
                .map(|ws| {
                    let mut rng = ChaCha8Rng::seed_from_u64(cfg.cloud_seed);
                    let cloud = ws.point_cloud(n, &mut rng);
                    let flat = crate::data::cloud_input(&cloud, n, &ws.name)?;
                    Ok(pointnet::encode(&self.plan, &self.params.encoder, &flat, n))
                })
                .collect::<Result<_, NetError>>()?;
            let (bias, z) = (&self.params.head_b, z.concat());
            Ok(if baseline {
                self.head.forward_one_by_one(bias, &z, workspaces.len())
            } else {
                self.head.forward(bias, &z, workspaces.len())
            })
        };
        let build = if baseline {
            world::HolonomicGrid::new_edge_by_edge
        } else {
            world::HolonomicGrid::new
        };
        let make_grids = || -> Result<Vec<_>, NetError> {
            workspaces
                .par_iter()
                .map(|ws| Ok((cfg.inputs.grid_with(ws, build)?, cfg.inputs.checker(ws, rho)?)))
                .collect()
        };
        let (theta, grids) = rayon::join(make_theta, make_grids);
        let (theta, grids) = (theta?, grids?);
        let lay = cfg.layout();
        let p = lay.params();
        Ok(workspaces
            .iter()
            .zip(grids)
            .zip(theta.chunks_exact(p.max(1)))
            .map(|((ws, (grid, checker)), th)| {
                let enc = FeatureEncoding::new(&ws.bounds, self.card.cost_scale);
                let mut f = C2gFunction::new(th, lay, enc, cfg.head, rs, grid, checker);
                if baseline {
                    // The default goal's distance field at once, as `new` once computed it.
                    f.settle_field();
                }
                f
            })
            .collect())
    }

    /// Checks `rho` and the workspaces' sizes against the sidecar; the Reeds-Shepp metric.
    fn check(&self, workspaces: &[&world::Workspace], rho: f64) -> Result<ReedsShepp, NetError> {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(NetError::InvalidConfig {
                field: "rho",
                value: rho.to_string(),
                reason: "the turning radius must be finite and > 0",
            });
        }
        if let Some(r) = self.card.rho
            && (r - rho).abs() > 1e-9 * r.abs().max(1.0)
        {
            return Err(NetError::Incompatible {
                what: "rho",
                model: r,
                asked: rho,
                hint: "train a model for this turning radius",
            });
        }
        if let Some([x0, x1, y0, y1]) = self.card.bounds {
            for b in workspaces.iter().map(|ws| &ws.bounds) {
                for (what, model, asked) in [
                    ("workspace width", x1 - x0, b.width()),
                    ("workspace height", y1 - y0, b.height()),
                ] {
                    if (model - asked).abs() > 1e-6 * model.abs().max(1.0) {
                        return Err(NetError::Incompatible {
                            what,
                            model,
                            asked,
                            hint: "features are normalised by the bounds: use a model trained on workspaces of this size",
                        });
                    }
                }
            }
        }
        ReedsShepp::new(rho).map_err(|e| NetError::InvalidConfig {
            field: "rho",
            value: format!("{rho} ({e})"),
            reason: "rs-curves refuses this turning radius",
        })
    }

    /// The generated weights for a point cloud (points in [0, 1]²), resampled to
    /// `points_per_cloud` points.
    pub(crate) fn theta_for_cloud(
        &self,
        cloud: &[[f32; 2]],
        name: &str,
    ) -> Result<Vec<f32>, NetError> {
        let n = self.card.architecture.points_per_cloud;
        let flat = crate::data::cloud_input(cloud, n, name)?;
        let z = pointnet::encode(&self.plan, &self.params.encoder, &flat, n);
        Ok(self.head.forward(&self.params.head_b, &z, 1))
    }

    /// The model folder's weights and sidecar paths.
    #[must_use]
    pub fn files(dir: &Path) -> (PathBuf, PathBuf) {
        (dir.join(WEIGHTS_FILE), dir.join(SIDECAR_FILE))
    }
}

/// Parses a sidecar, checking the format version before the fields so that a file from
/// another version says so rather than naming an unknown field.
fn parse_card(text: &str, path: &Path) -> Result<ModelCard, NetError> {
    #[derive(Deserialize)]
    struct VersionOnly {
        format_version: u32,
    }
    let v: VersionOnly = ron::from_str(text).map_err(|e| NetError::BadFile {
        path: path.to_path_buf(),
        reason: format!("not a model sidecar: {e}"),
    })?;
    if v.format_version != MODEL_FORMAT_VERSION {
        return Err(NetError::FormatVersion {
            path: path.to_path_buf(),
            found: v.format_version,
            expected: MODEL_FORMAT_VERSION,
        });
    }
    ron::from_str(text)
        .map_err(|e| NetError::BadFile { path: path.to_path_buf(), reason: e.to_string() })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use candle_core::{Device, Module, Tensor};
    use rs_curves::Pose;

    use super::*;
    use crate::step::head_forward;
    use crate::{HeadKind, Inputs, PointNetEncoder};

    fn walled() -> world::Workspace {
        let p = world::Problem::from_json_str(world::BOXES5_JSON).unwrap();
        p.workspace
    }

    fn small_cfg() -> ModelConfig {
        ModelConfig {
            width: 32,
            point_layers: vec![16, 32, 64],
            global_layers: vec![48, 64],
            points_per_cloud: 300,
            head: HeadKind::LowerBound,
            inputs: Inputs::Geodesic { resolution: 0.5 },
            ..ModelConfig::default()
        }
    }

    /// The generated weights through the candle encoder, the inference path before the
    /// hand-written one replaced it.
    fn candle_theta(model: &Model, cloud: &[[f32; 2]]) -> (Vec<f32>, Vec<f32>) {
        let cfg = model.config();
        let n = cfg.points_per_cloud;
        let encoder =
            PointNetEncoder::new(cfg, model.params.encoder_vb(&Device::Cpu).unwrap()).unwrap();
        let flat = crate::data::cloud_input(cloud, n, "test").unwrap();
        let t = Tensor::from_slice(&flat, (1, n, 2), &Device::Cpu).unwrap();
        let z = encoder.forward(&t).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let mut params = model.params.clone();
        params.head_w = model.head.to_rows();
        (head_forward(&params, &z, 1), z)
    }

    #[test]
    fn generated_weights_match_the_candle_encoder_path_within_rounding() {
        let cfg = small_cfg();
        let model = Model::init(&cfg, 3).unwrap();
        let ws = walled();
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.cloud_seed);
        let cloud = ws.point_cloud(cfg.points_per_cloud, &mut rng);
        let got = model.theta_for_cloud(&cloud, "test").unwrap();
        let (want, z) = candle_theta(&model, &cloud);
        let (latent, p) = (model.params.latent, model.params.generated);
        let head_w = model.head.to_rows();
        assert_eq!((got.len(), want.len()), (p, p));
        // Each weight is a sum of `latent` products; two encoders that round differently
        // give latent codes a few ulps apart, so the weights may differ by a few ulps of the
        // sum of the products' magnitudes, and by no more.
        let mut worst = 0.0f64;
        for j in 0..p {
            let scale = f64::from(model.params.head_b[j].abs())
                + (0..latent).map(|i| f64::from((z[i] * head_w[i * p + j]).abs())).sum::<f64>();
            let d = f64::from((got[j] - want[j]).abs()) / scale.max(f64::from(f32::MIN_POSITIVE));
            worst = worst.max(d);
        }
        assert!(worst < 1e-6, "worst relative difference {worst}");
        // It is not the same code by accident: a single wrong weight would show.
        let mut broken = got.clone();
        broken[p / 2] += 1e-3;
        assert!(broken.iter().zip(&want).any(|(a, b)| (a - b).abs() > 1e-4));
    }

    #[test]
    fn functions_are_the_baseline_paths_bit_for_bit() {
        // Latent codes of 64 (whole groups of the head's four rows) and 30 (two left over).
        let mut gen_cfg = world::GeneratorConfig::cluttered();
        gen_cfg.count = [5, 8];
        let mut cluttered = gen_cfg.generate(9).unwrap();
        cluttered.robot = world::Footprint::Disc { radius: 0.25 };
        for global_layers in [vec![48, 64], vec![30]] {
            let cfg = ModelConfig { global_layers, ..small_cfg() };
            let model = Model::init(&cfg, 5).unwrap();
            for ws in [walled(), cluttered.clone()] {
                let mut fast = model.function(&ws, 1.0).unwrap();
                let mut base = model.function_baseline(&ws, 1.0).unwrap();
                let mut rng = ChaCha8Rng::seed_from_u64(1);
                let configs: Vec<Pose> = (0..300)
                    .map(|_| {
                        use rand::Rng;
                        Pose::new(
                            rng.random::<f64>() * 10.0,
                            rng.random::<f64>() * 10.0,
                            rng.random::<f64>() * 6.0 - 3.0,
                        )
                    })
                    .collect();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                // The default goal's field comes with the first call, not with the function.
                assert!(fast.distance_field().is_none());
                assert!(base.distance_field().is_some());
                let (mut a, mut b) = (vec![0.0; 300], vec![0.0; 300]);
                fast.costs(&configs, &mut a);
                base.costs(&configs, &mut b);
                assert_eq!(bits(&a), bits(&b), "{}, default goal", ws.name);
                assert!(fast.distance_field().is_some());
                for goal in [Pose::new(8.5, 1.5, 0.3), Pose::new(1.0, 9.0, -2.0)] {
                    let (mut a, mut b) = (vec![0.0; 300], vec![0.0; 300]);
                    fast.set_goal(&goal);
                    base.set_goal(&goal);
                    // A goal's field waits for its first costs call (none for a plan that
                    // needs no cost).
                    assert!(fast.distance_field().is_none());
                    fast.costs(&configs, &mut a);
                    assert!(fast.distance_field().is_some());
                    base.costs(&configs, &mut b);
                    assert!(a.iter().filter(|c| c.is_finite()).count() > 200);
                    assert_eq!(bits(&a), bits(&b), "{}", ws.name);
                }
            }
        }
    }

    #[test]
    fn a_batch_of_workspaces_gives_each_workspaces_function_bit_for_bit() {
        let cfg = small_cfg();
        let model = Model::init(&cfg, 4).unwrap();
        let open = world::Workspace::open(
            "open",
            world::Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 },
        );
        let walled = walled();
        let spaces = [&walled, &open, &walled];
        let batch = model.functions(&spaces, 1.0).unwrap();
        assert_eq!(batch.len(), 3);
        let configs: Vec<Pose> = (0..40)
            .map(|i| Pose::new(0.5 + 0.2 * f64::from(i), 9.0 - 0.2 * f64::from(i), f64::from(i)))
            .collect();
        let goal = Pose::new(8.5, 1.5, 0.3);
        let mut seen = Vec::new();
        for (mut f, ws) in batch.into_iter().zip(spaces) {
            let mut one = model.function(ws, 1.0).unwrap();
            let (mut a, mut b) = (vec![0.0; 40], vec![0.0; 40]);
            f.set_goal(&goal);
            one.set_goal(&goal);
            f.costs(&configs, &mut a);
            one.costs(&configs, &mut b);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "{}", ws.name);
            seen.push(bits(&a));
        }
        // The two workspaces got different functions, the repeated one the same.
        assert_ne!(seen[0], seen[1]);
        assert_eq!(seen[0], seen[2]);
        assert!(model.functions(&[], 1.0).unwrap().is_empty());
    }
}
