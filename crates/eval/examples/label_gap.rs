//! How far the dataset's tree costs sit above a better path, by cost / RS bin, and what that
//! does to a model's detour-capture figures.
//!
//! ```sh
//! cargo run --release -p eval --example label_gap -- \
//!     datasets/quick/validation/adaptive datasets/quick/models/adaptive 40
//! ```
//!
//! For up to N held-out pairs per workspace in each bin of cost / RS(s, t) ≥ 1.02 (the only
//! pairs whose cost is a tree branch: every other pair is costed by its collision-free RS
//! curve), it plans the pair with Hybrid A* without penalties (every metre costs a metre,
//! in either gear), keeps the shorter of the tree cost and Hybrid A*'s length as a better
//! upper bound on the true cost, and prints, per bin: the median gap of the tree cost
//! above it, and the median relative errors of RS and of the model against both labels.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use hof_net::Model;
use planner::{HybridAStar, HybridAStarConfig};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};
use world::CollisionChecker;

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (data, model, per) = match args.as_slice() {
        [_, d, m, n] => (d.clone(), m.clone(), n.parse::<usize>().expect("N")),
        _ => {
            eprintln!("usage: label_gap <validation dataset> <model folder> <pairs per bin>");
            std::process::exit(2);
        }
    };
    let ds = dataset_io::Dataset::open(&data).expect("dataset");
    let model = Model::load(std::path::Path::new(&model)).expect("model");
    let edges = [1.02, 1.1, 1.3, 2.0, f64::INFINITY];
    // Per bin: (tree gap, RS err vs tree, RS err vs best, model err vs tree, model vs best).
    let mut rows: Vec<Vec<[f64; 5]>> = vec![Vec::new(); edges.len() - 1];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let config = HybridAStarConfig {
        reverse_penalty: 1.0,
        gear_change_penalty_rho: 0.0,
        steering_penalty: 0.0,
        steering_change_penalty_rho: 0.0,
        step_length_rho: 0.25,
        heading_bins: 72,
        time_limit_s: 2.0,
        ..HybridAStarConfig::default()
    };
    for index in ds.workspaces() {
        let w = ds.read_workspace(index).expect("workspace");
        let rho = w.entry.rho;
        let rs = ReedsShepp::new(rho).unwrap();
        let checker = CollisionChecker::new(&w.entry.workspace, rho).unwrap();
        let mut f = model.function(&w.entry.workspace, rho).expect("function");
        let mut hybrid = HybridAStar::new(config.clone(), rho).unwrap();
        let mut heuristic = planner::ClassicalHeuristic::new(
            &w.entry.workspace,
            rho,
            &planner::HeuristicConfig::default(),
        )
        .unwrap();
        let mut order: Vec<usize> = (0..w.pairs.len()).collect();
        order.shuffle(&mut rng);
        let mut taken = vec![0usize; rows.len()];
        for i in order {
            let p = w.pairs[i];
            let (s, t) = (Pose::new(p[0], p[1], p[2]), Pose::new(p[3], p[4], p[5]));
            let cost = w.costs[i];
            let d = rs.distance(&s, &t).unwrap();
            if d < 1e-6 {
                continue;
            }
            let ratio = cost / d;
            let Some(bin) = edges.windows(2).position(|e| ratio >= e[0] && ratio < e[1]) else {
                continue;
            };
            if taken[bin] >= per {
                continue;
            }
            taken[bin] += 1;
            let better = match hybrid.plan(&checker, &mut heuristic, &s, &t) {
                Ok(traj) => traj.length().min(cost),
                Err(_) => cost,
            };
            f.set_goal(&t);
            let mut out = [0.0];
            f.costs(&[s], &mut out);
            let pred = out[0];
            rows[bin].push([
                (cost - better) / better,
                (d - cost).abs() / cost,
                (d - better).abs() / better,
                (pred - cost).abs() / cost,
                (pred - better).abs() / better,
            ]);
        }
    }
    println!(
        "| cost / RS | pairs | tree cost above best | RS err (tree) | RS err (best) | model err (tree) | model err (best) | ratio (tree) | ratio (best) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut all: Vec<[f64; 5]> = Vec::new();
    let print = |name: String, r: &[[f64; 5]]| {
        let m = |k: usize| median(r.iter().map(|x| x[k]).collect());
        println!(
            "| {name} | {} | {:.2} % | {:.2} % | {:.2} % | {:.2} % | {:.2} % | {:.3} | {:.3} |",
            r.len(),
            100.0 * m(0),
            100.0 * m(1),
            100.0 * m(2),
            100.0 * m(3),
            100.0 * m(4),
            m(3) / m(1),
            m(4) / m(2)
        );
    };
    for (b, r) in rows.iter().enumerate() {
        print(format!("{}–{}", edges[b], edges[b + 1]), r);
        if edges[b] >= 1.1 {
            all.extend_from_slice(r);
        }
    }
    // Every bin contributes up to N pairs per workspace, so "together" weighs the bins
    // equally, unlike detour capture, which weighs them by their pair counts.
    print("≥ 1.1, together (bins equally)".into(), &all);
}
