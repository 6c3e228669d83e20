//! Criterion benchmarks of the planner's per-step loop: one step (kinematics + swept
//! collision checks + c2g of K candidates) with untrained `Model::init` networks at W = 64
//! and W = 256, on the fine lattice (K = 36) and the coarse-to-fine search's coarse one, the same MLP shapes through `matrixmultiply::sgemm` (this machine's f32
//! matmul rate, the floor of a step), and whole trajectories on the reference problems.
//!
//! After criterion's own report the bench prints a table of step time over floor, where the
//! floor is 2 × generated parameters × K flops at the measured sgemm rate, and a table of the
//! step and the proxy trajectory with hof-net's zero-skipping kernel over the dense one
//! (`C2gFunction::set_skip_zeros`; the same costs, bit for bit), each pair timed in
//! alternating batches. The trained
//! models in `datasets/{quick,standard}/models/adaptive/` (or `C2G_MODEL_DIR`) add
//! trajectories planned by them; without one the W-sized trajectory figure is a timing proxy
//! (see `Proxy`).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::Criterion;
use hof_net::{Model, ModelConfig};
use planner::{CostToGo, Floored, NetworkCost, Planner, PlannerConfig, RsCost};
use rs_curves::Pose;
use world::{CollisionChecker, Problem};

const OPEN10: &str = world::OPEN10_JSON;
const BOXES5: &str = world::BOXES5_JSON;
const WIDTHS: [usize; 2] = [64, 256];
const SEED: u64 = 20210;

fn problem(json: &str) -> Problem {
    serde_json::from_str(json).unwrap()
}

fn untrained(width: usize) -> Model {
    Model::init(&ModelConfig { width, ..ModelConfig::default() }, SEED).unwrap()
}

/// A timing proxy for a network-guided trajectory before a trained network exists: the car
/// follows the exact RS distance, but every batch is also evaluated by the (untrained)
/// network, so each step costs what a network step costs plus one RS distance per
/// candidate.
struct Proxy {
    net: NetworkCost,
    rs: RsCost,
    scratch: Vec<f64>,
}

impl CostToGo for Proxy {
    fn name(&self) -> &str {
        "proxy"
    }
    fn rho(&self) -> Option<f64> {
        self.rs.rho()
    }
    fn set_goal(&mut self, goal: &Pose) {
        self.net.set_goal(goal);
        self.rs.set_goal(goal);
    }
    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        if self.scratch.len() < configs.len() {
            self.scratch.resize(configs.len(), 0.0);
        }
        self.net.costs(configs, &mut self.scratch);
        black_box(&self.scratch);
        self.rs.costs(configs, out);
    }
}

/// `C ← A·B` for row-major `A` (`m × k`), `B` (`k × n`), `C` (`m × n`).
#[allow(unsafe_code)]
fn sgemm(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n);
    let (k_, n_) = (k as isize, n as isize);
    // SAFETY: the assertion above proves every element read from `a`, `b` and written to `c`
    // lies inside its slice; `c` is borrowed mutably, so it aliases neither input.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            k_,
            1,
            b.as_ptr(),
            n_,
            1,
            0.0,
            c.as_mut_ptr(),
            n_,
            1,
        );
    }
}

/// The generated MLP `8 → W → W → W → 1` on K rows as plain sgemm calls with ReLU: the
/// matmul work of a step at this machine's kernel speed.
struct Floor {
    k: usize,
    w: usize,
    x: Vec<f32>,
    w1: Vec<f32>,
    w2: Vec<f32>,
    w3: Vec<f32>,
    w4: Vec<f32>,
    ha: Vec<f32>,
    hb: Vec<f32>,
    out: Vec<f32>,
}

impl Floor {
    fn new(k: usize, w: usize) -> Floor {
        let fill = |n: usize, s: f32| {
            (0..n).map(|i| ((i * 7919 % 1000) as f32 / 1000.0 - 0.5) * s).collect()
        };
        let scale = (2.0 / w as f32).sqrt();
        Floor {
            k,
            w,
            x: fill(k * 8, 1.0),
            w1: fill(8 * w, 0.5),
            w2: fill(w * w, scale),
            w3: fill(w * w, scale),
            w4: fill(w, scale),
            ha: vec![0.0; k * w],
            hb: vec![0.0; k * w],
            out: vec![0.0; k],
        }
    }

    /// Floating-point operations of one pass: 2 × generated parameters × K.
    fn flops(&self) -> f64 {
        2.0 * (2 * self.w * self.w + 12 * self.w + 1) as f64 * self.k as f64
    }

    fn run(&mut self) -> f32 {
        let (k, w) = (self.k, self.w);
        let relu = |h: &mut [f32]| h.iter_mut().for_each(|v| *v = v.max(0.0));
        sgemm(k, 8, w, &self.x, &self.w1, &mut self.ha);
        relu(&mut self.ha);
        sgemm(k, w, w, &self.ha, &self.w2, &mut self.hb);
        relu(&mut self.hb);
        sgemm(k, w, w, &self.hb, &self.w3, &mut self.ha);
        relu(&mut self.ha);
        sgemm(k, w, 1, &self.ha, &self.w4, &mut self.out);
        self.out[0]
    }
}

/// Calls per batch so that one batch of `f` takes about 5 ms.
fn batch_size(f: &mut impl FnMut()) -> u32 {
    let t0 = Instant::now();
    let mut calls = 0u32;
    while t0.elapsed() < Duration::from_millis(20) || calls < 3 {
        f();
        calls += 1;
    }
    let per = t0.elapsed() / calls;
    ((Duration::from_millis(5).as_nanos() / per.as_nanos().max(1)) as u32).max(1)
}

/// Median time of one call of `f`, over 31 batches of about 5 ms.
fn median_time(mut f: impl FnMut()) -> Duration {
    let batch = batch_size(&mut f);
    let mut times: Vec<Duration> = (0..31)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..batch {
                f();
            }
            t.elapsed() / batch
        })
        .collect();
    times.sort();
    times[times.len() / 2]
}

/// Times `f` and `g` in alternating batches (41 rounds, so that both see the same load on
/// a shared machine) and returns their median times and the median of the per-round
/// ratios `f / g`.
fn paired(mut f: impl FnMut(), mut g: impl FnMut()) -> (Duration, Duration, f64) {
    let (bf, bg) = (batch_size(&mut f), batch_size(&mut g));
    let time = |h: &mut dyn FnMut(), n: u32| {
        let t = Instant::now();
        for _ in 0..n {
            h();
        }
        t.elapsed() / n
    };
    let mut rounds: Vec<(Duration, Duration)> =
        (0..41).map(|_| (time(&mut f, bf), time(&mut g, bg))).collect();
    let mut ratios: Vec<f64> =
        rounds.iter().map(|(a, b)| a.as_secs_f64() / b.as_secs_f64()).collect();
    ratios.sort_by(f64::total_cmp);
    rounds.sort_by_key(|r| r.0);
    let tf = rounds[rounds.len() / 2].0;
    rounds.sort_by_key(|r| r.1);
    let tg = rounds[rounds.len() / 2].1;
    (tf, tg, ratios[ratios.len() / 2])
}

fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// Where trained models would be: `C2G_MODEL_DIR`, else the adaptive models of the
/// `quick` (W = 128) and `standard` (W = 256) profiles.
fn trained_model_dirs() -> Vec<PathBuf> {
    if let Some(d) = std::env::var_os("C2G_MODEL_DIR") {
        return vec![PathBuf::from(d)];
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../datasets");
    ["quick", "standard"].iter().map(|p| root.join(p).join("models/adaptive")).collect()
}

fn main() {
    let test_mode = std::env::args().any(|a| a == "--test" || a == "--list");
    let mut c = Criterion::default().configure_from_args();
    let boxes5 = problem(BOXES5);
    let open10 = problem(OPEN10);
    let config = PlannerConfig::default();
    let mut table = Vec::new();
    let mut skip_table = Vec::new();

    // The paper's fine lattice (K = 36) and the coarse one the coarse-to-fine search starts
    // on (K = 10).
    let coarse = PlannerConfig::coarse_to_fine(5000);
    let lattices = [("fine", &config), ("coarse", &coarse)];
    for (w, (lattice, lattice_config)) in
        WIDTHS.iter().flat_map(|&w| lattices.iter().map(move |l| (w, *l)))
    {
        let p = &boxes5;
        let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
        let model = untrained(w);
        let mut net = NetworkCost::new(&model, &p.workspace, p.rho).unwrap();
        let params = net.function().generated_params();
        let mut planner = Planner::new(lattice_config.clone(), p.rho).unwrap();
        net.set_goal(&p.goal);
        let k = planner.step(&checker, &mut net, &p.start).unwrap().feasible;
        let candidates: Vec<Pose> = planner
            .controls()
            .iter()
            .map(|u| rs_curves::advance(&p.start, u.curvature, u.length))
            .collect();
        let mut out = vec![0.0; candidates.len()];
        let mut floor = Floor::new(k, w);
        let mut euclid = planner::EuclideanCost::new();
        euclid.set_goal(&p.goal);

        // The fine lattice keeps the group names of the benches before the coarse one existed.
        let tag = if lattice == "fine" { String::new() } else { format!("-{lattice}") };
        let mut g = c.benchmark_group(format!("step/W{w}{tag}/boxes5"));
        g.bench_function("step", |b| {
            b.iter(|| black_box(planner.step(&checker, &mut net, black_box(&p.start))))
        });
        g.bench_function("c2g_only", |b| {
            b.iter(|| net.costs(black_box(&candidates[..k]), &mut out))
        });
        let mut net2 = net.clone();
        net2.set_lanes(2);
        g.bench_function("step_2_lanes", |b| {
            b.iter(|| black_box(planner.step(&checker, &mut net2, black_box(&p.start))))
        });
        g.bench_function("sgemm_floor", |b| b.iter(|| black_box(floor.run())));
        g.bench_function("fk_collision_only", |b| {
            b.iter(|| black_box(planner.step(&checker, &mut euclid, black_box(&p.start))))
        });
        g.finish();

        let mut proxy = Proxy {
            net: NetworkCost::new(&model, &p.workspace, p.rho).unwrap(),
            rs: RsCost::new(p.rho).unwrap(),
            scratch: Vec::new(),
        };
        let mut g = c.benchmark_group(format!("trajectory/W{w}{tag}-proxy"));
        g.sample_size(20);
        g.bench_function("boxes5", |b| {
            b.iter(|| {
                black_box(planner.plan(&checker, &mut proxy, &p.start, &p.goal).map(|t| t.steps))
            })
        });
        g.finish();

        if !test_mode {
            // The step and the sgemm floor in alternating batches: the ratio is what the
            // target is about, and pairing keeps it stable while the machine's load moves.
            let (step, sg, ratio) = paired(
                || {
                    black_box(planner.step(&checker, &mut net, &p.start));
                },
                || {
                    black_box(floor.run());
                },
            );
            // The same step with the dense kernels (no skipping of the activations' zeros):
            // the same costs, bit for bit; the ratio is what skipping saves.
            let mut dense_fn = net.function().clone();
            dense_fn.set_skip_zeros(false);
            let mut dense = NetworkCost::from_function(dense_fn, p.rho);
            let mut planner2 = Planner::new(lattice_config.clone(), p.rho).unwrap();
            let (_, step_dense, skip_ratio) = paired(
                || {
                    black_box(planner.step(&checker, &mut net, &p.start));
                },
                || {
                    black_box(planner2.step(&checker, &mut dense, &p.start));
                },
            );
            let c2g = median_time(|| net.costs(&candidates[..k], &mut out));
            let step2 = median_time(|| {
                black_box(planner.step(&checker, &mut net2, &p.start));
            });
            let fk = median_time(|| {
                black_box(planner.step(&checker, &mut euclid, &p.start));
            });
            let rate = floor.flops() / sg.as_secs_f64();
            // The floor's flops are 2 × params × K by construction, so step / floor is the
            // per-round ratio of the two timings.
            debug_assert!((floor.flops() - 2.0 * params as f64 * k as f64).abs() < 1.0);
            let mut proxy_dense =
                Proxy { net: dense.clone(), rs: RsCost::new(p.rho).unwrap(), scratch: Vec::new() };
            let (traj, traj_dense, traj_ratio) = paired(
                || {
                    black_box(planner.plan(&checker, &mut proxy, &p.start, &p.goal).ok());
                },
                || {
                    black_box(planner2.plan(&checker, &mut proxy_dense, &p.start, &p.goal).ok());
                },
            );
            let desc = planner
                .plan(&checker, &mut proxy, &p.start, &p.goal)
                .map_or_else(|e| e.kind().to_string(), |t| t.summary());
            skip_table.push(format!(
                "| {w} | {lattice} | {k} | {:.1} | {:.1} | {skip_ratio:.2} | {:.2} | {:.2} | {traj_ratio:.2} |",
                micros(step_dense),
                micros(step),
                traj_dense.as_secs_f64() * 1e3,
                traj.as_secs_f64() * 1e3,
            ));
            table.push(format!(
                "| {w} | {lattice} | {k} | {params} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} ({desc}) |",
                micros(step),
                micros(step2),
                micros(c2g),
                micros(fk),
                micros(sg),
                rate / 1e9,
                ratio,
                traj.as_secs_f64() * 1e3,
            ));
        }
    }

    // Whole trajectories with the exact RS oracle (no network).
    let mut traj_rows = Vec::new();
    for p in [&open10, &boxes5] {
        let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
        let mut planner = Planner::new(config.clone(), p.rho).unwrap();
        let mut rs = RsCost::new(p.rho).unwrap();
        c.bench_function(&format!("trajectory/rs/{}", p.name), |b| {
            b.iter(|| {
                black_box(planner.plan(&checker, &mut rs, &p.start, &p.goal).map(|t| t.steps))
            })
        });
        if !test_mode {
            let t = median_time(|| {
                black_box(planner.plan(&checker, &mut rs, &p.start, &p.goal).ok());
            });
            let r = planner.plan(&checker, &mut rs, &p.start, &p.goal);
            let desc = r.map_or_else(|e| e.kind().to_string(), |t| t.summary());
            traj_rows.push(format!("| rs | {} | {:.3} | {desc} |", p.name, t.as_secs_f64() * 1e3));
        }
    }

    // Whole trajectories with each trained model that exists.
    for dir in trained_model_dirs() {
        let model = match Model::load(&dir) {
            Ok(m) => m,
            Err(e) => {
                eprintln!(
                    "no trained model at {} ({e}); network trajectories use the timing proxy",
                    dir.display()
                );
                continue;
            }
        };
        for p in [&open10, &boxes5] {
            let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
            let Ok(net) = NetworkCost::new(&model, &p.workspace, p.rho) else {
                eprintln!("model in {} does not fit {}", dir.display(), p.name);
                continue;
            };
            let w = net.function().width();
            let mut floored = Floored::new(net.clone(), p.rho).unwrap();
            let mut searched = net.clone();
            let mut two_lanes = net.clone();
            two_lanes.set_lanes(2);
            let mut net = net;
            // The best-first search (beyond the paper) from the start, as eval's `+search`.
            let search =
                PlannerConfig { search_expansions: 5000, search_first: true, ..config.clone() };
            // The search on the coarse lattice first, then on the fine one where it fails.
            let mut coarse_net = net.clone();
            let variants: [(&str, &mut dyn CostToGo, PlannerConfig); 5] = [
                ("network", &mut net, config.clone()),
                ("network-2-lanes", &mut two_lanes, config.clone()),
                ("floored", &mut floored, config.clone()),
                ("network+search", &mut searched, search),
                ("network+coarse-to-fine", &mut coarse_net, coarse.clone()),
            ];
            for (name, cost, cfg) in variants {
                let mut planner = Planner::new(cfg, p.rho).unwrap();
                c.bench_function(&format!("trajectory/trained-W{w}-{name}/{}", p.name), |b| {
                    b.iter(|| {
                        black_box(
                            planner.plan(&checker, &mut *cost, &p.start, &p.goal).map(|t| t.steps),
                        )
                    })
                });
                if !test_mode {
                    let t = median_time(|| {
                        black_box(planner.plan(&checker, &mut *cost, &p.start, &p.goal).ok());
                    });
                    let r = planner.plan(&checker, &mut *cost, &p.start, &p.goal);
                    let desc = r.map_or_else(|e| e.kind().to_string(), |t| t.summary());
                    traj_rows.push(format!(
                        "| trained W{w} {name} | {} | {:.3} | {desc} |",
                        p.name,
                        t.as_secs_f64() * 1e3
                    ));
                }
            }
        }
    }
    c.final_summary();

    if !test_mode {
        println!(
            "\nOne step on boxes5 from the start (median µs; floor = 2 × params × K flops at the \
             sgemm rate;\nstep and floor timed in alternating batches, step / floor = median of \
             the per-round ratios):\n"
        );
        println!(
            "| W | lattice | K | generated params | step | step, 2 lanes | c2g only | FK + collision only | sgemm floor | sgemm GFLOP/s | step / floor | proxy trajectory ms (fine: greedy; coarse: coarse-to-fine search) |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &table {
            println!("{r}");
        }
        println!(
            "\nSkipping the activations' zeros (the same costs, bit for bit), each pair timed in \
             alternating batches, median µs and ms, ratio = median of the per-round ratios:\n"
        );
        println!(
            "| W | lattice | K | step, dense | step, skipping | skipping / dense | proxy trajectory ms, dense | skipping | skipping / dense |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        for r in &skip_table {
            println!("{r}");
        }
        println!("\nWhole trajectories (median ms):\n");
        println!("| cost-to-go | problem | ms | result |");
        println!("|---|---|---|---|");
        for r in &traj_rows {
            println!("{r}");
        }
    }
}
