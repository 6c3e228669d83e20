//! Model files: a model whose weights do not match its sidecar is a clear error naming the
//! file, and loading it changes nothing.

use crate::{TempDir, assert_same_tree, tree};
use hof_net::WEIGHTS_FILE;

#[test]
fn model_whose_shapes_do_not_match_its_sidecar_is_named() {
    use hof_net::{Model, ModelCard, ModelConfig, SIDECAR_FILE, WEIGHTS_FILE};
    let tmp = TempDir::new("model-shapes");
    let dir = tmp.path().join("model");
    let cfg = ModelConfig {
        width: 8,
        point_layers: vec![8, 8],
        global_layers: vec![8],
        pool_layers: Vec::new(),
        points_per_cloud: 16,
        ..ModelConfig::default()
    };
    Model::init(&cfg, 3).unwrap().save(&dir).unwrap();
    Model::load(&dir).unwrap();
    // The sidecar now claims a wider generated MLP (consistently: its parameter count
    // matches the new width), so only the weights' tensor shapes disagree.
    let sidecar = dir.join(SIDECAR_FILE);
    let mut card: ModelCard = ron::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
    card.architecture.width = 16;
    card.generated_params = card.architecture.generated_params();
    std::fs::write(
        &sidecar,
        ron::ser::to_string_pretty(&card, ron::ser::PrettyConfig::default()).unwrap(),
    )
    .unwrap();
    let before = tree(&dir);
    let err = Model::load(&dir).unwrap_err().to_string();
    let weights = dir.join(WEIGHTS_FILE).display().to_string();
    assert!(err.contains(&weights) && err.contains("shape"), "{err}");
    assert_same_tree(&before, &tree(&dir), "loading changed the model folder");
}

/// A small model and a short training run on the shared generated dataset.
fn small() -> (hof_net::ModelConfig, hof_net::TrainConfig) {
    let cfg = hof_net::ModelConfig {
        width: 16,
        point_layers: vec![16, 16],
        global_layers: vec![16],
        pool_layers: Vec::new(),
        points_per_cloud: 64,
        ..hof_net::ModelConfig::default()
    };
    let tc = hof_net::TrainConfig {
        steps: 24,
        workspaces_per_step: 2,
        pairs_per_workspace: 64,
        val_every: 8,
        val_pairs_per_workspace: 64,
        checkpoint_every: 8,
        log_every: 4,
        schedule: hof_net::LrSchedule::Constant,
        ..hof_net::TrainConfig::default()
    };
    (cfg, tc)
}

/// Trains on the fixture's adaptive training and validation datasets in a rayon pool of
/// `threads`, into `dir`, stopping after `stop_after` steps when given (as if interrupted)
/// and resuming from the folder's checkpoint when `resume`.
fn train(
    dir: &std::path::Path,
    threads: usize,
    stop_after: Option<u64>,
    resume: bool,
) -> hof_net::TrainReport {
    let f = crate::gen_fixture();
    let data = dataset_io::Dataset::open(f.reference.join("adaptive")).unwrap();
    let val = dataset_io::Dataset::open(f.reference.join("validation/adaptive")).unwrap();
    let (cfg, tc) = small();
    let opts =
        hof_net::TrainOptions { seed: 11, resume, stop_after, ..hof_net::TrainOptions::default() };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| hof_net::train(&cfg, &tc, &data, Some(&val), dir, &opts, &mut |_| {})).unwrap()
}

/// The files of a model folder that must be identical: weights, sidecar, checkpoint, and
/// the loss curve without its two timing columns (`pairs_per_s`, `elapsed_s`); the report
/// holds wall-clock times too and is left out.
fn model_files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut t = tree(dir);
    t.remove(hof_net::REPORT_FILE);
    let csv = t.get_mut(hof_net::LOSS_CSV).expect("a loss curve");
    let text = String::from_utf8(std::mem::take(csv)).unwrap();
    assert!(
        text.starts_with("step,lr,train_loss,val_loss,grad_norm,pairs_per_s,elapsed_s"),
        "{text}"
    );
    let kept: Vec<String> =
        text.lines().map(|l| l.split(',').take(5).collect::<Vec<_>>().join(",")).collect();
    *csv = kept.join("\n").into_bytes();
    t
}

#[test]
fn training_is_byte_identical_on_one_and_two_threads() {
    let tmp = TempDir::new("train-threads");
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    let r1 = train(&one, 1, None, false);
    let r2 = train(&two, 2, None, false);
    assert_eq!(r1.steps, 24);
    assert_eq!((r1.best_val, r1.best_step), (r2.best_val, r2.best_step));
    let a = model_files(&one);
    assert!(
        a.contains_key(WEIGHTS_FILE) && a.contains_key(hof_net::CHECKPOINT_FILE),
        "{:?}",
        a.keys()
    );
    assert_same_tree(&a, &model_files(&two), "training on 1 vs 2 threads");
}

#[test]
fn interrupted_training_resumes_to_the_same_bytes() {
    let tmp = TempDir::new("train-resume");
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    train(&whole, 1, None, false);
    let first = train(&cut, 1, Some(12), false);
    assert_eq!(first.stop, hof_net::StopReason::Interrupted);
    let rest = train(&cut, 1, None, true);
    assert_eq!(rest.start_step, 12, "the resumed run did not start from the checkpoint");
    assert_same_tree(&model_files(&whole), &model_files(&cut), "resumed vs uninterrupted training");
}
