//! Integration tests of hof-net: gradients, determinism, training, model files, inference.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hof_net::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};

/// Obstacle-free workspaces with random pairs costed by the exact Reeds-Shepp length.
fn free_samples(count: usize, pairs: usize, seed: u64) -> Vec<WorkspaceSamples> {
    let rs = ReedsShepp::new(1.0).unwrap();
    let bounds = world::Bounds { xmin: 0.0, xmax: 6.0, ymin: 0.0, ymax: 6.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|w| {
            let mut ps = Vec::new();
            let mut cs = Vec::new();
            for _ in 0..pairs {
                let p: [f64; 6] = [
                    rng.random::<f64>() * 6.0,
                    rng.random::<f64>() * 6.0,
                    rng.random::<f64>() * 6.0 - 3.0,
                    rng.random::<f64>() * 6.0,
                    rng.random::<f64>() * 6.0,
                    rng.random::<f64>() * 6.0 - 3.0,
                ];
                cs.push(
                    rs.distance(&Pose::new(p[0], p[1], p[2]), &Pose::new(p[3], p[4], p[5]))
                        .unwrap(),
                );
                ps.push(p);
            }
            let points =
                (0..16).map(|i| [(i as f32 * 0.37) % 1.0, ((w + i) as f32 * 0.61) % 1.0]).collect();
            WorkspaceSamples {
                index: w as u32,
                bounds,
                rho: 1.0,
                obstacle_free: true,
                points,
                pairs: ps,
                costs: cs,
                workspace: None,
            }
        })
        .collect()
}

fn tiny_model(head: HeadKind) -> ModelConfig {
    ModelConfig {
        width: 6,
        point_layers: vec![8, 8],
        global_layers: vec![8],
        pool_layers: vec![5],
        points_per_cloud: 7,
        head,
        ..ModelConfig::default()
    }
}

#[test]
fn gradients_match_finite_differences_and_autograd() {
    let losses = [Loss::Mse, Loss::Relative { floor: 0.5 }, Loss::Expectile { over: 3.0 }];
    for (head, loss) in
        [HeadKind::Plain, HeadKind::LowerBound].into_iter().flat_map(|h| losses.map(|l| (h, l)))
    {
        let samples = free_samples(3, 11, 1);
        let c = check_gradients(&tiny_model(head), 3, &samples, 40, loss).unwrap();
        println!("{head:?} {loss:?}: {c:?}");
        assert!(c.max_autograd_error < 1e-4, "{head:?} {loss:?}: {c:?}");
        assert!(c.max_fd_error < 2e-2, "{head:?} {loss:?}: {c:?}");
    }
}

fn tiny_train(steps: u64) -> TrainConfig {
    TrainConfig {
        steps,
        workspaces_per_step: 2,
        pairs_per_workspace: 64,
        lr: 3e-3,
        schedule: LrSchedule::Constant,
        val_every: 2,
        val_pairs_per_workspace: 64,
        checkpoint_every: 2,
        log_every: 1,
        patience: 0,
        ..TrainConfig::default()
    }
}

struct TempDir(std::path::PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("hof-net-it-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn sources(count: usize, pairs: usize) -> (MemorySource, MemorySource) {
    let mut ws = free_samples(count + 1, pairs, 9);
    let val = MemorySource { name: "val".into(), groups: vec![vec![ws.pop().unwrap()]] };
    let groups = ws.chunks(2).map(<[WorkspaceSamples]>::to_vec).collect();
    (MemorySource { name: "train".into(), groups }, val)
}

fn run(
    model: &ModelConfig,
    tc: &TrainConfig,
    dir: &std::path::Path,
    opts: &TrainOptions,
) -> Result<TrainReport, NetError> {
    let (train_src, val) = sources(4, 200);
    train(model, tc, &train_src, Some(&val), dir, opts, &mut |_| {})
}

fn bytes(dir: &std::path::Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap()
}

#[test]
fn training_is_deterministic_across_runs_and_thread_counts() {
    let (a, b) = (TempDir::new("det-a"), TempDir::new("det-b"));
    let opts = TrainOptions { seed: 5, ..TrainOptions::default() };
    let model = tiny_model(HeadKind::Plain);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    one.install(|| run(&model, &tiny_train(4), &a.0, &opts)).unwrap();
    three.install(|| run(&model, &tiny_train(4), &b.0, &opts)).unwrap();
    for f in [WEIGHTS_FILE, SIDECAR_FILE, CHECKPOINT_FILE] {
        assert!(bytes(&a.0, f) == bytes(&b.0, f), "{f} differs between 1 and 3 threads");
    }
    let c = TempDir::new("det-c");
    run(&model, &tiny_train(4), &c.0, &TrainOptions { seed: 6, ..opts }).unwrap();
    assert!(
        bytes(&a.0, WEIGHTS_FILE) != bytes(&c.0, WEIGHTS_FILE),
        "another seed gives the same weights"
    );
}

#[test]
fn reflections_train_four_workspaces_for_one_and_leave_out_the_held_out_ones() {
    let model = tiny_model(HeadKind::Plain);
    let opts = TrainOptions { seed: 5, ..TrainOptions::default() };
    let tc = TrainConfig { mirrors: true, val_fraction: 0.25, ..tiny_train(4) };
    let (train_src, val) = sources(4, 200);
    // With a validation split: every training workspace four times over.
    let a = TempDir::new("mirror-a");
    let r = train(&model, &tc, &train_src, Some(&val), &a.0, &opts, &mut |_| {}).unwrap();
    assert_eq!((r.train_workspaces, r.val_workspaces), (16, 1), "{r:?}");
    // Without one: one of the four held out, and its reflections with it.
    let b = TempDir::new("mirror-b");
    let r = train(&model, &tc, &train_src, None, &b.0, &opts, &mut |_| {}).unwrap();
    assert_eq!((r.train_workspaces, r.val_workspaces), (12, 1), "{r:?}");
    // Deterministic, and not the run without reflections.
    let c = TempDir::new("mirror-c");
    train(&model, &tc, &train_src, Some(&val), &c.0, &opts, &mut |_| {}).unwrap();
    assert!(bytes(&a.0, WEIGHTS_FILE) == bytes(&c.0, WEIGHTS_FILE));
    let d = TempDir::new("mirror-d");
    let plain = TrainConfig { mirrors: false, ..tc.clone() };
    train(&model, &plain, &train_src, Some(&val), &d.0, &opts, &mut |_| {}).unwrap();
    assert!(bytes(&a.0, WEIGHTS_FILE) != bytes(&d.0, WEIGHTS_FILE));
    // An index the reflections' stride cannot hold is refused before training starts.
    let mut far = train_src.clone();
    far.groups[0][0].index = MIRROR_STRIDE;
    let e = TempDir::new("mirror-e");
    let err = train(&model, &tc, &far, Some(&val), &e.0, &opts, &mut |_| {}).unwrap_err();
    assert!(err_text(&err).contains("not below"), "{}", err_text(&err));
}

#[test]
fn resume_after_an_interruption_continues_to_the_same_bytes() {
    let model = tiny_model(HeadKind::LowerBound);
    let tc = tiny_train(6);
    let (whole, parts) = (TempDir::new("whole"), TempDir::new("parts"));
    let opts = TrainOptions { seed: 2, ..TrainOptions::default() };
    let r = run(&model, &tc, &whole.0, &opts).unwrap();
    assert_eq!((r.steps, r.stop), (6, StopReason::Finished));
    let first =
        run(&model, &tc, &parts.0, &TrainOptions { stop_after: Some(3), ..opts.clone() }).unwrap();
    assert_eq!((first.steps, first.stop), (3, StopReason::Interrupted));
    let rest = run(&model, &tc, &parts.0, &TrainOptions { resume: true, ..opts.clone() }).unwrap();
    assert_eq!((rest.start_step, rest.steps), (3, 6));
    for f in [WEIGHTS_FILE, SIDECAR_FILE, CHECKPOINT_FILE] {
        assert!(bytes(&whole.0, f) == bytes(&parts.0, f), "{f} differs after resuming");
    }
    let curve = std::fs::read_to_string(parts.0.join(LOSS_CSV)).unwrap();
    let steps: Vec<&str> = curve.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(steps, ["0", "1", "2", "3", "4", "5", "6"], "{curve}");
    // A changed configuration refuses to resume.
    let other = TrainConfig { lr: 1e-2, ..tc };
    let err = run(&model, &other, &parts.0, &TrainOptions { resume: true, ..opts }).unwrap_err();
    assert!(matches!(err, NetError::ConfigMismatch { .. }), "{err}");
}

#[test]
fn a_small_network_learns_free_space_reeds_shepp_distances() {
    for (head, factor, median) in [(HeadKind::Plain, 5.0, 0.35), (HeadKind::LowerBound, 5.0, 0.02)]
    {
        let dir = TempDir::new("learn");
        let model = ModelConfig { width: 32, ..tiny_model(head) };
        let tc =
            TrainConfig { steps: 150, pairs_per_workspace: 200, val_every: 50, ..tiny_train(150) };
        let r =
            run(&model, &tc, &dir.0, &TrainOptions { seed: 1, ..TrainOptions::default() }).unwrap();
        let (first, best) = (r.first_val.unwrap(), r.best_val.unwrap());
        let v = r.validation.unwrap();
        println!(
            "{head:?}: validation loss {first:.3e} -> {best:.3e} ({:.1}x), {v:?}",
            first / best
        );
        assert!(best < first / factor, "{head:?}: validation loss {first} -> {best}");
        // The lower-bound head starts 13 % above the exact bound and must not saturate.
        assert!(v.all.median_rel < median, "{head:?}: {v:?}");
    }
}

#[test]
fn nan_in_a_batch_is_an_error_naming_the_pair() {
    let dir = TempDir::new("nan-input");
    let (mut train_src, val) = sources(4, 50);
    train_src.groups[1][0].pairs[7][4] = f64::NAN;
    let err = train(
        &tiny_model(HeadKind::Plain),
        &tiny_train(4),
        &train_src,
        Some(&val),
        &dir.0,
        &TrainOptions::default(),
        &mut |_| {},
    )
    .unwrap_err();
    match err {
        NetError::NonFiniteInput { pair, field, .. } => assert_eq!((pair, field), (7, "y1")),
        e => panic!("unexpected error {e}"),
    }
}

#[test]
fn a_diverging_loss_stops_with_the_step_and_keeps_the_checkpoint() {
    let dir = TempDir::new("nan-loss");
    let tc = TrainConfig { lr: 1e12, checkpoint_every: 1, val_every: 100, ..tiny_train(20) };
    let err = run(&tiny_model(HeadKind::Plain), &tc, &dir.0, &TrainOptions::default()).unwrap_err();
    let NetError::NonFiniteLoss { step, last_checkpoint, .. } = err else {
        panic!("unexpected error {err}")
    };
    assert!(step >= 2 && last_checkpoint == step - 1, "step {step}, checkpoint {last_checkpoint}");
    assert!(dir.0.join(CHECKPOINT_FILE).exists() && dir.0.join(WEIGHTS_FILE).exists());
    assert!(
        err_text(&NetError::NonFiniteLoss { step, loss: f64::NAN, last_checkpoint })
            .contains(&format!("step {step}"))
    );
}

fn err_text(e: &NetError) -> String {
    e.to_string()
}

fn open10() -> world::Workspace {
    world::Workspace::open("open10", world::Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 })
}

#[test]
fn saved_models_load_to_the_same_function() {
    let dir = TempDir::new("roundtrip");
    let cfg = ModelConfig { width: 24, ..tiny_model(HeadKind::Plain) };
    let m = Model::init(&cfg, 11).unwrap();
    m.save(&dir.0).unwrap();
    let back = Model::load(&dir.0).unwrap();
    assert_eq!(back.config(), &cfg);
    let configs: Vec<Pose> =
        (0..300).map(|i| Pose::new(0.03 * i as f64, 5.0, 0.01 * i as f64)).collect();
    let (mut a, mut b) = (vec![0.0; 300], vec![0.0; 300]);
    for (model, out) in [(&m, &mut a), (&back, &mut b)] {
        let mut f = model.function(&open10(), 1.0).unwrap();
        f.set_goal(&Pose::new(8.0, 2.0, -1.0));
        f.costs(&configs, out);
    }
    assert_eq!(a, b);
    assert!(a.iter().all(|c| c.is_finite()));
    // The shorter slice wins; non-finite configurations cost infinity.
    let mut f = back.function(&open10(), 1.0).unwrap();
    let mut out = [0.0; 2];
    f.costs(
        &[
            Pose { x: f64::NAN, y: 1.0, theta: 0.0 },
            Pose::new(1.0, 1.0, 0.0),
            Pose::new(2.0, 2.0, 0.0),
        ],
        &mut out,
    );
    assert!(out[0].is_infinite() && out[1].is_finite());
    assert_eq!(f.width(), 24);
    assert_eq!(f.generated_params(), 2 * 24 * 24 + 12 * 24 + 1);
}

#[test]
fn lanes_split_a_call_without_changing_a_bit() {
    // W = 256, so that 200 configurations are worth three lanes.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let configs: Vec<Pose> = (0..200)
        .map(|i| Pose::new(0.05 * i as f64, 9.0 - 0.04 * i as f64, 0.1 * i as f64))
        .collect();
    for head in [HeadKind::Plain, HeadKind::LowerBound] {
        let m = Model::init(&ModelConfig { width: 256, ..tiny_model(head) }, 5).unwrap();
        let mut f = m.function(&open10(), 1.0).unwrap();
        f.set_goal(&Pose::new(8.0, 2.0, -1.0));
        let mut one = vec![0.0; configs.len()];
        f.costs(&configs, &mut one);
        for lanes in [2, 3, 8] {
            f.set_lanes(lanes);
            assert_eq!(f.lanes(), lanes);
            let mut split = vec![0.0; configs.len()];
            pool.install(|| f.costs(&configs, &mut split));
            assert_eq!(one, split, "{head:?} with {lanes} lanes");
            // Fewer configurations than lanes, and a call outside the pool.
            let mut few = [0.0; 3];
            f.costs(&configs[..3], &mut few);
            assert_eq!(one[..3], few);
        }
        f.set_lanes(0);
        assert_eq!(f.lanes(), 1);
        assert!(one.iter().all(|c| c.is_finite() && *c >= 0.0));
    }
}

/// Rewrites `model.ron` with `edit` applied to its text.
fn edit_sidecar(dir: &std::path::Path, edit: impl Fn(&str) -> String) {
    let p = dir.join(SIDECAR_FILE);
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, edit(&text)).unwrap();
}

#[test]
fn bad_model_folders_are_errors_that_name_the_file() {
    let dir = TempDir::new("bad-model");
    let cfg = ModelConfig { width: 16, ..tiny_model(HeadKind::Plain) };
    let save = || Model::init(&cfg, 1).unwrap().save(&dir.0).unwrap();
    let check = |what: &str, want: &dyn Fn(&NetError) -> bool, file: &str| {
        let e = Model::load(&dir.0).unwrap_err();
        assert!(want(&e), "{what}: {e}");
        assert!(e.to_string().contains(file), "{what}: {e}");
    };

    check("missing", &|e| matches!(e, NetError::MissingFile { .. }), SIDECAR_FILE);

    save();
    let (old, p) =
        (cfg.generated_params(), ModelConfig { width: 32, ..cfg.clone() }.generated_params());
    edit_sidecar(&dir.0, |t| {
        t.replacen("width: 16", "width: 32", 1).replacen(
            &format!("generated_params: {old}"),
            &format!("generated_params: {p}"),
            1,
        )
    });
    check(
        "shape",
        &|e| matches!(e, NetError::ShapeMismatch { tensor, expected, .. } if tensor == "head.bias" && expected == &vec![p]),
        WEIGHTS_FILE,
    );

    save();
    edit_sidecar(&dir.0, |t| t.replacen("format_version: 1", "format_version: 9", 1));
    check("version", &|e| matches!(e, NetError::FormatVersion { found: 9, .. }), SIDECAR_FILE);

    save();
    edit_sidecar(&dir.0, |t| t.replacen("xy01-cos-sin-v1", "xy-v0", 1));
    check("encoding", &|e| matches!(e, NetError::BadFile { .. }), SIDECAR_FILE);

    save();
    let w = dir.0.join(WEIGHTS_FILE);
    let mut b = std::fs::read(&w).unwrap();
    let last = b.len() - 1;
    b[last] ^= 1;
    std::fs::write(&w, b).unwrap();
    check("checksum", &|e| matches!(e, NetError::ChecksumMismatch { .. }), WEIGHTS_FILE);

    save();
    std::fs::remove_file(&w).unwrap();
    check("no weights", &|e| matches!(e, NetError::MissingFile { .. }), WEIGHTS_FILE);
}

#[test]
fn functions_refuse_another_rho_or_workspace_size() {
    let dir = TempDir::new("compat");
    let r = run(&tiny_model(HeadKind::Plain), &tiny_train(2), &dir.0, &TrainOptions::default())
        .unwrap();
    assert_eq!(r.steps, 2);
    let m = Model::load(&dir.0).unwrap();
    assert_eq!(m.card().rho, Some(1.0));
    assert_eq!(m.card().bounds, Some([0.0, 6.0, 0.0, 6.0]));
    let six = world::Workspace::open(
        "six",
        world::Bounds { xmin: 2.0, xmax: 8.0, ymin: -1.0, ymax: 5.0 },
    );
    assert!(m.function(&six, 1.0).is_ok());
    assert!(matches!(m.function(&six, 2.0), Err(NetError::Incompatible { what: "rho", .. })));
    assert!(matches!(
        m.function(&open10(), 1.0),
        Err(NetError::Incompatible { what: "workspace width", .. })
    ));
}

#[test]
fn invalid_configurations_name_the_field() {
    let cases: Vec<(ModelConfig, &str)> = vec![
        (ModelConfig { width: 0, ..ModelConfig::default() }, "model.width"),
        (ModelConfig { point_layers: vec![], ..ModelConfig::default() }, "model.point_layers"),
        (ModelConfig { point_layers: vec![8], ..ModelConfig::default() }, "model.point_layers"),
        (ModelConfig { leaky_slope: 1.5, ..ModelConfig::default() }, "model.leaky_slope"),
    ];
    for (cfg, field) in cases {
        let e = Model::init(&cfg, 0).unwrap_err();
        assert!(e.to_string().starts_with(field), "{e}");
    }
    for (tc, field) in [
        (TrainConfig { lr: -1.0, ..TrainConfig::default() }, "train.lr"),
        (TrainConfig { beta2: 1.0, ..TrainConfig::default() }, "train.beta2"),
        (TrainConfig { grad_clip: Some(0.0), ..TrainConfig::default() }, "train.grad_clip"),
        (
            TrainConfig { lower_bound_margin: Some(-1.0), ..TrainConfig::default() },
            "train.lower_bound_margin",
        ),
        (
            TrainConfig { lower_bound_margin: Some(f64::NAN), ..TrainConfig::default() },
            "train.lower_bound_margin",
        ),
        (
            TrainConfig { workspaces_per_step: 0, ..TrainConfig::default() },
            "train.workspaces_per_step",
        ),
        (
            TrainConfig { lower_bound_lr: Some(f64::NAN), ..TrainConfig::default() },
            "train.lower_bound_lr",
        ),
        (
            TrainConfig { loss: Loss::Relative { floor: 0.0 }, ..TrainConfig::default() },
            "train.loss.floor",
        ),
        (
            TrainConfig { loss: Loss::Expectile { over: 0.5 }, ..TrainConfig::default() },
            "train.loss.over",
        ),
    ] {
        let e = tc.validate().unwrap_err();
        assert!(e.to_string().starts_with(field), "{e}");
    }
    // Each head trains at its own peak learning rate; `None` falls back to `lr`.
    let tc = TrainConfig { lr: 1e-3, lower_bound_lr: Some(3e-4), ..TrainConfig::default() };
    assert_eq!(tc.peak_lr(HeadKind::Plain), 1e-3);
    assert_eq!(tc.peak_lr(HeadKind::LowerBound), 3e-4);
    let tc = TrainConfig { lower_bound_lr: None, ..tc };
    assert_eq!(tc.peak_lr(HeadKind::LowerBound), 1e-3);
    let lb: TrainConfig =
        ron::from_str("(lower_bound_lr: Some(1e-4), loss: Relative(floor: 0.5))").unwrap();
    let (a, b) = (lb.lr_at(100, HeadKind::LowerBound), lb.lr_at(100, HeadKind::Plain));
    assert!(a > 0.0 && (a - b / 10.0).abs() < 1e-12 * b, "{a} {b}");
    assert_eq!(lb.loss, Loss::Relative { floor: 0.5 });
    let text = "(width: 8, colour: 3)";
    assert!(ron::from_str::<ModelConfig>(text).unwrap_err().to_string().contains("colour"));
}

/// A 10 m room split by a wall with a gap at the top, and pairs on both sides of it.
fn walled_samples(pairs: usize, cloud: &[[f32; 2]]) -> (world::Workspace, WorkspaceSamples) {
    let mut ws = open10();
    ws.obstacles = vec![world::Obstacle::Aabb { min: [4.8, 0.0], max: [5.2, 8.0] }];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut ps = Vec::new();
    while ps.len() < pairs {
        let x0 = rng.random::<f64>() * 4.5;
        let x1 = 5.5 + rng.random::<f64>() * 4.5;
        let (y0, y1) = (rng.random::<f64>() * 10.0, rng.random::<f64>() * 10.0);
        ps.push([x0, y0, rng.random::<f64>() * 6.0 - 3.0, x1, y1, rng.random::<f64>() * 6.0 - 3.0]);
    }
    let samples = WorkspaceSamples {
        index: 0,
        bounds: ws.bounds,
        rho: 1.0,
        obstacle_free: false,
        points: cloud.to_vec(),
        costs: vec![1.0; ps.len()],
        pairs: ps,
        workspace: Some(ws.clone()),
    };
    (ws, samples)
}

#[test]
fn geodesic_inputs_are_the_same_in_training_and_in_the_generated_function() {
    let cases = [
        (HeadKind::Plain, Inputs::Geodesic { resolution: 0.25 }, 13, GEODESIC_ENCODING),
        (HeadKind::LowerBound, Inputs::Geodesic { resolution: 0.25 }, 13, GEODESIC_ENCODING),
        (HeadKind::LowerBound, Inputs::GeodesicBlocked { resolution: 0.25 }, 14, BLOCKED_ENCODING),
    ];
    for (head, inputs, features, encoding) in cases {
        let cfg = ModelConfig { width: 16, inputs, ..tiny_model(head) };
        assert_eq!(cfg.pair_features(), features);
        let m = Model::init(&cfg, 3).unwrap();
        assert_eq!(m.card().feature_encoding, encoding);
        // The cloud Model::function draws, so that both paths see the same workspace code.
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.cloud_seed);
        let (ws, mut samples) = walled_samples(200, &[]);
        samples.points = ws.point_cloud(cfg.points_per_cloud, &mut rng);
        // Costs := the generated function's predictions; training's features must then
        // reproduce them.
        let mut f = m.function(&ws, 1.0).unwrap();
        assert_eq!(f.generated_params(), cfg.generated_params());
        for (p, c) in samples.pairs.iter().zip(samples.costs.iter_mut()) {
            f.set_goal(&Pose::new(p[3], p[4], p[5]));
            let mut out = [0.0];
            f.costs(&[Pose::new(p[0], p[1], p[2])], &mut out);
            *c = out[0];
        }
        assert!(f.distance_field().is_some_and(world::DistanceField::reachable));
        // The wall blocks the RS curves of some pairs and not of others, so the flag
        // takes both values.
        let rs = ReedsShepp::new(1.0).unwrap();
        let checker = world::CollisionChecker::new(&ws, 1.0).unwrap();
        let blocked = samples
            .pairs
            .iter()
            .filter(|p| {
                let (s, t) = (Pose::new(p[0], p[1], p[2]), Pose::new(p[3], p[4], p[5]));
                FeatureEncoding::blocked(&rs, &checker, &s, &t) > 0.5
            })
            .count();
        assert!(blocked > 10 && blocked < 190, "{blocked} of 200 blocked");
        let src = MemorySource { name: "walled".into(), groups: vec![vec![samples]] };
        let r = evaluate(&m, &src, 200, 1, Truth::Dataset).unwrap();
        // (An untrained plain head may predict costs ≤ 0, which have no relative error.)
        assert!(r.all.pairs == 200 && r.all.mse < 1e-8 && r.all.mae < 1e-4, "{head:?}: {r:?}");
    }
}

#[test]
fn geodesic_gradients_match_autograd() {
    let cfg = ModelConfig {
        inputs: Inputs::Geodesic { resolution: 0.5 },
        ..tiny_model(HeadKind::LowerBound)
    };
    // Seven distinct points each (the model's cloud size): repeated points tie in the max
    // pools, where candle's autograd and the training path may route the gradient apart.
    let cloud = |k: usize| -> Vec<[f32; 2]> {
        (0..7).map(|i| [0.1 + 0.11 * i as f32, 0.05 + 0.13 * ((i + k) % 7) as f32]).collect()
    };
    let (_, a) = walled_samples(11, &cloud(0));
    let (_, mut b) = walled_samples(9, &cloud(3));
    b.index = 1;
    let c = check_gradients(&cfg, 3, &[a, b], 40, Loss::Mse).unwrap();
    assert!(c.max_autograd_error < 1e-4, "{c:?}");
    // Geodesic inputs need the workspace itself.
    let mut bare = free_samples(1, 5, 2);
    bare[0].workspace = None;
    let e = check_gradients(&cfg, 3, &bare, 4, Loss::Mse).unwrap_err();
    assert!(err_text(&e).contains("geodesic inputs need the workspace"), "{e}");
    let bad = ModelConfig { inputs: Inputs::Geodesic { resolution: -1.0 }, ..cfg };
    assert!(err_text(&bad.validate().unwrap_err()).contains("model.inputs.resolution"));
}
