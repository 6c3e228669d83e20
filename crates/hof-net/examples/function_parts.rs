//! Where `Model::function`'s time goes for one workspace (the point cloud, the holonomic
//! grid, the collision checker, the whole call) and what a new goal costs (its distance
//! field by the bucket queue and by the binary heap it replaced), each as the median of
//! many runs on boxes5.
//! `cargo run --release -p hof-net --example function_parts -- WIDTH [GeodesicBlocked|Geodesic]`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use hof_net::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(mut f: impl FnMut(), runs: usize) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let w: usize = args.first().map_or(128, |a| a.parse().unwrap());
    let blocked = args.get(1).is_none_or(|a| a == "GeodesicBlocked");
    let p: world::Problem = serde_json::from_str(world::BOXES5_JSON).unwrap();
    let ws = &p.workspace;
    let (point_layers, global_layers) = if w == 128 {
        (vec![64, 64, 128], vec![128, 128])
    } else {
        (vec![128, 128, 256], vec![256, 256, 256])
    };
    let inputs = if blocked {
        Inputs::GeodesicBlocked { resolution: 0.25 }
    } else {
        Inputs::Geodesic { resolution: 0.25 }
    };
    let cfg = ModelConfig {
        width: w,
        point_layers,
        global_layers,
        points_per_cloud: 512,
        head: HeadKind::LowerBound,
        inputs,
        ..ModelConfig::default()
    };
    let model = Model::init(&cfg, 7).unwrap();
    let runs = 200;
    let cloud = median(
        || {
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.cloud_seed);
            std::hint::black_box(ws.point_cloud(512, &mut rng));
        },
        runs,
    );
    let grid = median(|| drop(std::hint::black_box(world::HolonomicGrid::new(ws, 0.25))), runs);
    let checker =
        median(|| drop(std::hint::black_box(world::CollisionChecker::new(ws, 1.0))), runs);
    let whole = median(|| drop(std::hint::black_box(model.function(ws, 1.0).unwrap())), runs);
    let mut f = model.function(ws, 1.0).unwrap();
    let goals = [p.goal, p.start];
    let mut k = 0;
    let mut out = [0.0];
    let goal = median(
        || {
            k += 1;
            f.set_goal(&goals[k % 2]);
            f.costs(std::slice::from_ref(&p.start), &mut out);
        },
        runs,
    );
    let grid_only = world::HolonomicGrid::new(ws, 0.25).unwrap();
    let mut field = grid_only.empty_field();
    // The two goals in turn, so that no field is computed twice for the same goal.
    type FieldFn = fn(&world::HolonomicGrid, [f64; 2], &mut world::DistanceField);
    let mut time_field = |fill: FieldFn| {
        median(
            || {
                k += 1;
                let g = goals[k % 2];
                fill(&grid_only, [g.x, g.y], &mut field);
            },
            runs,
        )
    };
    let dijkstra = time_field(world::HolonomicGrid::field_into);
    let heap = time_field(world::HolonomicGrid::field_with_heap);
    println!(
        "set_goal + one cost {:.3} ms, of which the distance field {:.3} ms (binary heap: {:.3} ms)",
        goal * 1e3,
        dijkstra * 1e3,
        heap * 1e3
    );
    let threads = rayon::current_num_threads();
    println!(
        "W {w} {inputs:?}, {threads} threads, medians of {runs}: cloud {:.3} ms, grid {:.3} ms, \
         checker {:.3} ms, Model::function {:.3} ms",
        cloud * 1e3,
        grid * 1e3,
        checker * 1e3,
        whole * 1e3
    );
}
