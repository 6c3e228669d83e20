//! The higher-order cost-to-go network: a PointNet encoder of the obstacle point cloud and a
//! linear head that writes every weight of a small c2g MLP for one workspace; its training
//! loop with a fused Adam, model files, and a fast per-workspace inference object. The crate
//! documentation is its README below.
#![doc = include_str!("../README.md")]

mod adam;
mod check;
mod config;
mod data;
mod encoder;
mod error;
mod features;
mod function;
mod gemm;
mod head;
mod metrics;
mod mlp;
mod model;
mod params;
mod pointnet;
mod step;
mod train;

pub use check::{GradientCheck, check_gradients};
pub use config::{HeadKind, Inputs, Loss, LrSchedule, ModelConfig, TrainConfig};
pub use data::{
    FirstWorkspaces, MIRROR_STRIDE, MemorySource, Mirrored, SampleSource, WorkspaceSamples,
};
pub use encoder::{HofHead, PointNetEncoder};
pub use error::NetError;
pub use features::{
    BLOCKED_ENCODING, CostScale, DETOUR_CAP, FEATURE_ENCODING, FeatureEncoding, GEODESIC_ENCODING,
    GEODESIC_FEATURES, PAIR_FEATURES, POSE_FEATURES, encoding_name,
};
pub use function::C2gFunction;
pub use metrics::{
    DETOUR_EDGES, DETOUR_RATIO, DetourBin, DetourCapture, ErrorStats, EvalReport, FreeSpaceReport,
    HARD_RATIO, NEAR_RHO, Truth, evaluate, evaluate_free_space,
};
pub use model::{MODEL_FORMAT_VERSION, Model, ModelCard, Provenance, SIDECAR_FILE, WEIGHTS_FILE};
pub use train::{
    CHECKPOINT_FILE, CHECKPOINT_FORMAT_VERSION, LOSS_CSV, Progress, REPORT_FILE, StopReason,
    TrainOptions, TrainReport, train,
};
