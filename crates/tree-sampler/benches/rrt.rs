//! Criterion benchmarks of the planners and the dataset generator: RRT to the first
//! solution and a fixed number of RRT* iterations on the boxes5 reference problem, one
//! two-phase tree, and a small `generate_samples` run. Fixed seeds throughout.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tree_sampler::{Budget, GenConfig, Rrt, RrtConfig, RrtStar, RrtStarConfig, generate_samples};
use world::{CollisionChecker, GeneratorConfig, Problem};

fn boxes5() -> Problem {
    Problem::from_json_str(world::BOXES5_JSON).expect("boxes5 parses")
}

fn planners(c: &mut Criterion) {
    let p = boxes5();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut g = c.benchmark_group("boxes5");
    g.sample_size(20);

    let rrt = Rrt::new(
        RrtConfig { budget: Budget::iterations(100_000), ..RrtConfig::default() },
        &checker,
    )
    .unwrap();
    let mut seed = 0;
    g.bench_function("rrt_first_solution", |b| {
        b.iter(|| {
            seed += 1;
            black_box(rrt.plan(&p.start, &p.goal, seed).unwrap().solution.is_some())
        })
    });

    // Iterations per second at a tree size typical of a 1 s run: time 5,000 iterations.
    let star = RrtStar::new(
        RrtStarConfig { budget: Budget::iterations(5_000), ..RrtStarConfig::default() },
        &checker,
    )
    .unwrap();
    g.bench_function("rrt_star_5000_iterations", |b| {
        b.iter(|| black_box(star.plan(&p.start, &p.goal, 3).unwrap().vertices))
    });
    g.finish();
}

fn generation(c: &mut Criterion) {
    let ws = GeneratorConfig::cluttered().generate(11).unwrap();
    let cfg = GenConfig {
        trees: 1,
        phase2_iterations: 5_000,
        phase2_min_iterations: 2_000,
        pairs: 2_000,
        ..GenConfig::default()
    };
    let mut g = c.benchmark_group("generate");
    g.sample_size(10);
    g.bench_function("cluttered_1_tree_2000_pairs", |b| {
        b.iter_batched(
            || ws.clone(),
            |ws| black_box(generate_samples(&cfg, &ws, 1.0, 5).unwrap().adaptive.len()),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, planners, generation);
criterion_main!(benches);
