//! Integration tests of tree-sampler: planners on the boxes5 reference problem, config
//! validation, two-phase tree invariants, and the dataset invariants of both samplers.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use rs_curves::{Pose, ReedsShepp};
use tree_sampler::{
    Budget, GenConfig, Neighbours, RatioBasis, Rrt, RrtConfig, RrtStar, RrtStarConfig, SampleKind,
    TreeError, build_trees, check_triplet, generate_samples, ratio_histogram,
};
use world::{CollisionChecker, GeneratorConfig, Problem, Workspace};

fn boxes5() -> Problem {
    Problem::from_json_str(world::BOXES5_JSON).unwrap()
}

/// A small generation config that keeps each test to a fraction of a second.
fn small_gen() -> GenConfig {
    GenConfig {
        trees: 2,
        phase1_samples: 80,
        phase2_iterations: 3_000,
        phase2_min_iterations: 1_000,
        pairs: 3_000,
        ..GenConfig::default()
    }
}

/// The RS length taken in both directions (they agree in exact arithmetic; rs-curves can
/// miss the optimal word in one direction on rare near pairs).
fn rs_len(rs: &ReedsShepp, a: &Pose, b: &Pose) -> f64 {
    rs.distance(a, b).unwrap().min(rs.distance(b, a).unwrap())
}

fn cluttered(seed: u64) -> Workspace {
    GeneratorConfig::cluttered().generate(seed).unwrap()
}

/// Checks a solution: it starts and ends where asked, every edge is collision-free and the
/// length is at least the free-space optimum.
fn check_solution(p: &Problem, checker: &CollisionChecker, s: &tree_sampler::Solution) {
    let rs = ReedsShepp::new(p.rho).unwrap();
    assert_eq!(s.poses.first(), Some(&p.start));
    assert_eq!(s.poses.last(), Some(&p.goal));
    assert_eq!(s.edges.len() + 1, s.poses.len());
    for (edge, from) in s.edges.iter().zip(&s.poses) {
        assert!(checker.path_free(from, edge));
    }
    let sum: f64 = s.edges.iter().map(|e| e.length()).sum();
    assert!((sum - s.length()).abs() < 1e-9);
    assert!(s.length() >= rs.distance(&p.start, &p.goal).unwrap() - 1e-9);
    let w = s.waypoints(0.05);
    assert!(w.windows(2).all(|w| w[0].distance(&w[1]) <= 0.05 + 1e-9));
    let end = w.last().unwrap();
    assert!(end.distance(&p.goal) < 1e-6);
}

#[test]
fn rrt_solves_boxes5_deterministically() {
    let p = boxes5();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let cfg = RrtConfig { budget: Budget::iterations(50_000), ..RrtConfig::default() };
    let rrt = Rrt::new(cfg, &checker).unwrap();
    for seed in [1, 2, 3] {
        let a = rrt.plan(&p.start, &p.goal, seed).unwrap();
        let s = a.solution.as_ref().expect("RRT finds boxes5 within 50,000 iterations");
        check_solution(&p, &checker, s);
        assert_eq!(a.history.len(), 1, "classic RRT stops at its first solution");
        let b = rrt.plan(&p.start, &p.goal, seed).unwrap();
        assert_eq!((a.iterations, a.vertices), (b.iterations, b.vertices));
        assert_eq!(s.length(), b.solution.unwrap().length());
    }
}

#[test]
fn rrt_star_improves_and_is_deterministic() {
    let p = boxes5();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    for neighbours in
        [Neighbours::default(), Neighbours::k_nearest_default(), Neighbours::Radius { gamma: 6.0 }]
    {
        let cfg = RrtStarConfig {
            budget: Budget::iterations(4_000),
            neighbours,
            ..RrtStarConfig::default()
        };
        let star = RrtStar::new(cfg, &checker).unwrap();
        let a = star.plan(&p.start, &p.goal, 9).unwrap();
        let s = a.solution.as_ref().expect("RRT* finds boxes5 in 4,000 iterations");
        check_solution(&p, &checker, s);
        assert!(a.rewires > 0);
        assert!(a.history.windows(2).all(|w| w[1].cost < w[0].cost && w[1].time_s >= w[0].time_s));
        let last = a.history.last().unwrap().cost;
        assert!((last - s.length()).abs() < 1e-6, "history {last} vs solution {}", s.length());
        assert!(a.cost_at(f64::INFINITY) == Some(last));
        let b = star.plan(&p.start, &p.goal, 9).unwrap();
        assert_eq!(s.length(), b.solution.unwrap().length());
        assert_eq!(a.vertices, b.vertices);
    }
}

#[test]
fn planners_reject_bad_queries_and_configs() {
    let p = boxes5();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let rrt = Rrt::new(RrtConfig::default(), &checker).unwrap();
    let inside_box = Pose::new(2.5, 4.0, 0.0);
    let err = rrt.plan(&inside_box, &p.goal, 0).unwrap_err();
    assert!(matches!(err, TreeError::PoseNotFree { which: "start", .. }), "{err}");
    let err = rrt.plan(&p.start, &inside_box, 0).unwrap_err();
    assert!(matches!(err, TreeError::PoseNotFree { which: "goal", .. }), "{err}");

    let cases: Vec<(RrtStarConfig, &str)> = vec![
        (RrtStarConfig { max_extension: 0.0, ..Default::default() }, "max_extension"),
        (RrtStarConfig { goal_bias: 1.5, ..Default::default() }, "goal_bias"),
        (
            RrtStarConfig { goal_connect_radius: f64::NAN, ..Default::default() },
            "goal_connect_radius",
        ),
        (
            RrtStarConfig {
                neighbours: Neighbours::KNearest { k_rrt: -1.0 },
                ..Default::default()
            },
            "neighbours.k_rrt",
        ),
        (
            RrtStarConfig {
                budget: Budget { time_limit_s: None, max_iterations: None },
                ..Default::default()
            },
            "budget",
        ),
        (
            RrtStarConfig { budget: Budget::iterations(0), ..Default::default() },
            "budget.max_iterations",
        ),
        (
            RrtStarConfig { budget: Budget::seconds(-1.0), ..Default::default() },
            "budget.time_limit_s",
        ),
    ];
    for (cfg, field) in cases {
        match RrtStar::new(cfg, &checker) {
            Err(TreeError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidConfig, got {:?}", other.map(|_| ())),
        }
    }
}

#[test]
fn gen_config_rejects_impossible_values() {
    let cases: Vec<(GenConfig, &str)> = vec![
        (GenConfig { alpha: 0.0, ..GenConfig::default() }, "alpha"),
        (GenConfig { alpha: -1.5, ..GenConfig::default() }, "alpha"),
        (GenConfig { pairs: 0, ..GenConfig::default() }, "pairs"),
        (GenConfig { phase2_iterations: 10, ..GenConfig::default() }, "phase2_min_iterations"),
        (GenConfig { trees: 0, ..GenConfig::default() }, "trees"),
        (GenConfig { coverage_target: 1.2, ..GenConfig::default() }, "coverage_target"),
        (GenConfig { cross_fraction: -0.1, ..GenConfig::default() }, "cross_fraction"),
        (GenConfig { pool_factor: 0.5, ..GenConfig::default() }, "pool_factor"),
        (
            GenConfig { histogram_bins: vec![1.0, 1.0, 2.0], ..GenConfig::default() },
            "histogram_bins",
        ),
        (
            GenConfig { phase1_spacing_rho: f64::INFINITY, ..GenConfig::default() },
            "phase1_spacing_rho",
        ),
    ];
    let ws = cluttered(1);
    for (cfg, field) in cases {
        match cfg.validate() {
            Err(TreeError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidConfig, got {other:?}"),
        }
        assert!(generate_samples(&cfg, &ws, 1.0, 0).is_err());
    }
    assert!(GenConfig::default().validate().is_ok());
    // Unknown fields are errors; missing ones take their defaults.
    let err = serde_json::from_str::<GenConfig>(r#"{"alpha": 1.5, "alhpa": 2}"#).unwrap_err();
    assert!(err.to_string().contains("alhpa"), "{err}");
    let cfg: GenConfig = serde_json::from_str(r#"{"pairs": 10}"#).unwrap();
    assert_eq!(cfg, GenConfig { pairs: 10, ..GenConfig::default() });
}

#[test]
fn two_phase_trees_hold_their_invariants() {
    let ws = cluttered(4);
    let rho = 1.0;
    let trees = build_trees(&small_gen(), &ws, rho, 21).unwrap();
    assert_eq!(trees.len(), 2);
    assert!(trees.iter().all(|t| t.branch_shortcuts == 0));
    assert_tree_invariants(&trees, &ws, rho);
}

#[test]
fn branch_shortcuts_only_lower_costs_and_keep_the_invariants() {
    let ws = cluttered(4);
    let rho = 1.0;
    let plain = build_trees(&small_gen(), &ws, rho, 21).unwrap();
    let cfg = GenConfig { branch_shortcut_levels: 6, ..small_gen() };
    let cut = build_trees(&cfg, &ws, rho, 21).unwrap();
    assert_tree_invariants(&cut, &ws, rho);
    assert_eq!(plain.len(), cut.len());
    let (mut lower, mut total) = (0, 0);
    for (a, b) in plain.iter().zip(&cut) {
        // The pass runs after growth: same vertices, only parents and costs may change.
        assert_eq!(a.tree.poses(), b.tree.poses());
        assert!(b.branch_shortcuts > 0);
        for v in 0..a.tree.len() {
            assert!(b.tree.cost(v) <= a.tree.cost(v) + 1e-9, "vertex {v}");
            lower += usize::from(b.tree.cost(v) < 0.99 * a.tree.cost(v));
            total += 1;
        }
    }
    assert!(lower > total / 20, "{lower} of {total} vertices at least 1 % cheaper");
    // Deterministic, and off by default.
    let again = build_trees(&cfg, &ws, rho, 21).unwrap();
    for (b, c) in cut.iter().zip(&again) {
        let costs = |t: &tree_sampler::TwoPhaseTree| {
            (0..t.tree.len()).map(|v| t.tree.cost(v).to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(costs(b), costs(c));
    }
    assert_eq!(GenConfig::default().branch_shortcut_levels, 0);
}

/// Every vertex is free; costs sum the edges; a phase-2 edge is the shortest RS path between
/// its ends and collision-free; phase-1 branches are the free-space optimum and never move.
fn assert_tree_invariants(trees: &[tree_sampler::TwoPhaseTree], ws: &Workspace, rho: f64) {
    let rs = ReedsShepp::new(rho).unwrap();
    let checker = CollisionChecker::new(ws, rho).unwrap();
    for t in trees {
        let tree = &t.tree;
        assert!(t.phase1_vertices > 1 && tree.len() > t.phase1_vertices);
        assert!(t.coverage > 0.3, "coverage {}", t.coverage);
        for v in 1..tree.len() {
            let p = tree.pose(v).unwrap();
            let parent = tree.parent(v).unwrap();
            let q = tree.pose(parent).unwrap();
            assert!(checker.pose_free(&p));
            assert!((tree.cost(v) - tree.cost(parent) - tree.edge_length(v)).abs() < 1e-9);
            if v >= t.phase1_vertices {
                // Phase 2: the edge is the shortest RS path between its ends, checked whole.
                let path = rs.shortest_path(&q, &p).unwrap();
                assert!((tree.edge_length(v) - path.length()).abs() < 1e-9);
                assert!(checker.path_free(&q, &path));
            } else {
                // Phase 1: the edge is a piece of an optimal curve, as long as the RS path
                // between its ends, and the cost is the free-space RS length from the root.
                let d = rs_len(&rs, &q, &p);
                assert!(
                    (tree.edge_length(v) - d).abs() < 1e-6,
                    "edge {v}: {} vs {d}",
                    tree.edge_length(v)
                );
                assert!((tree.cost(v) - rs_len(&rs, &tree.root(), &p)).abs() < 1e-6);
                assert!(parent < t.phase1_vertices, "phase-1 vertices are never rewired");
            }
        }
        // Branch sums: the cost difference of an ancestor pair is the sum of the edge
        // lengths between them (each an RS length, above), and at least their RS length.
        for v in (1..tree.len()).step_by(37) {
            let branch = tree.branch(v);
            assert_eq!(branch.first(), Some(&0));
            assert_eq!(branch.last(), Some(&v));
            let mid = branch[branch.len() / 2];
            let sum: f64 =
                branch.iter().skip(branch.len() / 2 + 1).map(|&u| tree.edge_length(u)).sum();
            let diff = tree.cost(v) - tree.cost(mid);
            assert!((diff - sum).abs() < 1e-9);
            let (a, b) = (tree.pose(mid).unwrap(), tree.pose(v).unwrap());
            assert!(diff >= rs_len(&rs, &a, &b) - 1e-9);
        }
    }
}

#[test]
fn samples_satisfy_the_dataset_invariants() {
    let ws = cluttered(2);
    let rho = 1.0;
    let rs = ReedsShepp::new(rho).unwrap();
    let checker = CollisionChecker::new(&ws, rho).unwrap();
    let cfg = small_gen();
    let out = generate_samples(&cfg, &ws, rho, 5).unwrap();
    assert_eq!(out.adaptive.len(), cfg.pairs);
    assert_eq!(out.uniform.len(), cfg.pairs);
    for t in out.adaptive.iter().chain(&out.uniform) {
        check_triplet(&rs, &checker, t).unwrap();
        assert!(t.ratio() >= 1.0 - 1e-9);
        if t.kind == SampleKind::CrossVertex {
            assert!(t.euclidean() <= cfg.alpha * rho + 1e-12);
            // The cost is the RS length, and an RS curve of that length is collision-free.
            assert!((t.cost - rs_len(&rs, &t.s, &t.t)).abs() < 1e-9);
            let forward = rs.shortest_path(&t.s, &t.t).unwrap();
            let backward = rs.shortest_path(&t.t, &t.s).unwrap().reversed();
            assert!(
                [forward, backward]
                    .iter()
                    .any(|p| (p.length() - t.cost).abs() < 1e-9 && checker.path_free(&t.s, p))
            );
        }
    }
    let cross = out.adaptive.iter().filter(|t| t.kind == SampleKind::CrossVertex).count();
    assert_eq!(
        cross + out.stats.cross_shortfall,
        (cfg.pairs as f64 * cfg.cross_fraction).round() as usize
    );
    assert!(out.uniform.iter().all(|t| t.kind == SampleKind::SameBranch));
    assert!(
        out.stats.sampler.cross_collisions > 0,
        "some cross-vertex curves collide and are dropped"
    );

    // Adaptive resampling flattens the ratio histogram.
    let hu = ratio_histogram(&out.uniform, &cfg.histogram_bins);
    let ha = ratio_histogram(&out.adaptive, &cfg.histogram_bins);
    assert_eq!((hu.total(), ha.total()), (cfg.pairs as u64, cfg.pairs as u64));
    assert!(
        ha.peak_to_mean() < 0.5 * hu.peak_to_mean(),
        "adaptive {} vs uniform {}",
        ha.peak_to_mean(),
        hu.peak_to_mean()
    );
    assert!(ha.to_csv().lines().count() == cfg.histogram_bins.len() + 2);
}

#[test]
fn check_triplet_catches_broken_invariants() {
    let p = boxes5();
    let rs = ReedsShepp::new(p.rho).unwrap();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let (s, t) = (Pose::new(1.0, 1.0, 0.0), Pose::new(1.0, 1.5, 0.0));
    let d = rs.distance(&s, &t).unwrap();
    let ok = tree_sampler::Triplet { s, t, cost: d, kind: SampleKind::CrossVertex };
    check_triplet(&rs, &checker, &ok).unwrap();
    let bad = [
        tree_sampler::Triplet { cost: d - 1e-6, ..ok },
        tree_sampler::Triplet { cost: f64::NAN, ..ok },
        tree_sampler::Triplet { t: Pose::new(2.5, 4.0, 0.0), cost: 100.0, ..ok },
        tree_sampler::Triplet { s: Pose { x: f64::NAN, y: 0.0, theta: 0.0 }, ..ok },
    ];
    for b in bad {
        assert!(
            matches!(check_triplet(&rs, &checker, &b), Err(TreeError::InvalidTriplet { .. })),
            "{b:?}"
        );
    }
}

#[test]
fn generation_is_deterministic_across_threads() {
    let ws = cluttered(3);
    let cfg =
        GenConfig { pairs: 500, phase2_iterations: 1_500, phase2_min_iterations: 0, ..small_gen() };
    let a = generate_samples(&cfg, &ws, 1.0, 77).unwrap();
    let (cfg2, ws2) = (cfg.clone(), ws.clone());
    let b =
        std::thread::spawn(move || generate_samples(&cfg2, &ws2, 1.0, 77).unwrap()).join().unwrap();
    assert_eq!(a.adaptive, b.adaptive);
    assert_eq!(a.uniform, b.uniform);
    assert_eq!(a.stats, b.stats);
    let c = generate_samples(&cfg, &ws, 1.0, 78).unwrap();
    assert_ne!(a.adaptive, c.adaptive);
}

#[test]
fn shortcut_lowers_same_branch_costs_to_free_rs_curves_only() {
    let ws = cluttered(4);
    let rho = 1.0;
    let rs = ReedsShepp::new(rho).unwrap();
    let checker = CollisionChecker::new(&ws, rho).unwrap();
    let plain = generate_samples(&small_gen(), &ws, rho, 9).unwrap();
    let cut = generate_samples(&GenConfig { shortcut: true, ..small_gen() }, &ws, rho, 9).unwrap();
    assert_eq!(plain.stats.sampler.costs_shortcut, 0);
    // The uniform draw picks its whole pool in the same order either way, so the pairs
    // line up and only the costs may differ.
    assert_eq!(plain.uniform.len(), cut.uniform.len());
    let mut lowered = 0;
    for (a, b) in plain.uniform.iter().zip(&cut.uniform) {
        assert_eq!((a.s, a.t, a.kind), (b.s, b.t, b.kind));
        let d = rs_len(&rs, &b.s, &b.t);
        assert!(b.cost <= a.cost && b.cost >= d - 1e-9, "{a:?} → {b:?}, RS {d}");
        if b.cost < a.cost {
            lowered += 1;
            assert!((b.cost - d).abs() < 1e-9);
            let fwd = rs.shortest_path(&b.s, &b.t).unwrap();
            let bwd = rs.shortest_path(&b.t, &b.s).unwrap();
            assert!(checker.path_free(&b.s, &fwd) || checker.path_free(&b.t, &bwd));
        }
    }
    assert!(lowered > 0 && lowered as u64 <= cut.stats.sampler.costs_shortcut);
    // Some pairs keep their tree cost: their RS curve hits an obstacle.
    assert!(cut.uniform.iter().any(|t| t.cost > rs_len(&rs, &t.s, &t.t) + 1e-6));
}

#[test]
fn weighing_by_the_rs_ratio_picks_more_detours_and_leaves_the_uniform_set_alone() {
    let ws = cluttered(4);
    let rho = 1.0;
    let rs = ReedsShepp::new(rho).unwrap();
    // As the profiles draw them: same-branch pairs with a free RS curve cost its length.
    let base = GenConfig { shortcut: true, ..small_gen() };
    let euclid = generate_samples(&base, &ws, rho, 9).unwrap();
    let by_rs = GenConfig { weigh_by: RatioBasis::ReedsShepp, ..base.clone() };
    let detour = generate_samples(&by_rs, &ws, rho, 9).unwrap();
    // The uniform draw never looks at a ratio: the same pairs, bit for bit.
    assert_eq!(euclid.uniform, detour.uniform);
    let share = |ts: &[tree_sampler::Triplet], above: f64| {
        ts.iter().filter(|t| t.rs_ratio(&rs) >= above).count() as f64 / ts.len() as f64
    };
    for above in [1.1, 1.3] {
        let (e, d) = (share(&euclid.adaptive, above), share(&detour.adaptive, above));
        assert!(d > 1.3 * e, "cost / RS >= {above}: {d} by RS against {e} by Euclid");
    }
    // It is a lower bound's ratio: never below 1 on a valid triplet.
    assert!(detour.adaptive.iter().all(|t| t.rs_ratio(&rs) >= 1.0));
    // The default keeps it out of a serialised config, so old fingerprints stay.
    let json = serde_json::to_string(&base).unwrap();
    assert!(!json.contains("weigh_by"), "{json}");
    assert!(serde_json::to_string(&by_rs).unwrap().contains(r#""weigh_by":"ReedsShepp""#));
}

#[test]
fn shortening_lowers_only_detour_costs_and_keeps_them_above_rs() {
    let ws = cluttered(4);
    let rho = 1.0;
    let rs = ReedsShepp::new(rho).unwrap();
    let checker = CollisionChecker::new(&ws, rho).unwrap();
    let base = GenConfig { shortcut: true, ..small_gen() };
    let shorten = Some(tree_sampler::Shorten { spacing_rho: 0.5, rounds: 2, max_waypoints: 32 });
    let cfg = GenConfig { shorten, ..base.clone() };
    let plain = generate_samples(&base, &ws, rho, 9).unwrap();
    let short = generate_samples(&cfg, &ws, rho, 9).unwrap();
    assert_eq!(plain.stats.sampler.costs_shortened, 0);
    // The draws and the picks use the tree costs either way: the pairs line up.
    let (mut lowered, mut detours, mut gain) = (0, 0, 0.0);
    for (a, b) in
        plain.adaptive.iter().zip(&short.adaptive).chain(plain.uniform.iter().zip(&short.uniform))
    {
        assert_eq!((a.s, a.t, a.kind), (b.s, b.t, b.kind));
        check_triplet(&rs, &checker, b).unwrap();
        let d = rs_len(&rs, &b.s, &b.t);
        assert!(b.cost <= a.cost, "{a:?} → {b:?}");
        if a.cost <= d * (1.0 + 1e-9) {
            // Exact costs stay as they are.
            assert_eq!(a.cost.to_bits(), b.cost.to_bits());
        } else if a.cost > 1.1 * d {
            detours += 1;
            gain += b.cost / a.cost;
        }
        lowered += usize::from(b.cost < a.cost);
    }
    assert_eq!(lowered as u64, short.stats.sampler.costs_shortened);
    // Most detour labels come down, by several per cent on average.
    assert!(
        detours > 50 && gain / f64::from(detours) < 0.97,
        "{detours} pairs, mean {}",
        gain / f64::from(detours)
    );
    // Off by default; a bad setting is refused by name.
    assert_eq!(GenConfig::default().shorten, None);
    let bad = GenConfig {
        shorten: Some(tree_sampler::Shorten { spacing_rho: 0.0, rounds: 2, max_waypoints: 32 }),
        ..base
    };
    assert!(
        matches!(bad.validate(), Err(TreeError::InvalidConfig { field, .. }) if field == "shorten.spacing_rho")
    );
}

#[test]
fn a_tree_that_covers_too_little_is_grown_again_from_another_root() {
    let ws = cluttered(2);
    let once = GenConfig { reroot_tries: 0, ..small_gen() };
    // An unreachable threshold: every slot tries all its roots and keeps the best.
    let always = GenConfig { reroot_below: 1.0, reroot_tries: 2, ..small_gen() };
    let a = build_trees(&once, &ws, 1.0, 3).unwrap();
    let b = build_trees(&always, &ws, 1.0, 3).unwrap();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.roots_tried, y.roots_tried), (1, 3));
        // The first root is the same draw, so the kept tree covers at least as much.
        assert!(y.coverage >= x.coverage);
    }
    let s = generate_samples(&always, &ws, 1.0, 3).unwrap();
    assert_eq!(s.stats.rerooted, s.stats.trees);
    // The default threshold leaves an ordinary workspace's trees alone.
    let d = generate_samples(&small_gen(), &ws, 1.0, 3).unwrap();
    assert_eq!(d.stats.rerooted, 0);
    assert!(GenConfig { reroot_below: 1.5, ..small_gen() }.validate().is_err());
}
