//! Criterion benchmarks of Hybrid A* on boxes5: the whole query with its precompute (the
//! collision checker, the heuristic's obstacle grid and its per-goal Dijkstra, then the
//! search), with the goal's Dijkstra deferred (the default) and complete, the search alone
//! with the heuristic already set for the goal, and the two parts of the precompute on their
//! own.
//!
//! `cargo bench -p planner --bench hybrid` (add `-- --measurement-time 2` for a short run).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::Criterion;
use planner::{ClassicalHeuristic, CostToGo, HeuristicConfig, HybridAStar, HybridAStarConfig};
use rs_curves::Pose;
use world::{CollisionChecker, Problem};

const BOXES5: &str = world::BOXES5_JSON;

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let p: Problem = serde_json::from_str(BOXES5).unwrap();
    let config = HybridAStarConfig::default();
    let mut planner = HybridAStar::new(config.clone(), p.rho).unwrap();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    // The complete Dijkstra, so that `precompute_s` times it.
    let complete = HeuristicConfig { deferred: false, ..HeuristicConfig::default() };
    let mut heuristic = ClassicalHeuristic::new(&p.workspace, p.rho, &complete).unwrap();
    let t = planner.plan(&checker, &mut heuristic, &p.start, &p.goal).unwrap();
    let stats = planner.stats();
    println!(
        "boxes5: {} ({} nodes, {} shots, {} gear switches); grid {:?} built in {:.3} ms, \
         Dijkstra {:.3} ms",
        t.summary(),
        stats.nodes,
        stats.shots,
        t.gear_switches(),
        heuristic.cells(),
        heuristic.build_s() * 1e3,
        heuristic.precompute_s() * 1e3,
    );

    let mut g = c.benchmark_group("hybrid_astar/boxes5");
    g.bench_function("with_precompute", |b| {
        b.iter(|| black_box(planner.plan_problem(&p).map(|t| t.length())))
    });
    let mut eager = HybridAStar::new(
        HybridAStarConfig { heuristic: complete.clone(), ..config.clone() },
        p.rho,
    )
    .unwrap();
    g.bench_function("with_precompute_complete_dijkstra", |b| {
        b.iter(|| black_box(eager.plan_problem(&p).map(|t| t.length())))
    });
    g.bench_function("without_precompute", |b| {
        b.iter(|| {
            black_box(planner.plan(&checker, &mut heuristic, &p.start, &p.goal).map(|t| t.length()))
        })
    });
    g.finish();

    let mut g = c.benchmark_group("classical_heuristic/boxes5");
    g.bench_function("obstacle_grid", |b| {
        b.iter(|| {
            black_box(ClassicalHeuristic::new(&p.workspace, p.rho, &complete).map(|h| h.cells()))
        })
    });
    // Two goals in different cells in turn, so that every `set_goal` runs the Dijkstra.
    let goals = [p.goal, Pose::new(p.goal.x - 0.5, p.goal.y, p.goal.theta)];
    let mut k = 0;
    g.bench_function("dijkstra", |b| {
        b.iter(|| {
            k ^= 1;
            heuristic.set_goal(&goals[k]);
            black_box(heuristic.precompute_s())
        })
    });
    g.finish();
    c.final_summary();
}
