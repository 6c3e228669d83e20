//! The training loop: seeded batches, learning-rate schedule, held-out validation, early
//! stopping, checkpoints every N steps (atomic, resumable to the same bytes), the loss
//! curve as CSV, and a clear stop on a non-finite loss.
//!
//! A model folder during and after training holds `model.safetensors` + `model.ron` (the
//! best weights by validation loss), `checkpoint.safetensors` (the latest full state:
//! parameters, Adam moments, counters), `loss.csv` and, at the end, `report.ron`.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};

use crate::data::{
    GroupCache, MIRROR_STRIDE, Mirrored, SampleSource, mix, permutation, stride_error, visit,
};
use crate::features::CostScale;
use crate::metrics::{Collected, EvalReport, ValWorkspace, collect, load_validation};
use crate::model::{Model, Provenance};
use crate::params::{F32View, Params, read_file, to_safetensors, write_atomic};
use crate::step::{AdamState, StepBatch, Trainable, cpu_seconds, predict_items};
use crate::{ModelConfig, NetError, TrainConfig};

/// The checkpoint format this build reads and writes.
pub const CHECKPOINT_FORMAT_VERSION: u32 = 1;
/// File name of the checkpoint in a model folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.safetensors";
/// File name of the loss curve in a model folder.
pub const LOSS_CSV: &str = "loss.csv";
/// File name of the final report in a model folder.
pub const REPORT_FILE: &str = "report.ron";
/// The `__metadata__` key holding the checkpoint's counters as RON.
const STATE_KEY: &str = "c2g-checkpoint";

/// What a training run needs beyond the two configurations.
#[derive(Clone, Debug, Default)]
pub struct TrainOptions {
    /// Seed of the initialisation, the batches and the validation subset.
    pub seed: u64,
    /// Continue from `checkpoint.safetensors` in the model folder if there is one.
    pub resume: bool,
    /// What the data is (recorded in the sidecar). Bounds and ρ are taken from the
    /// validation data when `None`.
    pub provenance: Provenance,
    /// Stop after this many steps of this invocation, after writing a checkpoint, as if
    /// interrupted (for batch jobs with a wall-time limit, and for tests).
    pub stop_after: Option<u64>,
}

/// Why training stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// All `train.steps` done.
    Finished,
    /// The validation loss stopped improving (`train.patience`).
    EarlyStopped,
    /// `train.time_limit_s` reached.
    TimeLimit,
    /// [`TrainOptions::stop_after`] steps done in this invocation.
    Interrupted,
}

/// The summary of a training run (also written to `report.ron`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Steps completed in total.
    pub steps: u64,
    /// The step this invocation started from (0, or the checkpoint's).
    pub start_step: u64,
    /// Why it stopped.
    pub stop: StopReason,
    /// Validation loss of the initial weights (the training loss, `train.loss`).
    pub first_val: Option<f64>,
    /// Best validation loss.
    pub best_val: Option<f64>,
    /// Step of the best validation loss (the saved model).
    pub best_step: u64,
    /// Training workspaces.
    pub train_workspaces: usize,
    /// Held-out validation workspaces.
    pub val_workspaces: usize,
    /// Wall-clock seconds of this invocation.
    pub seconds: f64,
    /// Mean seconds per optimiser step in this invocation (batch assembly included,
    /// validation and checkpoints excluded).
    pub seconds_per_step: f64,
    /// Training pairs per second over those steps.
    pub pairs_per_second: f64,
    /// Process CPU seconds (all threads) per step, from `/proc/self/stat` (0 where it does
    /// not exist). On a machine shared with other work this is the steadier figure; on an
    /// otherwise idle machine with T cores the wall time per step is about this over T.
    pub cpu_seconds_per_step: f64,
    /// Threads of the pool the steps ran on.
    pub threads: usize,
    /// Errors of the saved (best) model on the validation pairs.
    pub validation: Option<EvalReport>,
}

/// What the progress callback sees after every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Steps completed.
    pub step: u64,
    /// Steps planned.
    pub steps: u64,
    /// This step's training loss (`train.loss`).
    pub loss: f64,
    /// This step's learning rate.
    pub lr: f64,
    /// The latest validation loss.
    pub val: Option<f64>,
    /// The best validation loss.
    pub best_val: Option<f64>,
    /// Mean seconds per step so far in this invocation.
    pub seconds_per_step: f64,
    /// Training pairs per second so far in this invocation.
    pub pairs_per_second: f64,
}

/// The counters of a checkpoint, stored as RON in its metadata.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckpointState {
    format_version: u32,
    step: u64,
    adam_t: u64,
    seed: u64,
    model: ModelConfig,
    train: TrainConfig,
    first_val: Option<f64>,
    best_val: Option<f64>,
    best_step: u64,
    evals_since_best: u64,
    window_loss: f64,
    window_steps: u64,
}

/// The training configuration with the fields that do not change the result cleared, for
/// comparing a checkpoint's with the current one.
fn result_relevant(tc: &TrainConfig) -> TrainConfig {
    TrainConfig {
        time_limit_s: None,
        checkpoint_every: 1,
        log_every: 1,
        cache_mib: 0,
        ..tc.clone()
    }
}

fn save_checkpoint(
    path: &Path,
    st: &CheckpointState,
    params: &Params,
    adam: &AdamState,
) -> Result<(), NetError> {
    let mut tensors = Vec::new();
    for (prefix, set) in [("param/", params), ("adam_m/", &adam.m), ("adam_v/", &adam.v)] {
        for (n, shape, data) in set.views() {
            tensors.push((format!("{prefix}{n}"), F32View { shape, data }));
        }
    }
    let text = ron::to_string(st)
        .map_err(|e| NetError::BadFile { path: path.to_path_buf(), reason: e.to_string() })?;
    let bytes = to_safetensors(tensors, HashMap::from([(STATE_KEY.to_string(), text)]), path)?;
    write_atomic(path, &bytes)
}

fn load_checkpoint(
    path: &Path,
    cfg: &ModelConfig,
) -> Result<(CheckpointState, Params, AdamState), NetError> {
    let bytes = read_file(path, "training writes it every train.checkpoint_every steps")?;
    let bad = |reason: String| NetError::BadFile { path: path.to_path_buf(), reason };
    let (_, meta) =
        SafeTensors::read_metadata(&bytes).map_err(|e| bad(format!("not safetensors: {e}")))?;
    let text = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(STATE_KEY))
        .ok_or_else(|| bad(format!("no `{STATE_KEY}` metadata: not a hof-net checkpoint")))?;
    #[derive(Deserialize)]
    struct VersionOnly {
        format_version: u32,
    }
    let v: VersionOnly = ron::from_str(text).map_err(|e| bad(format!("checkpoint state: {e}")))?;
    if v.format_version != CHECKPOINT_FORMAT_VERSION {
        return Err(NetError::FormatVersion {
            path: path.to_path_buf(),
            found: v.format_version,
            expected: CHECKPOINT_FORMAT_VERSION,
        });
    }
    let st: CheckpointState =
        ron::from_str(text).map_err(|e| bad(format!("checkpoint state: {e}")))?;
    if &st.model != cfg {
        return Err(NetError::ConfigMismatch {
            path: path.to_path_buf(),
            what: "model configuration",
            detail: format!("checkpoint {:?}, now {:?}", st.model, cfg),
        });
    }
    let tensors =
        SafeTensors::deserialize(&bytes).map_err(|e| bad(format!("not safetensors: {e}")))?;
    let params = Params::from_safetensors(&tensors, "param/", cfg, path)?;
    let m = Params::from_safetensors(&tensors, "adam_m/", cfg, path)?;
    let v = Params::from_safetensors(&tensors, "adam_v/", cfg, path)?;
    Ok((st.clone(), params, AdamState { t: st.adam_t, m, v }))
}

/// The epoch-by-epoch order of the training workspaces: the groups in a seeded random
/// order, and within each its members in a seeded random order. A pure function of the
/// seed and the epoch, so a resumed run sees the same batches.
struct EpochOrder {
    seed: u64,
    groups: Vec<Vec<u32>>,
    epoch: u64,
    order: Vec<(usize, u32)>,
}

impl EpochOrder {
    fn new(seed: u64, groups: Vec<Vec<u32>>) -> EpochOrder {
        let mut e = EpochOrder { seed, groups, epoch: u64::MAX, order: Vec::new() };
        e.build(0);
        e
    }

    fn len(&self) -> usize {
        self.groups.iter().map(Vec::len).sum()
    }

    fn build(&mut self, epoch: u64) {
        self.epoch = epoch;
        self.order.clear();
        for g in permutation(self.groups.len(), mix(self.seed, 1, epoch)) {
            let members = &self.groups[g];
            for i in permutation(members.len(), mix(self.seed, 2, epoch ^ ((g as u64) << 32))) {
                self.order.push((g, members[i]));
            }
        }
    }

    /// Item `k` of the endless stream: (epoch, group, workspace index).
    fn item(&mut self, k: u64) -> (u64, usize, u32) {
        let n = self.len().max(1) as u64;
        let (e, pos) = (k / n, (k % n) as usize);
        if e != self.epoch {
            self.build(e);
        }
        let (g, w) = self.order[pos];
        (e, g, w)
    }
}

/// Scaled-cost predictions for validation workspaces with the model being trained, 16
/// workspaces per encoder call.
fn validate(t: &Trainable, val: &[ValWorkspace]) -> Result<Collected, NetError> {
    let mut preds: Vec<Vec<f32>> = Vec::with_capacity(val.len());
    for chunk in val.chunks(16) {
        let batch = StepBatch {
            clouds: chunk.iter().flat_map(|v| v.prepared.cloud.iter().copied()).collect(),
            points: t.cfg.points_per_cloud,
            items: chunk.iter().map(|v| v.prepared.item.clone()).collect(),
        };
        preds.extend(t.predict(&batch)?);
    }
    let mut it = preds.into_iter();
    collect(val, |_| Ok(it.next().unwrap_or_default()))
}

/// Appends rows to the loss curve.
struct LossCsv {
    file: std::fs::File,
    path: PathBuf,
}

const CSV_HEADER: &str = "step,lr,train_loss,val_loss,grad_norm,pairs_per_s,elapsed_s";

impl LossCsv {
    /// Opens the curve; on resume keeps the rows up to `keep_until`, otherwise starts anew.
    fn open(path: &Path, keep_until: Option<u64>) -> Result<LossCsv, NetError> {
        let mut text = format!("{CSV_HEADER}\n");
        if let Some(step) = keep_until
            && let Ok(old) = std::fs::read_to_string(path)
        {
            for line in old.lines().skip(1) {
                let s: Option<u64> = line.split(',').next().and_then(|v| v.parse().ok());
                if s.is_some_and(|s| s <= step) {
                    text.push_str(line);
                    text.push('\n');
                }
            }
        }
        write_atomic(path, text.as_bytes())?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| NetError::io("open", path, e))?;
        Ok(LossCsv { file, path: path.to_path_buf() })
    }

    fn row(&mut self, cells: &[String]) -> Result<(), NetError> {
        writeln!(self.file, "{}", cells.join(",")).map_err(|e| NetError::io("write", &self.path, e))
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:.6e}"))
}

/// Trains a model on `train` and writes it to `dir`.
///
/// Validation uses `val` when given (held-out workspaces of a separate split), otherwise a
/// seeded `train.val_fraction` of the training workspaces, which are then never trained on.
/// `progress` is called after every step.
pub fn train(
    model_cfg: &ModelConfig,
    tc: &TrainConfig,
    train: &dyn SampleSource,
    val: Option<&dyn SampleSource>,
    dir: &Path,
    opts: &TrainOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<TrainReport, NetError> {
    model_cfg.validate()?;
    tc.validate()?;
    let started = Instant::now();
    let seed = opts.seed;
    std::fs::create_dir_all(dir).map_err(|e| NetError::io("create folder", dir, e))?;

    // Which workspaces train and which validate.
    let mut groups = train.groups();
    let all: Vec<u32> = groups.iter().flatten().copied().collect();
    if let Some(&w) = all.iter().find(|&&w| tc.mirrors && w >= MIRROR_STRIDE) {
        return Err(stride_error(&train.name(), w));
    }
    let (val_set, held): (Vec<ValWorkspace>, Vec<u32>) = match val {
        Some(v) => (
            load_validation(v, None, tc.val_pairs_per_workspace, seed, model_cfg, false)?,
            Vec::new(),
        ),
        None => {
            if all.len() < 2 {
                return Err(NetError::NoData {
                    what: "validation workspaces",
                    reason: format!(
                        "{} has {} workspace(s) and no validation split: need at least 2 to hold one out",
                        train.name(),
                        all.len()
                    ),
                });
            }
            let k = ((all.len() as f64 * tc.val_fraction).round() as usize).clamp(1, all.len() - 1);
            let mut held: Vec<u32> = permutation(all.len(), mix(seed, 4, 0))
                .into_iter()
                .take(k)
                .map(|i| all[i])
                .collect();
            held.sort_unstable();
            (
                load_validation(
                    train,
                    Some(&held),
                    tc.val_pairs_per_workspace,
                    seed,
                    model_cfg,
                    false,
                )?,
                held,
            )
        }
    };
    // The reflections, where asked for, train beside their workspaces; a held-out
    // workspace's reflections are held out with it.
    let mirrored = Mirrored::new(train);
    let source: &dyn SampleSource = if tc.mirrors {
        groups = mirrored.groups();
        &mirrored
    } else {
        train
    };
    let drawn = |w: u32| if tc.mirrors { w % MIRROR_STRIDE } else { w };
    for g in &mut groups {
        g.retain(|&w| !held.contains(&drawn(w)));
    }
    let train_workspaces: usize = groups.iter().map(Vec::len).sum();
    if train_workspaces == 0 {
        return Err(NetError::NoData {
            what: "training workspaces",
            reason: format!("{} has none", train.name()),
        });
    }
    if val_set.is_empty() {
        return Err(NetError::NoData {
            what: "validation workspaces",
            reason: "the validation data is empty".into(),
        });
    }
    let mut prov = opts.provenance.clone();
    if prov.bounds.is_none() {
        prov.bounds = val_set.first().map(|v| v.bounds);
    }
    if prov.rho.is_none() {
        prov.rho = val_set.first().map(|v| v.rho);
    }

    // Fresh or resumed state.
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let resumed = if opts.resume && ckpt_path.exists() {
        Some(load_checkpoint(&ckpt_path, model_cfg)?)
    } else {
        None
    };
    if opts.resume && resumed.is_none() {
        // A fresh start (the pipeline always asks to resume) is normal, not a warning.
        tracing::info!("no checkpoint {} yet: starting from step 0", ckpt_path.display());
    }
    let (mut st, params, adam) = match resumed {
        Some((st, params, adam)) => {
            if result_relevant(&st.train) != result_relevant(tc) || st.seed != seed {
                return Err(NetError::ConfigMismatch {
                    path: ckpt_path,
                    what: "training configuration or seed",
                    detail: format!(
                        "checkpoint seed {} {:?}, now seed {seed} {:?}",
                        st.seed, st.train, tc
                    ),
                });
            }
            (st, params, adam)
        }
        None => {
            let params = Params::init(model_cfg, seed);
            let adam = AdamState::zeros(&params);
            let st = CheckpointState {
                format_version: CHECKPOINT_FORMAT_VERSION,
                step: 0,
                adam_t: 0,
                seed,
                model: model_cfg.clone(),
                train: tc.clone(),
                first_val: None,
                best_val: None,
                best_step: 0,
                evals_since_best: 0,
                window_loss: 0.0,
                window_steps: 0,
            };
            (st, params, adam)
        }
    };
    st.train = tc.clone();
    let start_step = st.step;
    let mut t = Trainable::new(model_cfg, params, adam)?;
    let mut csv = LossCsv::open(&dir.join(LOSS_CSV), (start_step > 0).then_some(start_step))?;
    let mut cache = GroupCache::new(
        source,
        model_cfg,
        CostScale::WorkspaceDiagonal,
        tc.cache_mib.saturating_mul(1 << 20),
    );
    let mut order = EpochOrder::new(seed, groups);

    let save_best = |t: &Trainable, step: u64, v: f64| -> Result<(), NetError> {
        Model::trained(model_cfg, t.params.clone(), &prov, step, Some(v))?.save(dir)
    };
    if st.first_val.is_none() {
        let v = validate(&t, &val_set)?.loss(tc.loss);
        st.first_val = Some(v);
        st.best_val = Some(v);
        save_best(&t, 0, v)?;
        csv.row(&[
            "0".into(),
            String::new(),
            String::new(),
            opt(Some(v)),
            String::new(),
            String::new(),
            "0".into(),
        ])?;
    }

    let b = tc.workspaces_per_step as u64;
    let (mut step_seconds, mut step_pairs, mut steps_here, mut step_cpu) =
        (0.0f64, 0usize, 0u64, 0.0f64);
    let mut last_val = None;
    let mut stop = StopReason::Finished;
    while st.step < tc.steps {
        let s = st.step;
        let t0 = Instant::now();
        let c0 = cpu_seconds();
        let mut batch =
            StepBatch { clouds: Vec::new(), points: model_cfg.points_per_cloud, items: Vec::new() };
        for k in s * b..(s + 1) * b {
            let (e, g, w) = order.item(k);
            let group = cache.get(g)?;
            let Some(p) = group.iter().find(|p| p.index == w) else {
                return Err(NetError::NoData {
                    what: "training workspaces",
                    reason: format!(
                        "{} lists workspace {w} in group {g} but does not hold it",
                        train.name()
                    ),
                });
            };
            batch.clouds.extend_from_slice(&p.cloud);
            batch.items.push(visit(
                p,
                tc.pairs_per_workspace,
                mix(seed, 3 + e, u64::from(w)),
                tc.loss,
            ));
        }
        let lr = tc.lr_at(s, model_cfg.head);
        let stats = t.step(&batch, tc, lr)?;
        if !stats.loss.is_finite() {
            let last = if ckpt_path.exists() {
                load_checkpoint(&ckpt_path, model_cfg).map_or(0, |c| c.0.step)
            } else {
                0
            };
            return Err(NetError::NonFiniteLoss {
                step: s + 1,
                loss: stats.loss,
                last_checkpoint: last,
            });
        }
        step_seconds += t0.elapsed().as_secs_f64();
        step_cpu += cpu_seconds() - c0;
        step_pairs += stats.pairs;
        steps_here += 1;
        st.step += 1;
        st.adam_t = t.adam.t;
        st.window_loss += stats.loss;
        st.window_steps += 1;
        let done = st.step == tc.steps;
        let time_up = tc.time_limit_s.is_some_and(|l| started.elapsed().as_secs_f64() >= l);
        let interrupted = opts.stop_after.is_some_and(|n| steps_here >= n);

        let mut val_now = None;
        if st.step % tc.val_every == 0 || done || time_up {
            let v = validate(&t, &val_set)?.loss(tc.loss);
            val_now = Some(v);
            last_val = Some(v);
            let improved = st.best_val.is_none_or(|best| v < best * (1.0 - tc.min_improvement));
            if improved {
                st.best_val = Some(v);
                st.best_step = st.step;
                st.evals_since_best = 0;
                save_best(&t, st.step, v)?;
            } else {
                st.evals_since_best += 1;
            }
        }
        let early = tc.patience > 0 && st.evals_since_best >= tc.patience;
        let pps = step_pairs as f64 / step_seconds.max(1e-12);
        if st.step % tc.log_every == 0 || val_now.is_some() || done || time_up || early {
            let mean = st.window_loss / st.window_steps.max(1) as f64;
            csv.row(&[
                st.step.to_string(),
                format!("{lr:.6e}"),
                format!("{mean:.6e}"),
                opt(val_now),
                format!("{:.4e}", stats.grad_norm),
                format!("{pps:.0}"),
                format!("{:.2}", started.elapsed().as_secs_f64()),
            ])?;
            st.window_loss = 0.0;
            st.window_steps = 0;
        }
        if st.step % tc.checkpoint_every == 0 || done || time_up || early || interrupted {
            save_checkpoint(&ckpt_path, &st, &t.params, &t.adam)?;
        }
        progress(&Progress {
            step: st.step,
            steps: tc.steps,
            loss: stats.loss,
            lr,
            val: last_val,
            best_val: st.best_val,
            seconds_per_step: step_seconds / steps_here as f64,
            pairs_per_second: pps,
        });
        if early {
            stop = StopReason::EarlyStopped;
            break;
        }
        if time_up {
            stop = StopReason::TimeLimit;
            break;
        }
        if interrupted && !done {
            stop = StopReason::Interrupted;
            break;
        }
    }

    // The saved model is the best one; report its errors on the validation pairs.
    let best = Model::load(dir)?;
    let lay = model_cfg.layout();
    let validation = collect(&val_set, |v| {
        let pts: Vec<[f32; 2]> = v.prepared.cloud.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
        let theta = best.theta_for_cloud(&pts, "validation")?;
        Ok(predict_items(model_cfg.head, lay, &theta, std::slice::from_ref(&v.prepared.item))
            .pop()
            .unwrap_or_default())
    })?
    .report();
    let report = TrainReport {
        steps: st.step,
        start_step,
        stop,
        first_val: st.first_val,
        best_val: st.best_val,
        best_step: st.best_step,
        train_workspaces,
        val_workspaces: val_set.len(),
        seconds: started.elapsed().as_secs_f64(),
        seconds_per_step: step_seconds / steps_here.max(1) as f64,
        pairs_per_second: step_pairs as f64 / step_seconds.max(1e-12),
        cpu_seconds_per_step: step_cpu / steps_here.max(1) as f64,
        threads: rayon::current_num_threads(),
        validation: Some(validation),
    };
    let text = ron::ser::to_string_pretty(&report, ron::ser::PrettyConfig::default())
        .map_err(|e| NetError::BadFile { path: dir.join(REPORT_FILE), reason: e.to_string() })?;
    write_atomic(&dir.join(REPORT_FILE), format!("{text}\n").as_bytes())?;
    Ok(report)
}
