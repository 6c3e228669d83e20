//! Collision-check speed: a pose among 20 obstacles, an arc, and Reeds-Shepp paths on boxes5.
//!
//! Run: `cargo bench -p world --bench collision`. Wall-clock times: on a shared, loaded
//! machine they include time spent waiting for a core.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp, RsPath};
use std::f64::consts::PI;
use std::hint::black_box;
use world::{CollisionChecker, Footprint, GeneratorConfig, ObstacleMix, Problem, Workspace};

/// Twenty mixed obstacles on the 10 m square (seeded).
fn twenty(robot: Footprint) -> Workspace {
    let cfg = GeneratorConfig {
        count: [20, 20],
        size: [0.5, 1.5],
        gap: 0.1,
        mix: ObstacleMix::default(),
        robot,
        ..GeneratorConfig::open()
    };
    cfg.generate(2024).unwrap_or_else(|e| panic!("bench workspace: {e}"))
}

fn boxes5() -> Problem {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/boxes5.json");
    Problem::load(path).unwrap_or_else(|e| panic!("{e}"))
}

fn random_poses(n: usize, seed: u64) -> Vec<Pose> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            Pose::new(
                rng.random_range(0.0..10.0),
                rng.random_range(0.0..10.0),
                rng.random_range(-PI..PI),
            )
        })
        .collect()
}

fn footprints() -> [(&'static str, Footprint); 3] {
    [
        ("point", Footprint::Point),
        ("disc", Footprint::Disc { radius: 0.3 }),
        ("rect", Footprint::Rectangle { length: 0.8, width: 0.4, ref_to_center: 0.2 }),
    ]
}

fn pose(c: &mut Criterion) {
    let mut g = c.benchmark_group("pose_20_obstacles");
    let poses = random_poses(1024, 1);
    for (name, fp) in footprints() {
        let checker = CollisionChecker::new(&twenty(fp), 1.0).unwrap_or_else(|e| panic!("{e}"));
        let mut i = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) & 1023;
                black_box(checker.pose_free(black_box(&poses[i])))
            })
        });
    }
    g.finish();
}

fn arc(c: &mut Criterion) {
    let mut g = c.benchmark_group("arc_20_obstacles");
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for (name, fp) in footprints() {
        let checker = CollisionChecker::new(&twenty(fp), 1.0).unwrap_or_else(|e| panic!("{e}"));
        // Arcs of up to 2 m from free poses, half of them left or right turns at ρ = 1.
        let arcs: Vec<(Pose, f64, f64)> = (0..1024)
            .map(|_| {
                let p = checker.sample_free(&mut rng, 10_000).unwrap_or(Pose::new(5.0, 5.0, 0.0));
                let k = [0.0, 1.0, -1.0, 0.0][rng.random_range(0..4)];
                (p, k, rng.random_range(-2.0..2.0))
            })
            .collect();
        let mut i = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) & 1023;
                let (p, k, s) = &arcs[i];
                black_box(checker.arc_free(p, *k, *s))
            })
        });
    }
    g.finish();
}

fn path(c: &mut Criterion) {
    let mut g = c.benchmark_group("rs_path_boxes5");
    let problem = boxes5();
    let rs = ReedsShepp::new(problem.rho).unwrap_or_else(|e| panic!("{e}"));
    for (name, fp) in footprints() {
        let mut ws = problem.workspace.clone();
        ws.robot = fp;
        let checker = CollisionChecker::new(&ws, problem.rho).unwrap_or_else(|e| panic!("{e}"));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Pairs closer than 3 m, like RRT* steering and rewiring queries.
        let pairs: Vec<(Pose, RsPath)> = (0..1024)
            .map(|_| {
                let a = checker.sample_free(&mut rng, 10_000).unwrap_or(problem.start);
                let b = Pose::new(
                    a.x + rng.random_range(-2.0..2.0),
                    a.y + rng.random_range(-2.0..2.0),
                    rng.random_range(-PI..PI),
                );
                let path = rs.shortest_path(&a, &b).unwrap_or_else(|e| panic!("{e}"));
                (a, path)
            })
            .collect();
        let free = pairs.iter().filter(|(a, p)| checker.path_free(a, p)).count();
        eprintln!("rs_path_boxes5/{name}: {free} of {} paths free", pairs.len());
        let mut i = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) & 1023;
                let (a, p) = &pairs[i];
                black_box(checker.path_free(a, p))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, pose, arc, path);
criterion_main!(benches);
