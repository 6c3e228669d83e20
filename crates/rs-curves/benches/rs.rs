//! Criterion benchmarks: Reeds-Shepp length-only distance, full shortest path, Dubins.
//!
//! In group `per_pair` each iteration solves one pair, cycling through 4,096 random pairs in a
//! ±10ρ box drawn from a fixed seed, so the reported time is the time per pair on one thread.
//! In group `batch` each iteration is one batched `distances` call over all 4,096 pairs;
//! criterion reports its throughput in pairs per second (time per pair = 1 / throughput).
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Dubins, Pose, ReedsShepp};

const PAIRS: usize = 4096;

fn pairs(rho: f64) -> Vec<(Pose, Pose)> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_2021);
    let pose = |rng: &mut ChaCha8Rng| {
        Pose::new(
            rng.random_range(-10.0..10.0) * rho,
            rng.random_range(-10.0..10.0) * rho,
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        )
    };
    (0..PAIRS).map(|_| (pose(&mut rng), pose(&mut rng))).collect()
}

fn bench(c: &mut Criterion) {
    let rho = 1.0;
    let ps = pairs(rho);
    let rs = ReedsShepp::new(rho).unwrap();
    let dubins = Dubins::new(rho).unwrap();
    let mut g = c.benchmark_group("per_pair");
    g.bench_function("reeds_shepp_distance", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % PAIRS;
            let (a, z) = &ps[i];
            black_box(rs.distance(black_box(a), black_box(z)).unwrap())
        })
    });
    g.bench_function("reeds_shepp_shortest_path", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % PAIRS;
            let (a, z) = &ps[i];
            black_box(rs.shortest_path(black_box(a), black_box(z)).unwrap())
        })
    });
    g.bench_function("reeds_shepp_candidates", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % PAIRS;
            let (a, z) = &ps[i];
            black_box(rs.candidates(black_box(a), black_box(z)).unwrap())
        })
    });
    g.bench_function("dubins_distance", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % PAIRS;
            let (a, z) = &ps[i];
            black_box(dubins.distance(black_box(a), black_box(z)).unwrap())
        })
    });
    g.bench_function("dubins_shortest_path", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % PAIRS;
            let (a, z) = &ps[i];
            black_box(dubins.shortest_path(black_box(a), black_box(z)).unwrap())
        })
    });
    g.finish();
    let mut g = c.benchmark_group("batch");
    g.throughput(Throughput::Elements(PAIRS as u64));
    g.bench_function("reeds_shepp_distances_4096", |b| {
        let mut out = vec![0.0; PAIRS];
        b.iter(|| {
            rs.distances(black_box(&ps), &mut out).unwrap();
            black_box(&mut out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
