//! Every trainable tensor of a model as flat f32 in a fixed order: seeded initialisation,
//! candle var builders for the encoder, and the safetensors encoding shared by model files
//! and checkpoints.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, SafeTensors, View};

use crate::encoder::encoder_tensors;
use crate::{HeadKind, ModelConfig, NetError};

/// Name of the head's weight `[latent, generated]` in weight files.
pub(crate) const HEAD_WEIGHT: &str = "head.weight";
/// Name of the head's bias `[generated]` in weight files.
pub(crate) const HEAD_BIAS: &str = "head.bias";

/// One named tensor.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Named {
    pub name: String,
    pub shape: Vec<usize>,
    pub data: Vec<f32>,
}

/// All parameters: encoder tensors (names start with `encoder.`), then the head.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Params {
    pub encoder: Vec<Named>,
    /// `[latent, generated]`, row-major.
    pub head_w: Vec<f32>,
    /// `[generated]`.
    pub head_b: Vec<f32>,
    pub latent: usize,
    pub generated: usize,
}

/// Uniform in `[-bound, bound)`.
fn uniform(rng: &mut ChaCha8Rng, bound: f64) -> f32 {
    ((rng.random::<f64>() * 2.0 - 1.0) * bound) as f32
}

impl Params {
    /// The expected names and shapes for `cfg`, in storage order.
    pub fn expected(cfg: &ModelConfig) -> Vec<(String, Vec<usize>)> {
        let mut out: Vec<(String, Vec<usize>)> =
            encoder_tensors(cfg).into_iter().map(|(n, s)| (format!("encoder.{n}"), s)).collect();
        let p = cfg.generated_params();
        out.push((HEAD_BIAS.into(), vec![p]));
        out.push((HEAD_WEIGHT.into(), vec![cfg.latent(), p]));
        out
    }

    /// Seeded initialisation. Encoder layers: Kaiming-uniform for the leaky ReLU, small
    /// uniform biases. Head bias: one He-initialised c2g MLP shared by every workspace.
    /// Head weight: the workspace-dependent part, whose contribution to each generated
    /// weight has `head_init_scale` times that layer's He standard deviation for the latent
    /// code of a reference cloud.
    pub fn init(cfg: &ModelConfig, seed: u64) -> Params {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let gain = 1.0 + cfg.leaky_slope * cfg.leaky_slope;
        let mut encoder = Vec::new();
        for (name, shape) in encoder_tensors(cfg) {
            let n: usize = shape.iter().product();
            let fan_in = if shape.len() == 2 { shape[1] } else { 0 };
            let fan_in = if fan_in == 0 {
                // A bias: its fan-in is that of the weight just before it.
                encoder.last().map_or(2, |w: &Named| w.shape.get(1).copied().unwrap_or(2))
            } else {
                fan_in
            };
            let bound = if shape.len() == 2 {
                (6.0 / (gain * fan_in as f64)).sqrt()
            } else {
                1.0 / (fan_in as f64).sqrt()
            };
            let data = (0..n).map(|_| uniform(&mut rng, bound)).collect();
            encoder.push(Named { name: format!("encoder.{name}"), shape, data });
        }
        let lay = cfg.layout();
        let p = lay.params();
        let latent = cfg.latent();
        let mut head_b = vec![0.0f32; p];
        let mut sigma = vec![0.0f64; p];
        for (j, b) in head_b.iter_mut().enumerate() {
            let (fan_in, is_bias) = lay.fan_in(j);
            let he = (2.0 / fan_in as f64).sqrt();
            if is_bias {
                sigma[j] = 0.1 * he;
            } else {
                let out_layer = j >= lay.w4();
                let bound = if out_layer {
                    (3.0 / fan_in as f64).sqrt()
                } else {
                    (6.0 / fan_in as f64).sqrt()
                };
                *b = uniform(&mut rng, bound);
                sigma[j] = he;
            }
        }
        if cfg.head == HeadKind::LowerBound {
            // softplus(-2) ≈ 0.13: start near the Reeds-Shepp lower bound.
            head_b[lay.b4()] = -2.0;
        }
        // Scale by the latent code's measured second moment on a reference cloud (points
        // spread over the unit square's boundary), so the initial spread across workspaces
        // does not depend on the encoder's sizes.
        let n = cfg.points_per_cloud;
        let reference: Vec<f32> = (0..n)
            .flat_map(|i| {
                let t = 4.0 * i as f32 / n as f32;
                let (side, u) = (t.floor(), t.fract());
                match side as u32 {
                    0 => [u, 0.0],
                    1 => [1.0, u],
                    2 => [1.0 - u, 1.0],
                    _ => [0.0, 1.0 - u],
                }
            })
            .collect();
        let plan = crate::pointnet::Plan::new(cfg);
        let acts = crate::pointnet::forward(&plan, &encoder, &reference, n);
        let z2 = acts.z().iter().map(|v| f64::from(*v) * f64::from(*v)).sum::<f64>().max(1e-12);
        let s = cfg.head_init_scale / z2.sqrt();
        let mut head_w = vec![0.0f32; latent * p];
        for row in head_w.chunks_exact_mut(p) {
            for (v, sg) in row.iter_mut().zip(&sigma) {
                *v = uniform(&mut rng, 3f64.sqrt() * s * sg);
            }
        }
        Params { encoder, head_w, head_b, latent, generated: p }
    }

    /// Every tensor as (name, shape, data), in storage order.
    pub fn views(&self) -> Vec<(&str, Vec<usize>, &[f32])> {
        let mut v: Vec<(&str, Vec<usize>, &[f32])> = self
            .encoder
            .iter()
            .map(|t| (t.name.as_str(), t.shape.clone(), t.data.as_slice()))
            .collect();
        v.push((HEAD_BIAS, vec![self.generated], &self.head_b));
        v.push((HEAD_WEIGHT, vec![self.latent, self.generated], &self.head_w));
        v
    }

    /// The encoder's tensors as a candle var builder rooted at `encoder`.
    #[cfg(test)]
    pub fn encoder_vb(
        &self,
        device: &candle_core::Device,
    ) -> Result<candle_nn::VarBuilder<'static>, NetError> {
        use candle_core::{DType, Tensor};
        use candle_nn::VarBuilder;
        let mut map = HashMap::new();
        for t in &self.encoder {
            let name = t.name.strip_prefix("encoder.").unwrap_or(&t.name).to_string();
            map.insert(name, Tensor::from_slice(&t.data, t.shape.as_slice(), device)?);
        }
        Ok(VarBuilder::from_tensors(map, DType::F32, device))
    }

    /// Reads the parameters of `cfg` from safetensors `st` (tensor names prefixed with
    /// `prefix`), checking that every tensor exists with the right shape and dtype.
    pub fn from_safetensors(
        st: &SafeTensors<'_>,
        prefix: &str,
        cfg: &ModelConfig,
        path: &Path,
    ) -> Result<Params, NetError> {
        let mut encoder = Vec::new();
        let mut head_b = Vec::new();
        let mut head_w = Vec::new();
        for (name, shape) in Params::expected(cfg) {
            let data = read_f32(st, &format!("{prefix}{name}"), &shape, path)?;
            match name.as_str() {
                HEAD_BIAS => head_b = data,
                HEAD_WEIGHT => head_w = data,
                _ => encoder.push(Named { name, shape, data }),
            }
        }
        Ok(Params {
            encoder,
            head_w,
            head_b,
            latent: cfg.latent(),
            generated: cfg.generated_params(),
        })
    }
}

/// Reads tensor `name` as f32 with shape `shape`; errors name the file and the tensor.
pub(crate) fn read_f32(
    st: &SafeTensors<'_>,
    name: &str,
    shape: &[usize],
    path: &Path,
) -> Result<Vec<f32>, NetError> {
    let view = st.tensor(name).map_err(|_| NetError::MissingTensor {
        path: path.to_path_buf(),
        tensor: name.to_string(),
    })?;
    if view.shape() != shape {
        return Err(NetError::ShapeMismatch {
            path: path.to_path_buf(),
            tensor: name.to_string(),
            expected: shape.to_vec(),
            found: view.shape().to_vec(),
        });
    }
    if view.dtype() != Dtype::F32 {
        return Err(NetError::BadFile {
            path: path.to_path_buf(),
            reason: format!("tensor `{name}` has dtype {:?}, expected F32", view.dtype()),
        });
    }
    Ok(view.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

/// A borrowed f32 tensor for `safetensors::serialize`.
pub(crate) struct F32View<'a> {
    pub shape: Vec<usize>,
    pub data: &'a [f32],
}

impl View for F32View<'_> {
    fn dtype(&self) -> Dtype {
        Dtype::F32
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> Cow<'_, [u8]> {
        let mut out = Vec::with_capacity(self.data.len() * 4);
        for v in self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        Cow::Owned(out)
    }
    fn data_len(&self) -> usize {
        self.data.len() * 4
    }
}

/// Serialises named f32 tensors and string metadata to safetensors bytes.
pub(crate) fn to_safetensors(
    tensors: Vec<(String, F32View<'_>)>,
    metadata: HashMap<String, String>,
    path: &Path,
) -> Result<Vec<u8>, NetError> {
    safetensors::serialize(tensors, Some(metadata)).map_err(|e| NetError::BadFile {
        path: path.to_path_buf(),
        reason: format!("serialising: {e}"),
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed to
/// disk, then renamed over `path`.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), NetError> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| NetError::io("create folder", dir, e))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| NetError::io("create", &tmp, e))?;
        f.write_all(bytes).map_err(|e| NetError::io("write", &tmp, e))?;
        f.sync_all().map_err(|e| NetError::io("sync", &tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| NetError::io("rename", path, e))
}

/// Reads a whole file; a missing file is [`NetError::MissingFile`] with `hint`.
pub(crate) fn read_file(path: &Path, hint: &'static str) -> Result<Vec<u8>, NetError> {
    match std::fs::read(path) {
        Ok(b) => Ok(b),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Err(NetError::MissingFile { path: path.to_path_buf(), hint })
        }
        Err(e) => Err(NetError::io("read", path, e)),
    }
}
