//! Seeded workspace generators and obstacle point clouds.

use parry2d_f64::query;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use world::{
    Bounds, CollisionChecker, GeneratorConfig, Obstacle, ObstacleMix, Workspace, WorldError,
};

use crate::formats::reference;

#[test]
fn presets_are_deterministic_and_respect_their_settings() {
    for (cfg, lo, hi) in [
        (GeneratorConfig::open(), 0, 0),
        (GeneratorConfig::five_obstacles(), 5, 5),
        (GeneratorConfig::cluttered(), 8, 16),
    ] {
        for seed in 0..8 {
            let ws = cfg.generate(seed).unwrap();
            assert_eq!(ws, cfg.generate(seed).unwrap(), "{} seed {seed}", cfg.name);
            assert_eq!(ws.name, format!("{}-{seed}", cfg.name));
            assert!(
                (lo..=hi).contains(&ws.obstacles.len()),
                "{}: {}",
                cfg.name,
                ws.obstacles.len()
            );
            ws.validate().unwrap();
            let shapes: Vec<_> = ws.obstacles.iter().map(|o| o.to_parry().unwrap()).collect();
            for (i, o) in ws.obstacles.iter().enumerate() {
                let [x0, x1, y0, y1] = o.extent();
                let b = &ws.bounds;
                assert!(
                    x0 >= b.xmin && x1 <= b.xmax && y0 >= b.ymin && y1 <= b.ymax,
                    "{o:?} leaves the bounds"
                );
                let size = match o {
                    Obstacle::Aabb { .. } => (x1 - x0).max(y1 - y0),
                    Obstacle::Box { size, .. } => size[0].max(size[1]),
                    Obstacle::Circle { radius, .. } => 2.0 * radius,
                    Obstacle::Polygon { points } => points
                        .iter()
                        .flat_map(|p| points.iter().map(move |q| (p[0] - q[0]).hypot(p[1] - q[1])))
                        .fold(0.0, f64::max),
                    Obstacle::Grid(_) => panic!("generators draw no maps"),
                };
                assert!(
                    size >= cfg.size[0] / cfg.aspect - 1e-9,
                    "{o:?} smaller than {}",
                    cfg.size[0]
                );
                assert!(size <= cfg.size[1] + 1e-9, "{o:?} larger than {}", cfg.size[1]);
                for j in 0..i {
                    let d = query::distance(
                        &shapes[i].0,
                        shapes[i].1.as_ref(),
                        &shapes[j].0,
                        shapes[j].1.as_ref(),
                    )
                    .unwrap();
                    assert!(
                        d.distance >= cfg.gap,
                        "{}: obstacles {i} and {j} are {} apart",
                        cfg.name,
                        d.distance
                    );
                }
            }
            // The generated workspace goes through the JSON schema unchanged.
            assert_eq!(Workspace::from_json_str(&ws.to_json_pretty()).unwrap(), ws);
        }
        assert_ne!(cfg.generate(1).unwrap().obstacles.is_empty(), lo > 0);
    }
    let distinct = (0..8)
        .map(|s| GeneratorConfig::cluttered().generate(s).unwrap().obstacles.len())
        .collect::<std::collections::BTreeSet<_>>();
    assert!(distinct.len() > 2, "obstacle counts should vary: {distinct:?}");
}

#[test]
fn cluttered_mixes_all_four_kinds_and_five_is_boxes() {
    let mut kinds = [0; 4];
    for seed in 0..10 {
        for o in GeneratorConfig::cluttered().generate(seed).unwrap().obstacles {
            kinds[match o {
                Obstacle::Aabb { .. } => 0,
                Obstacle::Box { .. } => 1,
                Obstacle::Circle { .. } => 2,
                Obstacle::Polygon { .. } => 3,
                Obstacle::Grid(_) => panic!("generators draw no maps"),
            }] += 1;
        }
    }
    assert!(kinds.iter().all(|k| *k > 5), "{kinds:?}");
    for o in GeneratorConfig::five_obstacles().generate(3).unwrap().obstacles {
        assert!(matches!(o, Obstacle::Aabb { .. }), "{o:?}");
    }
}

#[test]
fn generator_config_reads_ron_with_defaults_and_rejects_unknown_fields() {
    let cfg: GeneratorConfig =
        ron::from_str("(count: (3, 4), size: (0.5, 1.0), mix: (discs: 0.0))").unwrap();
    assert_eq!(cfg.count, [3, 4]);
    assert_eq!(cfg.mix, ObstacleMix { discs: 0.0, ..ObstacleMix::default() });
    assert_eq!(cfg.bounds, Bounds::default());
    let round: GeneratorConfig =
        ron::from_str(&ron::to_string(&GeneratorConfig::cluttered()).unwrap()).unwrap();
    assert_eq!(round, GeneratorConfig::cluttered());
    let e = ron::from_str::<GeneratorConfig>("(count: (3, 4), density: 0.5)").unwrap_err();
    assert!(e.to_string().contains("density"), "{e}");
    assert_eq!(GeneratorConfig::preset("five").unwrap(), GeneratorConfig::five_obstacles());
    assert!(GeneratorConfig::preset("maze").is_err());
}

#[test]
fn impossible_generator_settings_are_errors() {
    let base = GeneratorConfig::cluttered();
    let cases: Vec<(GeneratorConfig, &str)> = vec![
        (GeneratorConfig { size: [2.0, 11.0], ..base.clone() }, "largest extent 11"),
        (GeneratorConfig { size: [2.0, 6.0], margin: 2.5, ..base.clone() }, "largest extent 6"),
        (
            GeneratorConfig { size: [3.0, 1.0], ..base.clone() },
            "minimum 3 must be less than the maximum 1",
        ),
        (GeneratorConfig { size: [0.0, 1.0], ..base.clone() }, "`size[0]` = 0"),
        (GeneratorConfig { count: [9, 2], ..base.clone() }, "`count`"),
        (GeneratorConfig { aspect: 0.5, ..base.clone() }, "`aspect` = 0.5"),
        (GeneratorConfig { gap: f64::NAN, ..base.clone() }, "`gap` = NaN"),
        (
            GeneratorConfig {
                mix: ObstacleMix { boxes: 0.0, rotated_boxes: 0.0, discs: 0.0, polygons: 0.0 },
                ..base.clone()
            },
            "weight 0",
        ),
        (
            GeneratorConfig {
                mix: ObstacleMix { boxes: -1.0, ..ObstacleMix::default() },
                ..base.clone()
            },
            "`mix.boxes` = -1",
        ),
        (
            GeneratorConfig {
                bounds: Bounds { xmin: 1.0, xmax: 0.0, ymin: 0.0, ymax: 1.0 },
                ..base.clone()
            },
            "bounds.xmin/xmax",
        ),
    ];
    for (cfg, mention) in cases {
        let e = cfg.generate(0).unwrap_err();
        assert!(e.to_string().contains(mention), "`{e}` should mention `{mention}`");
    }
    // Too many large obstacles for the room: placement runs out of attempts.
    let crowded = GeneratorConfig { count: [40, 40], size: [3.0, 3.0], max_tries: 50, ..base };
    assert!(matches!(
        crowded.generate(0),
        Err(WorldError::PlacementFailed { count: 40, tries: 50, .. })
    ));
}

#[test]
fn point_clouds_lie_on_obstacle_boundaries() {
    let p = reference("mixed_rect");
    let ws = &p.workspace;
    let cloud = ws.point_cloud(2000, &mut ChaCha8Rng::seed_from_u64(1));
    assert_eq!(cloud.len(), 2000);
    assert_eq!(cloud, ws.point_cloud(2000, &mut ChaCha8Rng::seed_from_u64(1)));
    assert_ne!(cloud, ws.point_cloud(2000, &mut ChaCha8Rng::seed_from_u64(2)));
    let shapes: Vec<_> = ws.obstacles.iter().map(|o| o.to_parry().unwrap()).collect();
    let mut near = [0usize; 4];
    for q in &cloud {
        assert!((0.0..=1.0).contains(&q[0]) && (0.0..=1.0).contains(&q[1]), "{q:?}");
        let [x, y] = ws.bounds.denormalize([f64::from(q[0]), f64::from(q[1])]);
        // On the boundary of some obstacle (to f32 precision), or clamped onto the bounds.
        let on_bounds = x <= 1e-4 || y <= 1e-4 || x >= 10.0 - 1e-4 || y >= 10.0 - 1e-4;
        let mut best = (f64::INFINITY, 0);
        for (i, (m, s)) in shapes.iter().enumerate() {
            let d = s.distance_to_point(m, glam::DVec2::new(x, y), false);
            if d < best.0 {
                best = (d, i);
            }
        }
        assert!(best.0 < 1e-5 || on_bounds, "({x}, {y}) is {} from every obstacle", best.0);
        near[best.1] += 1;
    }
    // Uniform in arc length: perimeters are 10, 8, 2π, 2π metres.
    let total = 18.0 + 4.0 * std::f64::consts::PI;
    for (i, per) in
        [10.0, 8.0, 2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI].iter().enumerate()
    {
        let expected = 2000.0 * per / total;
        assert!(
            (near[i] as f64 - expected).abs() < 0.15 * expected,
            "obstacle {i}: {} vs {expected}",
            near[i]
        );
    }
}

#[test]
fn an_open_workspace_still_has_a_cloud_on_its_bounds() {
    let ws = reference("open10").workspace;
    let cloud = ws.point_cloud(100, &mut ChaCha8Rng::seed_from_u64(0));
    assert_eq!(cloud.len(), 100);
    for q in cloud {
        let on_edge = q.iter().any(|v| *v == 0.0 || *v == 1.0);
        assert!(on_edge && q.iter().all(|v| (0.0..=1.0).contains(v)), "{q:?}");
    }
    assert!(ws.point_cloud(0, &mut ChaCha8Rng::seed_from_u64(0)).is_empty());
    // Every generated workspace can be checked.
    let ws = GeneratorConfig::cluttered().generate(0).unwrap();
    assert!(CollisionChecker::new(&ws, 1.0).is_ok());
}

#[test]
fn random_generator_settings_are_errors_or_workspaces_never_panics() {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let odd = [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e-9, 12.0, 1e300];
    // Mostly plausible values, an odd one in one field of four.
    let pick = |rng: &mut ChaCha8Rng| {
        if rng.random_range(0..4) == 0 {
            odd[rng.random_range(0..odd.len())]
        } else {
            rng.random_range(1.0..3.0)
        }
    };
    let (mut ok, mut err) = (0, 0);
    for seed in 0..400 {
        let cfg = GeneratorConfig {
            count: [rng.random_range(0..4), rng.random_range(0..6)],
            size: [0.5 * pick(&mut rng), pick(&mut rng)],
            aspect: pick(&mut rng),
            gap: pick(&mut rng) - 1.0,
            margin: pick(&mut rng) - 1.0,
            mix: ObstacleMix { boxes: pick(&mut rng), ..ObstacleMix::default() },
            max_tries: 20,
            ..GeneratorConfig::open()
        };
        match cfg.generate(seed) {
            Ok(ws) => {
                ok += 1;
                ws.validate().unwrap();
                assert!(CollisionChecker::new(&ws, 1.0).is_ok());
            }
            Err(_) => err += 1,
        }
    }
    assert!(ok > 20 && err > 20, "ok {ok} err {err}");
}

/// FNV-1a over bytes: a fingerprint for the pinned draws below.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x100_0000_01b3))
}

/// The random generator's draws are pinned: the presets and the `quick` profile's generator
/// give the same workspaces, to the byte, as before sites were added (a profile that names
/// no site must keep its datasets).
#[test]
fn random_draws_are_pinned() {
    let quick: GeneratorConfig = ron::from_str(
        "(name: \"mixed\", bounds: (0.0, 10.0, 0.0, 10.0), count: (2, 10), size: (0.8, 2.5), gap: 0.6)",
    )
    .unwrap();
    let mut text = String::new();
    for cfg in [GeneratorConfig::five_obstacles(), GeneratorConfig::cluttered(), quick.clone()] {
        for seed in 0..16 {
            text.push_str(&cfg.generate(seed).unwrap().to_json_pretty());
        }
    }
    text.push_str(&ron::to_string(&quick).unwrap());
    assert_eq!((fnv1a(text.as_bytes()), text.len()), (16_223_030_936_004_495_176, 100_284));
}
