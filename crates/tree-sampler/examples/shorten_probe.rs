//! How much [`Shorten`] lowers the labels of one cluttered workspace: the same pairs
//! generated with and without it, by bin of the tree cost / RS, and the time each took.
//!
//! ```sh
//! cargo run --release -p tree-sampler --example shorten_probe -- 0.5 2 32 4
//! ```
//!
//! Arguments: `spacing_rho rounds max_waypoints workspace_seed` (`world`'s cluttered
//! generator), with `quick`'s sampler settings otherwise.
#![allow(clippy::unwrap_used, missing_docs)]

use tree_sampler::{GenConfig, Shorten, generate_samples};
fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    if a.len() != 4 {
        eprintln!("usage: shorten_probe <spacing_rho> <rounds> <max_waypoints> <workspace seed>");
        std::process::exit(2);
    }
    let ws = world::GeneratorConfig::cluttered().generate(a[3] as u64).unwrap();
    let base =
        GenConfig { trees: 3, pairs: 10000, alpha: 1.5, shortcut: true, ..GenConfig::default() };
    let t0 = std::time::Instant::now();
    let old = generate_samples(&base, &ws, 1.0, 7).unwrap();
    let t1 = t0.elapsed();
    let cfg = GenConfig {
        shorten: Some(Shorten {
            spacing_rho: a[0],
            rounds: a[1] as usize,
            max_waypoints: a[2] as usize,
        }),
        ..base
    };
    let t0 = std::time::Instant::now();
    let new = generate_samples(&cfg, &ws, 1.0, 7).unwrap();
    let t2 = t0.elapsed();
    let rs = rs_curves::ReedsShepp::new(1.0).unwrap();
    let mut bins = [(0usize, 0.0f64, 0usize); 4];
    let mut gains = Vec::new();
    for (o, n) in old.adaptive.iter().zip(&new.adaptive) {
        assert_eq!(o.s, n.s);
        let d = rs.distance(&o.s, &o.t).unwrap();
        let r = o.cost / d;
        let b = if r < 1.02 {
            0
        } else if r < 1.1 {
            1
        } else if r < 1.3 {
            2
        } else {
            3
        };
        bins[b].0 += 1;
        bins[b].1 += n.cost / o.cost;
        if n.cost / d >= 1.1 {
            bins[b].2 += 1;
        }
        if r >= 1.1 {
            gains.push(n.cost / o.cost);
        }
    }
    gains.sort_by(f64::total_cmp);
    println!("time old {:?} new {:?}; shortened {}", t1, t2, new.stats.sampler.costs_shortened);
    for (i, b) in bins.iter().enumerate() {
        println!(
            "bin {i}: {} pairs, mean new/old {:.4}, still >=1.1: {}",
            b.0,
            b.1 / b.0.max(1) as f64,
            b.2
        );
    }
    println!("median new/old on >=1.1: {:.4}", gains.get(gains.len() / 2).copied().unwrap_or(1.0));
}
