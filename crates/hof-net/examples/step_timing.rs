//! Times training steps on synthetic obstacle-free data (exact Reeds-Shepp costs):
//! `cargo run --release -p hof-net --example step_timing -- WIDTH POINTS PAIRS WORKSPACES STEPS`.
//! Prints seconds per step and pairs per second as `train` measures them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hof_net::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let get = |i: usize, d: usize| args.get(i).copied().unwrap_or(d);
    let (width, points, pairs, wps, steps) =
        (get(0, 256), get(1, 512), get(2, 4096), get(3, 1), get(4, 5));
    let rs = ReedsShepp::new(1.0).unwrap();
    let bounds = world::Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut ws = Vec::new();
    for w in 0..(wps + 1) as u32 {
        let (mut ps, mut cs) = (Vec::new(), Vec::new());
        for _ in 0..pairs {
            let p: [f64; 6] = std::array::from_fn(|k| {
                if k % 3 == 2 {
                    (rng.random::<f64>() * 2.0 - 1.0) * std::f64::consts::PI
                } else {
                    rng.random::<f64>() * 10.0
                }
            });
            cs.push(
                rs.distance(&Pose::new(p[0], p[1], p[2]), &Pose::new(p[3], p[4], p[5])).unwrap(),
            );
            ps.push(p);
        }
        let pts = (0..points).map(|_| [rng.random::<f32>(), rng.random::<f32>()]).collect();
        ws.push(WorkspaceSamples {
            index: w,
            bounds,
            rho: 1.0,
            obstacle_free: true,
            points: pts,
            pairs: ps,
            costs: cs,
            workspace: None,
        });
    }
    let val = MemorySource { name: "val".into(), groups: vec![vec![ws.pop().unwrap()]] };
    let train_src = MemorySource { name: "train".into(), groups: vec![ws] };
    let model = ModelConfig { width, points_per_cloud: points, ..ModelConfig::default() };
    let tc = TrainConfig {
        steps: steps as u64,
        workspaces_per_step: wps,
        pairs_per_workspace: pairs,
        val_every: 1_000_000,
        val_pairs_per_workspace: 64,
        ..TrainConfig::default()
    };
    let dir = std::env::temp_dir().join(format!("hof-net-step-timing-{}", std::process::id()));
    let t0 = std::time::Instant::now();
    let r = train(&model, &tc, &train_src, Some(&val), &dir, &TrainOptions::default(), &mut |p| {
        eprintln!("step {} loss {:.4e} {:.3} s/step", p.step, p.loss, p.seconds_per_step)
    })
    .unwrap();
    println!(
        "W={width} latent={} generated={} head={:.1}M points={points} pairs/ws={pairs} ws/step={wps} threads={}: {:.3} s/step wall, {:.3} CPU-s/step, {:.0} pairs/s (run {:.1} s)",
        model.latent(),
        model.generated_params(),
        (model.latent() * model.generated_params()) as f64 / 1e6,
        rayon::current_num_threads(),
        r.seconds_per_step,
        r.cpu_seconds_per_step,
        r.pairs_per_second,
        t0.elapsed().as_secs_f64()
    );
    std::fs::remove_dir_all(&dir).ok();
}
