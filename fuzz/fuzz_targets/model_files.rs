//! Fuzzes the model reader (`hof_net::Model::load`) on mutated weights and sidecars.
//!
//! A small valid model is saved once; each input is an edit script applied to its
//! `model.safetensors` (with the sidecar's checksum brought up to date, so that the decoder
//! and the shape checks see the mutation) or to its `model.ron`. Asserted: no panic; an
//! error names the file at fault; a model that loads also builds a cost-to-go function for a
//! workspace and evaluates it without panicking.
#![no_main]

use c2g_fuzz::{Bytes, edit};
use hof_net::{Model, ModelCard, ModelConfig, SIDECAR_FILE, WEIGHTS_FILE};
use libfuzzer_sys::fuzz_target;
use rs_curves::Pose;
use std::path::PathBuf;
use std::sync::OnceLock;

struct Template {
    weights: Vec<u8>,
    sidecar: String,
    card: ModelCard,
    problem: world::Problem,
    work: PathBuf,
}

fn template() -> &'static Template {
    static T: OnceLock<Template> = OnceLock::new();
    T.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("c2g-fuzz-model-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let cfg = ModelConfig {
            width: 8,
            point_layers: vec![8, 8],
            global_layers: vec![8],
            pool_layers: Vec::new(),
            points_per_cloud: 16,
            ..ModelConfig::default()
        };
        let model = Model::init(&cfg, 5).expect("a small model initialises");
        let dir = root.join("template");
        model.save(&dir).expect("the template saves");
        let weights = std::fs::read(dir.join(WEIGHTS_FILE)).expect("weights");
        let sidecar = std::fs::read_to_string(dir.join(SIDECAR_FILE)).expect("sidecar");
        let card = Model::load(&dir).expect("the template loads").card().clone();
        let problem =
            world::Problem::from_json_str(world::BOXES5_JSON)
                .expect("the boxes5 seed parses");
        Template { weights, sidecar, card, problem, work: root.join("work") }
    })
}

fuzz_target!(|input: &[u8]| {
    let t = template();
    let mut ops = Bytes::new(input);
    let (weights, sidecar) = if ops.u8() % 2 == 0 {
        let w = edit(&t.weights, &mut ops);
        let mut card = t.card.clone();
        card.weights_sha256 = dataset_io::sha256_hex(&w);
        let text = ron::ser::to_string_pretty(&card, ron::ser::PrettyConfig::default())
            .expect("card serialises");
        (w, text)
    } else {
        let s = edit(t.sidecar.as_bytes(), &mut ops);
        let Ok(s) = String::from_utf8(s) else { return };
        (t.weights.clone(), s)
    };
    let _ = std::fs::remove_dir_all(&t.work);
    std::fs::create_dir_all(&t.work).expect("work folder");
    std::fs::write(t.work.join(WEIGHTS_FILE), &weights).expect("write weights");
    std::fs::write(t.work.join(SIDECAR_FILE), &sidecar).expect("write sidecar");
    match Model::load(&t.work) {
        Ok(model) => {
            let p = &t.problem;
            if let Ok(mut f) = model.function(&p.workspace, p.rho) {
                f.set_goal(&p.goal);
                let configs = [p.start, Pose::new(5.0, 5.0, 1.0)];
                let mut out = [0.0; 2];
                f.costs(&configs, &mut out);
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains(&t.work.display().to_string()),
                "error does not name the file: {msg}"
            );
        }
    }
});
