//! One shard: the in-memory [`ShardData`] and its safetensors encoding (five tensors plus
//! the workspaces' geometry as JSON in `__metadata__`).

use crate::manifest::{FORMAT_VERSION, ManifestHeader};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ops::Range;

/// The `__metadata__` key under which a shard stores its workspaces as JSON.
pub const METADATA_KEY: &str = "c2g";

/// One workspace of a shard: its global index, geometry, turning radius and obstacle point
/// cloud (normalised to [0, 1]² by the workspace bounds).
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceEntry {
    /// Global workspace index (the one `workspace_index` refers to).
    pub index: u32,
    /// Bounds, obstacles and robot footprint.
    pub workspace: world::Workspace,
    /// Minimum turning radius the costs were computed with.
    pub rho: f64,
    /// Obstacle point cloud, `points_per_cloud` points in [0, 1]².
    pub points: Vec<[f32; 2]>,
}

/// The content of one shard. Pairs are rows: `pairs[i]` is `(x0, y0, θ0, x1, y1, θ1)` in
/// world units and radians, `costs[i]` its cost-to-go, `workspace_index[i]` the global index
/// of its workspace and `kind[i]` the sample kind that produced it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShardData {
    /// The shard's workspaces, in increasing global index.
    pub workspaces: Vec<WorkspaceEntry>,
    /// Start and goal poses, one row per pair.
    pub pairs: Vec<[f64; 6]>,
    /// Cost-to-go of each pair.
    pub costs: Vec<f64>,
    /// Global workspace index of each pair.
    pub workspace_index: Vec<u32>,
    /// Sample kind of each pair (names in the manifest's `sample_kinds`).
    pub kind: Vec<u8>,
}

impl ShardData {
    /// Number of pairs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether the shard holds no pairs.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The workspace with global index `index`, if the shard holds it.
    #[must_use]
    pub fn workspace(&self, index: u32) -> Option<&WorkspaceEntry> {
        self.workspaces.iter().find(|w| w.index == index)
    }
}

#[derive(Serialize)]
struct MetaOut<'a> {
    format_version: u32,
    shard: u32,
    workspaces: Vec<MetaWorkspaceOut<'a>>,
}

#[derive(Serialize)]
struct MetaWorkspaceOut<'a> {
    index: u32,
    rho: f64,
    workspace: &'a world::Workspace,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MetaIn {
    format_version: u32,
    shard: u32,
    workspaces: Vec<MetaWorkspaceIn>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MetaWorkspaceIn {
    index: u32,
    rho: f64,
    workspace: world::Workspace,
}

/// Checks that `data` fits shard `shard` of `header` and holds only finite values; the
/// message says what does not.
pub(crate) fn validate(
    header: &ManifestHeader,
    range: &Range<u32>,
    data: &ShardData,
) -> Result<(), String> {
    let expected: Vec<u32> = range.clone().collect();
    let got: Vec<u32> = data.workspaces.iter().map(|w| w.index).collect();
    if got != expected {
        return Err(format!("workspaces must be exactly {range:?} in order, got {got:?}"));
    }
    let p = header.points_per_cloud as usize;
    for w in &data.workspaces {
        if w.points.len() != p {
            return Err(format!(
                "workspace {} has {} cloud points, the header says {p}",
                w.index,
                w.points.len()
            ));
        }
        if let Some(pt) = w.points.iter().find(|q| !q.iter().all(|v| v.is_finite())) {
            return Err(format!("workspace {} has a non-finite cloud point {pt:?}", w.index));
        }
        if !(w.rho.is_finite() && w.rho > 0.0) {
            return Err(format!(
                "workspace {} has rho = {}, must be finite and > 0",
                w.index, w.rho
            ));
        }
    }
    let n = data.pairs.len();
    for (name, len) in [
        ("costs", data.costs.len()),
        ("workspace_index", data.workspace_index.len()),
        ("kind", data.kind.len()),
    ] {
        if len != n {
            return Err(format!("{name} has {len} rows, pairs has {n}"));
        }
    }
    for (i, ((pair, cost), wi)) in
        data.pairs.iter().zip(&data.costs).zip(&data.workspace_index).enumerate()
    {
        if !pair.iter().all(|v| v.is_finite()) {
            return Err(format!("pair {i} is not finite: {pair:?}"));
        }
        if !(cost.is_finite() && *cost >= 0.0) {
            return Err(format!("cost {i} = {cost}, must be finite and >= 0"));
        }
        if !range.contains(wi) {
            return Err(format!(
                "pair {i} has workspace_index {wi}, outside the shard's {range:?}"
            ));
        }
    }
    Ok(())
}

/// Encodes a validated shard as safetensors bytes. The bytes depend only on the data:
/// tensors are laid out in a fixed order and `__metadata__` has a single key.
pub(crate) fn encode(
    header: &ManifestHeader,
    shard: u32,
    data: &ShardData,
) -> Result<Vec<u8>, String> {
    let meta = MetaOut {
        format_version: FORMAT_VERSION,
        shard,
        workspaces: data
            .workspaces
            .iter()
            .map(|w| MetaWorkspaceOut { index: w.index, rho: w.rho, workspace: &w.workspace })
            .collect(),
    };
    let json = serde_json::to_string(&meta).map_err(|e| format!("workspace JSON: {e}"))?;
    let w = data.workspaces.len();
    let p = header.points_per_cloud as usize;
    let n = data.pairs.len();

    let points: Vec<u8> = data
        .workspaces
        .iter()
        .flat_map(|ws| ws.points.iter().flatten())
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let pairs: Vec<u8> = data.pairs.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let costs: Vec<u8> = data.costs.iter().flat_map(|v| v.to_le_bytes()).collect();
    let index: Vec<u8> = data.workspace_index.iter().flat_map(|v| v.to_le_bytes()).collect();
    let kind: Vec<u8> = data.kind.clone();

    fn view(dtype: Dtype, shape: Vec<usize>, bytes: &[u8]) -> Result<TensorView<'_>, String> {
        TensorView::new(dtype, shape, bytes).map_err(|e| format!("tensor view: {e}"))
    }
    let tensors = vec![
        ("points", view(Dtype::F32, vec![w, p, 2], &points)?),
        ("pairs", view(Dtype::F64, vec![n, 6], &pairs)?),
        ("costs", view(Dtype::F64, vec![n], &costs)?),
        ("workspace_index", view(Dtype::U32, vec![n], &index)?),
        ("kind", view(Dtype::U8, vec![n], &kind)?),
    ];
    let metadata = HashMap::from([(METADATA_KEY.to_owned(), json)]);
    safetensors::serialize(tensors, Some(metadata)).map_err(|e| format!("safetensors: {e}"))
}

/// Decodes shard bytes, checking the schema against the header and the expected shard
/// number and workspace range. Values are not range-checked here (see `verify`).
pub(crate) fn decode(
    header: &ManifestHeader,
    shard: u32,
    range: &Range<u32>,
    bytes: &[u8],
) -> Result<ShardData, String> {
    let st = SafeTensors::deserialize(bytes)
        .map_err(|e| format!("not a valid safetensors file ({e})"))?;
    let (_, md) = SafeTensors::read_metadata(bytes).map_err(|e| format!("header: {e}"))?;
    let json = md
        .metadata()
        .as_ref()
        .and_then(|m| m.get(METADATA_KEY))
        .ok_or_else(|| format!("no `{METADATA_KEY}` entry in __metadata__"))?;
    let meta: MetaIn = serde_json::from_str(json).map_err(|e| format!("workspace JSON: {e}"))?;
    if meta.format_version != FORMAT_VERSION {
        return Err(format!(
            "shard format version {}, this build reads {FORMAT_VERSION}",
            meta.format_version
        ));
    }
    if meta.shard != shard {
        return Err(format!("file holds shard {}, expected shard {shard}", meta.shard));
    }
    let got: Vec<u32> = meta.workspaces.iter().map(|w| w.index).collect();
    if !got.iter().copied().eq(range.clone()) {
        return Err(format!("holds workspaces {got:?}, expected {range:?}"));
    }
    let mut names = st.names();
    names.sort_unstable();
    if names != ["costs", "kind", "pairs", "points", "workspace_index"] {
        return Err(format!(
            "tensors {names:?}, expected costs, kind, pairs, points, workspace_index"
        ));
    }
    let w = meta.workspaces.len();
    let p = header.points_per_cloud as usize;

    let get = |name: &str, dtype: Dtype| -> Result<TensorView<'_>, String> {
        let t = st.tensor(name).map_err(|e| format!("tensor {name}: {e}"))?;
        if t.dtype() != dtype {
            return Err(format!("tensor {name} has dtype {:?}, expected {dtype:?}", t.dtype()));
        }
        Ok(t)
    };
    let points = get("points", Dtype::F32)?;
    if points.shape() != [w, p, 2] {
        return Err(format!("points has shape {:?}, expected [{w}, {p}, 2]", points.shape()));
    }
    let pairs = get("pairs", Dtype::F64)?;
    let n = pairs.shape().first().copied().unwrap_or(0);
    if pairs.shape() != [n, 6] {
        return Err(format!("pairs has shape {:?}, expected [N, 6]", pairs.shape()));
    }
    let costs = get("costs", Dtype::F64)?;
    let index = get("workspace_index", Dtype::U32)?;
    let kind = get("kind", Dtype::U8)?;
    for (name, t) in [("costs", &costs), ("workspace_index", &index), ("kind", &kind)] {
        if t.shape() != [n] {
            return Err(format!("{name} has shape {:?}, expected [{n}] like pairs", t.shape()));
        }
    }

    let flat_points: Vec<f32> = le_chunks::<4>(points.data()).map(f32::from_le_bytes).collect();
    let flat_pairs: Vec<f64> = le_chunks::<8>(pairs.data()).map(f64::from_le_bytes).collect();
    let cloud_len = p * 2;
    let workspaces = meta
        .workspaces
        .into_iter()
        .zip(flat_points.chunks_exact(cloud_len.max(1)))
        .map(|(m, cloud)| WorkspaceEntry {
            index: m.index,
            workspace: m.workspace,
            rho: m.rho,
            points: cloud.chunks_exact(2).map(|xy| [xy[0], xy[1]]).collect(),
        })
        .collect();
    Ok(ShardData {
        workspaces,
        pairs: flat_pairs.chunks_exact(6).map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]]).collect(),
        costs: le_chunks::<8>(costs.data()).map(f64::from_le_bytes).collect(),
        workspace_index: le_chunks::<4>(index.data()).map(u32::from_le_bytes).collect(),
        kind: kind.data().to_vec(),
    })
}

/// Little-endian fixed-size chunks of a byte slice (the slice length was checked by
/// safetensors against the dtype and shape).
fn le_chunks<const K: usize>(bytes: &[u8]) -> impl Iterator<Item = [u8; K]> + '_ {
    bytes.chunks_exact(K).map(|c| {
        let mut a = [0u8; K];
        a.copy_from_slice(c);
        a
    })
}
