//! Benchmarks of `C2gFunction::costs` (the planner's inner loop) for K = 16, 64, 256
//! configurations at W = 64 and 256, next to the raw sgemm rate of the same shapes, so
//! that the function's speed can be read against the machine's f32 matmul speed.
#![allow(unsafe_code, clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hof_net::{Model, ModelConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::Pose;
use std::hint::black_box;

/// Multiply-adds of one `costs` call: the two W × W layers dominate.
fn flops(k: usize, w: usize) -> u64 {
    (2 * k * (4 * w + 2 * w * w + w)) as u64
}

fn bench(c: &mut Criterion) {
    let ws = world::Workspace::open(
        "open10",
        world::Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 },
    );
    for w in [64usize, 256] {
        let cfg = ModelConfig {
            width: w,
            point_layers: vec![32, 64],
            global_layers: Vec::new(),
            points_per_cloud: 64,
            ..ModelConfig::default()
        };
        let model = Model::init(&cfg, 1).unwrap();
        let mut f = model.function(&ws, 1.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        f.set_goal(&Pose::new(9.0, 9.0, 1.57));
        for k in [16usize, 64, 256] {
            let configs: Vec<Pose> = (0..k)
                .map(|_| {
                    Pose::new(
                        rng.random::<f64>() * 10.0,
                        rng.random::<f64>() * 10.0,
                        rng.random::<f64>() * 6.0 - 3.0,
                    )
                })
                .collect();
            let mut out = vec![0.0; k];
            let mut g = c.benchmark_group(format!("c2g_costs/W{w}"));
            g.throughput(Throughput::Elements(flops(k, w)));
            g.bench_function(format!("K{k}"), |b| {
                b.iter(|| f.costs(black_box(&configs), black_box(&mut out)))
            });
            g.finish();

            // The same two W × W products as bare sgemm calls (no bias, ReLU or features).
            let a: Vec<f32> = (0..k * w).map(|i| (i % 7) as f32 * 0.1).collect();
            let bm: Vec<f32> = (0..w * w).map(|i| (i % 5) as f32 * 0.01).collect();
            let mut cm = vec![0.0f32; k * w];
            let mut g = c.benchmark_group(format!("sgemm/W{w}"));
            g.throughput(Throughput::Elements((2 * 2 * k * w * w) as u64));
            g.bench_function(format!("K{k}"), |bch| {
                bch.iter(|| {
                    for _ in 0..2 {
                        // SAFETY: a is k × w, bm is w × w, cm is k × w, all row-major and
                        // sized exactly; cm aliases neither input.
                        unsafe {
                            matrixmultiply::sgemm(
                                k,
                                w,
                                w,
                                1.0,
                                a.as_ptr(),
                                w as isize,
                                1,
                                bm.as_ptr(),
                                w as isize,
                                1,
                                0.0,
                                cm.as_mut_ptr(),
                                w as isize,
                                1,
                            );
                        }
                    }
                    black_box(&cm);
                })
            });
            g.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
