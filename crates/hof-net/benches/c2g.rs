//! Benchmarks of `C2gFunction::costs` (the planner's inner loop) for K = 16, 64, 256
//! configurations at W = 64 and 256, next to the raw sgemm rate of the same shapes, so
//! that the function's speed can be read against the machine's f32 matmul speed; and of
//! `Model::function` (a new workspace's generated MLP) with the `quick` (W = 128) and
//! `standard` (W = 256) architectures, next to this machine's streaming read bandwidth.
//!
//! After criterion's report the bench prints a table of generation time over its floor,
//! head bytes ÷ bandwidth, where the bandwidth is the best of one and two threads summing
//! a 512 MiB f32 buffer (far beyond the caches), timed in alternating batches with the
//! generation and with `Model::function_baseline` (the same function made the way it was
//! before issue 18's kernels), so that before and after come from one run.
//! `C2G_BENCH_WIDTHS=128` times only the widths listed.
#![allow(unsafe_code, clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, Throughput};
use hof_net::{HeadKind, Inputs, Model, ModelConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rs_curves::Pose;
use std::hint::black_box;
use std::time::{Duration, Instant};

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

/// The `quick` (W = 128) and `standard` (W = 256) profiles' architectures, as in
/// `datasets/{quick,standard}.ron`.
fn profile_arch(w: usize) -> ModelConfig {
    let (point_layers, global_layers) = if w == 128 {
        (vec![64, 64, 128], vec![128, 128])
    } else {
        (vec![128, 128, 256], vec![256, 256, 256])
    };
    ModelConfig {
        width: w,
        point_layers,
        global_layers,
        points_per_cloud: 512,
        head: HeadKind::LowerBound,
        inputs: Inputs::Geodesic { resolution: 0.25 },
        ..ModelConfig::default()
    }
}

/// Sum of `buf` in 16 lanes (the compiler vectorises it): a streaming read.
fn sum(buf: &[f32]) -> f32 {
    let mut acc = [0.0f32; 16];
    for c in buf.chunks_exact(16) {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    acc.iter().sum()
}

/// Calls per batch so that one batch of `f` takes about `ms` milliseconds.
fn batch_size(f: &mut dyn FnMut(), ms: u64) -> u32 {
    let t0 = Instant::now();
    let mut calls = 0u32;
    while t0.elapsed() < Duration::from_millis(2 * ms) || calls < 2 {
        f();
        calls += 1;
    }
    let per = t0.elapsed() / calls;
    ((Duration::from_millis(ms).as_nanos() / per.as_nanos().max(1)) as u32).max(1)
}

/// Median seconds per call of each function, timed in `rounds` alternating batches of
/// about 40 ms each, so that all see the same load on a shared machine.
fn paired(fs: &mut [&mut dyn FnMut()], rounds: usize) -> Vec<f64> {
    let batches: Vec<u32> = fs.iter_mut().map(|f| batch_size(*f, 40)).collect();
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); fs.len()];
    for _ in 0..rounds {
        for ((f, &n), t) in fs.iter_mut().zip(&batches).zip(&mut times) {
            let t0 = Instant::now();
            for _ in 0..n {
                f();
            }
            t.push(t0.elapsed().as_secs_f64() / f64::from(n));
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect()
}

fn generation(c: &mut Criterion) -> Vec<String> {
    let test_mode = std::env::args().any(|a| a == "--test" || a == "--list");
    let p: world::Problem = serde_json::from_str(world::BOXES5_JSON).unwrap();
    let ws = &p.workspace;
    // 512 MiB, far beyond the 32 MiB of L3 this machine has.
    let buf: Vec<f32> = (0..(128usize << 20)).map(|i| (i % 13) as f32).collect();
    let bytes = (buf.len() * 4) as f64;
    let mut g = c.benchmark_group("bandwidth");
    g.throughput(Throughput::Bytes(bytes as u64));
    g.sample_size(10);
    g.bench_function("sum_512MiB/1_thread", |b| b.iter(|| black_box(sum(black_box(&buf)))));
    g.bench_function("sum_512MiB/2_threads", |b| {
        b.iter(|| {
            black_box(buf.par_chunks(buf.len() / 2).map(sum).sum::<f32>());
        })
    });
    g.finish();
    let mut rows = Vec::new();
    // `C2G_BENCH_WIDTHS=128` (a comma-separated list) times only those widths.
    let widths: Vec<usize> = std::env::var("C2G_BENCH_WIDTHS")
        .ok()
        .map(|v| v.split(',').filter_map(|w| w.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![128, 256]);
    for w in widths {
        let cfg = profile_arch(w);
        let model = Model::init(&cfg, 7).unwrap();
        let head_bytes = (cfg.latent() * cfg.generated_params() * 4) as f64;
        let mut g = c.benchmark_group(format!("function/W{w}"));
        g.sample_size(20);
        g.bench_function("boxes5", |b| b.iter(|| black_box(model.function(ws, p.rho).unwrap())));
        g.bench_function("boxes5_baseline", |b| {
            b.iter(|| black_box(model.function_baseline(ws, p.rho).unwrap()))
        });
        g.finish();
        if test_mode {
            continue;
        }
        let t = paired(
            &mut [
                &mut || {
                    black_box(model.function(ws, p.rho).unwrap());
                },
                &mut || {
                    black_box(sum(&buf));
                },
                &mut || {
                    black_box(buf.par_chunks(buf.len() / 2).map(sum).sum::<f32>());
                },
                &mut || {
                    black_box(model.function_baseline(ws, p.rho).unwrap());
                },
            ],
            15,
        );
        let bw = bytes / t[1].min(t[2]);
        let floor = head_bytes / bw;
        rows.push(format!(
            "| {w} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            cfg.generated_params(),
            head_bytes / 1e6,
            bytes / t[1] / 1e9,
            bytes / t[2] / 1e9,
            floor * 1e3,
            t[3] * 1e3,
            t[0] * 1e3,
            t[3] / floor,
            t[0] / floor,
        ));
    }
    rows
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    let only_function = std::env::var_os("C2G_BENCH_FUNCTION_ONLY").is_some();
    if !only_function {
        bench(&mut c);
    }
    let rows = generation(&mut c);
    c.final_summary();
    if !rows.is_empty() {
        println!(
            "\nModel::function on boxes5 (median ms; floor = head bytes / the better of the two \
             bandwidths; baseline = Model::function_baseline, the path before issue 18's \
             kernels; all timed in alternating batches):\n"
        );
        println!(
            "| W | generated params | head MB | read GB/s, 1 thread | read GB/s, 2 threads | floor ms | baseline ms | function ms | baseline / floor | function / floor |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|");
        for r in &rows {
            println!("{r}");
        }
    }
}
