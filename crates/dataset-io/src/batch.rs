//! Seeded random training batches that stream a dataset a few shards at a time.
//!
//! A batch holds pairs from a handful of workspaces, grouped by workspace, because the
//! network encodes each workspace's point cloud once and evaluates all of its pairs with
//! the c2g function it generated. Over one epoch every pair is returned exactly once.

use crate::error::{DatasetError, Result};
use crate::reader::Dataset;
use crate::shard::WorkspaceEntry;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How batches are drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatchConfig {
    /// Distinct workspaces per batch (fewer at the end of an epoch). Default 8.
    pub workspaces_per_batch: usize,
    /// Pairs taken from each workspace of a batch (fewer once a workspace runs out).
    /// Default 128.
    pub pairs_per_workspace: usize,
    /// Shards kept in memory at once; more mixes workspaces of more shards into each
    /// batch at the cost of memory. Default 4.
    pub shards_in_memory: usize,
    /// Seed of the shuffle; each epoch derives its own stream from it. Default 0.
    pub seed: u64,
}

impl Default for BatchConfig {
    fn default() -> Self {
        Self { workspaces_per_batch: 8, pairs_per_workspace: 128, shards_in_memory: 4, seed: 0 }
    }
}

impl BatchConfig {
    /// Checks that every size is at least 1.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("workspaces_per_batch", self.workspaces_per_batch),
            ("pairs_per_workspace", self.pairs_per_workspace),
            ("shards_in_memory", self.shards_in_memory),
        ] {
            if v == 0 {
                return Err(DatasetError::InvalidConfig {
                    field,
                    value: "0".into(),
                    reason: "must be at least 1",
                });
            }
        }
        Ok(())
    }
}

/// One training batch: pairs grouped by workspace. Rows `offsets[j]..offsets[j + 1]` of
/// `pairs`, `costs` and `kind` belong to `workspaces[j]`.
#[derive(Clone, Debug)]
pub struct Batch {
    /// The batch's workspaces (shared with the other batches of the same shard).
    pub workspaces: Vec<Arc<WorkspaceEntry>>,
    /// Row offsets, `workspaces.len() + 1` of them, starting at 0.
    pub offsets: Vec<usize>,
    /// Start and goal poses.
    pub pairs: Vec<[f64; 6]>,
    /// Costs.
    pub costs: Vec<f64>,
    /// Sample kinds.
    pub kind: Vec<u8>,
}

impl Batch {
    /// Number of pairs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether the batch holds no pairs.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

/// A workspace of a loaded shard with its rows in shuffled order.
struct Live {
    workspace: Arc<WorkspaceEntry>,
    rows: Vec<([f64; 6], f64, u8)>,
    next: usize,
    shard: usize,
}

/// The iterator of one epoch's batches; see [`Dataset::batches`].
pub struct Batches<'a> {
    dataset: &'a Dataset,
    cfg: BatchConfig,
    rng: ChaCha8Rng,
    order: Vec<usize>,
    next_shard: usize,
    live: Vec<Live>,
    failed: bool,
}

impl Dataset {
    /// The batches of epoch `epoch`: shards are visited in a seeded random order,
    /// `cfg.shards_in_memory` at a time; each batch takes `cfg.workspaces_per_batch` random
    /// workspaces among those loaded and up to `cfg.pairs_per_workspace` not yet used pairs
    /// of each. The same `(cfg, epoch)` gives the same batches.
    pub fn batches(&self, cfg: &BatchConfig, epoch: u64) -> Result<Batches<'_>> {
        cfg.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(mix(cfg.seed, epoch));
        let mut order: Vec<usize> = (0..self.num_shards()).collect();
        order.shuffle(&mut rng);
        Ok(Batches {
            dataset: self,
            cfg: cfg.clone(),
            rng,
            order,
            next_shard: 0,
            live: Vec::new(),
            failed: false,
        })
    }
}

/// SplitMix64 finaliser of `seed` and `stream`: independent streams from one seed.
fn mix(seed: u64, stream: u64) -> u64 {
    let mut z =
        seed ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(0x6a09_e667_f3bc_c908);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Batches<'_> {
    fn load_next_shard(&mut self) -> Result<()> {
        let Some(&k) = self.order.get(self.next_shard) else { return Ok(()) };
        self.next_shard += 1;
        let data = self.dataset.read_shard(k)?;
        let mut groups: Vec<Live> = data
            .workspaces
            .into_iter()
            .map(|w| Live { workspace: Arc::new(w), rows: Vec::new(), next: 0, shard: k })
            .collect();
        let first = groups.first().map_or(0, |g| g.workspace.index);
        for (((p, c), wi), kd) in
            data.pairs.iter().zip(&data.costs).zip(&data.workspace_index).zip(&data.kind)
        {
            // Workspaces of a shard are consecutive, so the offset is the group.
            if let Some(g) = wi.checked_sub(first).and_then(|o| groups.get_mut(o as usize)) {
                g.rows.push((*p, *c, *kd));
            }
        }
        for g in &mut groups {
            g.rows.shuffle(&mut self.rng);
        }
        self.live.extend(groups.into_iter().filter(|g| !g.rows.is_empty()));
        Ok(())
    }

    /// Number of distinct shards with a workspace still live.
    fn live_shards(&self) -> usize {
        let mut shards: Vec<usize> = self.live.iter().map(|l| l.shard).collect();
        shards.sort_unstable();
        shards.dedup();
        shards.len()
    }

    fn next_batch(&mut self) -> Result<Option<Batch>> {
        while self.next_shard < self.order.len()
            && (self.live.len() < self.cfg.workspaces_per_batch
                || self.live_shards() < self.cfg.shards_in_memory)
        {
            self.load_next_shard()?;
        }
        if self.live.is_empty() {
            return Ok(None);
        }
        let take = self.cfg.workspaces_per_batch.min(self.live.len());
        // A partial Fisher-Yates shuffle brings `take` random live workspaces to the front.
        for i in 0..take {
            let j = self.rng.random_range(i..self.live.len());
            self.live.swap(i, j);
        }
        let mut batch = Batch {
            workspaces: Vec::with_capacity(take),
            offsets: vec![0],
            pairs: Vec::new(),
            costs: Vec::new(),
            kind: Vec::new(),
        };
        for l in self.live.iter_mut().take(take) {
            let end = (l.next + self.cfg.pairs_per_workspace).min(l.rows.len());
            for (p, c, k) in l.rows.get(l.next..end).unwrap_or_default() {
                batch.pairs.push(*p);
                batch.costs.push(*c);
                batch.kind.push(*k);
            }
            l.next = end;
            batch.workspaces.push(Arc::clone(&l.workspace));
            batch.offsets.push(batch.pairs.len());
        }
        self.live.retain(|l| l.next < l.rows.len());
        Ok(Some(batch))
    }
}

impl Iterator for Batches<'_> {
    type Item = Result<Batch>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        match self.next_batch() {
            Ok(b) => b.map(Ok),
            Err(e) => {
                self.failed = true;
                Some(Err(e))
            }
        }
    }
}
