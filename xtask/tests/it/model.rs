//! Model files: a model whose weights do not match its sidecar is a clear error naming the
//! file, and loading it changes nothing.

use crate::{TempDir, assert_same_tree, tree};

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
