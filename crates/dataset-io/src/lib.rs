#![doc = include_str!("../README.md")]

mod batch;
mod error;
mod fsutil;
mod manifest;
mod merge;
mod reader;
mod shard;
mod verify;
mod writer;

pub use batch::{Batch, BatchConfig, Batches};
pub use error::{DatasetError, Result};
pub use fsutil::sha256_hex;
pub use manifest::{
    DatasetKind, FORMAT_VERSION, MANIFEST_FILE, Manifest, ManifestHeader, ShardEntry, Slice, Split,
};
pub use merge::merge_manifests;
pub use reader::{Dataset, WorkspaceData};
pub use shard::{METADATA_KEY, ShardData, WorkspaceEntry};
pub use verify::{NoCheck, TripletCheck, VerifyReport, verify, verify_with_progress};
pub use writer::DatasetWriter;
