//! Suites → runs → export → figures → report on a small configuration, with the model-free
//! planners and an untrained network (so that every code path runs in seconds).

use std::collections::BTreeSet;
use std::sync::Arc;

use eval::*;
use tree_sampler::Budget;
use world::GeneratorConfig;

fn small_config() -> EvalConfig {
    let mut c = EvalConfig {
        free_problems: 3,
        five_obstacle_problems: 2,
        cluttered_workspaces: 2,
        problems_per_workspace: 1,
        hard_problems: 2,
        threads: 2,
        figure_grid: 16,
        figure_trajectories: 2,
        ..EvalConfig::default()
    };
    c.rrt.budget = Budget { time_limit_s: Some(2.0), max_iterations: Some(3000) };
    c.rrt_star.budget = Budget::iterations(300);
    c
}

fn context() -> SuiteContext {
    let mut generator = GeneratorConfig::cluttered();
    generator.count = [3, 5];
    SuiteContext { generator, rho: 1.0, excluded_seeds: BTreeSet::new() }
}

#[test]
fn suites_are_deterministic_valid_and_sized() {
    let cfg = small_config();
    let ctx = context();
    let a = build_suites(&cfg, &ctx).unwrap();
    let b = build_suites(&cfg, &ctx).unwrap();
    assert_eq!(a, b);
    let sizes: Vec<(SuiteKind, usize)> = a.iter().map(|s| (s.kind, s.problems.len())).collect();
    assert_eq!(
        sizes,
        vec![
            (SuiteKind::FreeSpace, 3),
            (SuiteKind::FiveObstacles, 2),
            (SuiteKind::Cluttered, 2),
            (SuiteKind::HardReversed, 2),
            (SuiteKind::HardParallel, 2),
        ]
    );
    for s in &a {
        for p in &s.problems {
            p.problem.validate().unwrap();
            let ck = world::CollisionChecker::new(&p.problem.workspace, p.problem.rho).unwrap();
            assert!(
                ck.pose_free(&p.problem.start) && ck.pose_free(&p.problem.goal),
                "{}",
                p.problem.name
            );
            assert!(p.rs_length >= p.problem.start.distance(&p.problem.goal) - 1e-9);
            let d = p.problem.start.distance(&p.problem.goal);
            let dth =
                rs_curves::normalize_angle(p.problem.goal.theta - p.problem.start.theta).abs();
            match s.kind {
                SuiteKind::HardReversed => {
                    assert!((0.5..1.5).contains(&d) && (dth - std::f64::consts::PI).abs() < 1e-9)
                }
                SuiteKind::HardParallel => assert!((1.0..2.3).contains(&d) && dth < 1e-9),
                _ => assert!(d >= cfg.min_separation_rho),
            }
        }
    }
    // An excluded seed is never used by the cluttered suite.
    let used = a[2].problems[0].workspace_seed.unwrap();
    let ctx2 = SuiteContext { excluded_seeds: BTreeSet::from([used]), ..ctx };
    let c = build_suites(&cfg, &ctx2).unwrap();
    assert!(c[2].problems.iter().all(|p| p.workspace_seed != Some(used)));
}

#[test]
fn the_heuristic_sets_are_drawn_apart_and_leave_the_suites_as_they_were() {
    let plain = small_config();
    let cfg = EvalConfig {
        heuristic_set: HeuristicSet { five_obstacle_problems: 3, cluttered_workspaces: 2 },
        ..small_config()
    };
    assert_eq!(cfg.problem_count(), plain.problem_count() + 3 + 2);
    let ctx = context();
    let (a, b) = (build_suites(&plain, &ctx).unwrap(), build_suites(&cfg, &ctx).unwrap());
    // The suites come first and are the same, bit for bit; the sets follow.
    assert_eq!(b[..a.len()], a[..]);
    let sets: Vec<(SuiteKind, usize)> =
        b[a.len()..].iter().map(|s| (s.kind, s.problems.len())).collect();
    assert_eq!(sets, [(SuiteKind::HeuristicFive, 3), (SuiteKind::HeuristicCluttered, 2)]);
    let of = |kind| b.iter().find(|s| s.kind == kind).unwrap();
    for (set, suite) in [
        (SuiteKind::HeuristicFive, SuiteKind::FiveObstacles),
        (SuiteKind::HeuristicCluttered, SuiteKind::Cluttered),
    ] {
        assert!(set.is_heuristic_set() && !suite.is_heuristic_set());
        for p in &of(set).problems {
            p.problem.validate().unwrap();
            // The set's problems are its own: no start pose, and no workspace seed, of the
            // suite of the same kind.
            for q in &of(suite).problems {
                assert_ne!(p.problem.start, q.problem.start, "{}", p.problem.name);
                if let Some(seed) = p.workspace_seed {
                    assert_ne!(Some(seed), q.workspace_seed, "{}", p.problem.name);
                }
            }
            let same_map = p.problem.workspace == of(suite).problems[0].problem.workspace;
            assert_eq!(same_map, set == SuiteKind::HeuristicFive, "{}", p.problem.name);
        }
    }
    // The set needs the search rows it is for.
    let bad = EvalConfig { search_variant: false, search_weights: Vec::new(), ..cfg.clone() };
    assert!(bad.validate().unwrap_err().to_string().contains("heuristic_set"));
    // Every suite is written by the name its files go under.
    for kind in SuiteKind::ALL {
        assert_eq!(serde_json::to_string(&kind).unwrap(), format!("\"{}\"", kind.as_str()));
    }
    // Written only where it is on, so that profiles without it read and write as before.
    assert!(!ron::to_string(&plain).unwrap().contains("heuristic_set"));
    let text = ron::to_string(&cfg).unwrap();
    assert_eq!(ron::from_str::<EvalConfig>(&text).unwrap(), cfg);
}

#[test]
fn bad_config_is_an_error_naming_the_field() {
    let cfg = EvalConfig { figure_grid: 1, ..EvalConfig::default() };
    let e = build_suites(&cfg, &context()).unwrap_err();
    assert!(e.to_string().contains("figure_grid"), "{e}");
    let cfg = EvalConfig { figure_goals: vec![[1.5, 0.0, 0.0]], ..EvalConfig::default() };
    assert!(cfg.validate().unwrap_err().to_string().contains("figure_goals"));
    let text = "(free_problems: 3, colour: 1)";
    assert!(ron::from_str::<EvalConfig>(text).unwrap_err().to_string().contains("colour"));
}

/// The suites the search weights run on, and the heuristic line is drawn on.
const WEIGHTED: [SuiteKind; 4] = [
    SuiteKind::FiveObstacles,
    SuiteKind::Cluttered,
    SuiteKind::HeuristicFive,
    SuiteKind::HeuristicCluttered,
];

fn untrained_model(dir: &std::path::Path) -> NamedModel {
    let cfg = hof_net::ModelConfig {
        width: 16,
        point_layers: vec![16, 16],
        global_layers: vec![],
        pool_layers: vec![],
        points_per_cloud: 32,
        ..hof_net::ModelConfig::default()
    };
    hof_net::Model::init(&cfg, 3).unwrap().save(dir).unwrap();
    NamedModel {
        label: "adaptive".into(),
        trained_on: TrainedOn::Adaptive,
        lower_bound_head: false,
        model: Arc::new(HofModel::load(dir).unwrap()),
    }
}

#[test]
fn a_small_evaluation_runs_exports_and_reports() {
    let tmp = crate::tmp("eval");
    let cfg = EvalConfig {
        heuristic_set: HeuristicSet { five_obstacle_problems: 2, cluttered_workspaces: 1 },
        ..small_config()
    };
    let ctx = context();
    let suites = build_suites(&cfg, &ctx).unwrap();
    let search = planner::PlannerConfig {
        search_expansions: 2000,
        search_first: true,
        ..planner::PlannerConfig::default()
    };
    let entry = |label: &str, cost| PlannerEntry {
        label: label.into(),
        cost,
        planner: search.clone(),
        suites: vec![SuiteKind::FiveObstacles, SuiteKind::Cluttered],
    };
    let cfg = EvalConfig {
        variants: vec![
            entry("c2g-classical+search", EntryCost::Classical),
            entry("c2g-max+search", EntryCost::MaxClassical(TrainedOn::Adaptive)),
        ],
        search_weights: vec![2.0],
        ..cfg
    };
    let model = untrained_model(&tmp.0.join("model"));
    let lineup = Lineup::new(vec![model], planner::PlannerConfig::default(), &cfg);
    // The weight's rows follow the profile's variants, with the `+search` rows' settings but
    // for the weight, on the suites with obstacles the weights run on.
    let added: Vec<(&str, EntryCost)> =
        lineup.variants.iter().skip(2).map(|v| (v.label.as_str(), v.cost)).collect();
    assert_eq!(
        added,
        [
            ("c2g-adaptive+search@2", EntryCost::Network(TrainedOn::Adaptive)),
            ("c2g-oracle+search@2", EntryCost::Oracle)
        ]
    );
    for v in lineup.variants.iter().skip(2) {
        let want = planner::PlannerConfig {
            search_expansions: cfg.search_expansions,
            search_first: cfg.search_first,
            search_weight: 2.0,
            ..planner::PlannerConfig::default()
        };
        assert_eq!(v.planner, want, "{}", v.label);
        assert_eq!(v.suites, WEIGHTED);
    }
    // On the heuristic sets only the two searches (at every weight) and the straight curve
    // run.
    for kind in [SuiteKind::HeuristicFive, SuiteKind::HeuristicCluttered] {
        let labels: Vec<String> =
            lineup.planners_for(kind, &cfg).iter().map(|k| lineup.label(k)).collect();
        let want = [
            "c2g-adaptive+search",
            ORACLE_SEARCH_LABEL,
            "c2g-adaptive+search@2",
            "c2g-oracle+search@2",
            "RS",
        ];
        assert_eq!(labels, want, "{kind:?}");
    }
    let (out, full) = evaluate("test", 1.0, suites, &lineup, &cfg, &|_, _| {}).unwrap();

    // Hybrid A* records its expansions and its per-goal precompute; the classical heuristic
    // as a c2g cost records its grid as setup and its goal's set-up as precompute.
    for r in full.iter().filter(|r| r.planner == HYBRID_LABEL) {
        assert!(r.precompute_s.is_some_and(|t| t > 0.0), "{r:?}");
        assert_eq!(r.expansions.is_some(), r.result.success, "{r:?}");
        assert_eq!(r.setup_s, 0.0);
    }
    for label in ["c2g-classical+search", "c2g-max+search"] {
        let runs: Vec<&RunRecord> = full.iter().filter(|r| r.planner == label).collect();
        assert_eq!(runs.len(), 4, "{label}: one per five-obstacle and cluttered problem");
        for r in &runs {
            assert!(r.setup_s > 0.0 && r.precompute_s.is_some(), "{r:?}");
            assert_eq!(r.expansions.is_some(), r.result.success, "{r:?}");
        }
    }
    let solved = full.iter().filter(|r| r.planner == "c2g-classical+search" && r.result.success);
    assert!(solved.count() >= 2, "the classical heuristic guides the search home");
    // Every c2g row is set against Hybrid A* on every suite, on the problems both solved.
    let versus = versus_hybrid(&out);
    assert!(versus.iter().all(|v| !v.suite.is_heuristic_set()), "no Hybrid A* on the sets");
    for s in out.summaries.iter().filter(|s| !s.kind.is_heuristic_set()) {
        let rows: Vec<&VersusRow> = versus.iter().filter(|v| v.suite == s.kind).collect();
        assert!(rows.iter().any(|v| v.planner == "c2g-adaptive+coarse"), "{:?}", s.kind);
        for v in rows {
            assert!(v.both <= v.successes.min(v.hybrid_successes), "{v:?}");
            assert_eq!(v.length_ratio.is_some(), v.both > 0, "{v:?}");
            assert!(v.first_query_median_s >= v.time_median_s, "{v:?}");
        }
    }
    let five: Vec<&str> = versus
        .iter()
        .filter(|v| v.suite == SuiteKind::FiveObstacles)
        .map(|v| v.planner.as_str())
        .collect();
    assert!(five.contains(&"c2g-classical+search") && five.contains(&"c2g-max+search"), "{five:?}");
    // The network's search is set against the oracle's, paired, on the suites with obstacles.
    let heuristic = heuristic_versus_oracle(&out);
    let suites: Vec<SuiteKind> = heuristic.iter().map(|h| h.suite).collect();
    assert_eq!(suites, WEIGHTED);
    // On the sets the oracle's search is the length reference, RRT* not being run there.
    for kind in [SuiteKind::HeuristicFive, SuiteKind::HeuristicCluttered] {
        assert_eq!(reference_label(kind), ORACLE_SEARCH_LABEL);
        let summary = out.summaries.iter().find(|s| s.kind == kind).unwrap();
        assert_eq!(summary.reference, ORACLE_SEARCH_LABEL, "{kind:?}");
        let oracle = summary.planners.iter().find(|p| p.planner == ORACLE_SEARCH_LABEL).unwrap();
        assert_eq!(oracle.length_ratio.is_some(), oracle.successes > 0, "{oracle:?}");
        assert!(oracle.length_ratio.is_none_or(|r| (r - 1.0).abs() < 1e-12), "{oracle:?}");
    }
    for h in &heuristic {
        let of = |label: &str| -> Vec<&RunRecord> {
            full.iter().filter(|r| r.suite == h.suite && r.planner == label).collect()
        };
        let blocked = of("RS").iter().filter(|r| !r.result.success).count();
        assert_eq!(h.searched, blocked, "{h:?}");
        assert_eq!(h.speedup_searched.is_some(), blocked > 0, "{h:?}");
        let (ours, theirs) = (of("c2g-adaptive+search"), of(ORACLE_SEARCH_LABEL));
        let (mut a, mut b, mut both) = (0.0, 0.0, 0);
        let (mut shorter, mut longer, mut ratios, mut pairs) = (0, 0, Vec::new(), Vec::new());
        for r in &ours {
            let o = theirs.iter().find(|o| o.problem == r.problem).unwrap();
            if let (true, true, Some(x), Some(y)) =
                (r.result.success, o.result.success, r.result.length, o.result.length)
            {
                (a, b, both) = (a + x, b + y, both + 1);
                shorter += usize::from(x + LENGTH_TIE_M < y);
                longer += usize::from(x > y + LENGTH_TIE_M);
                ratios.push(x / y);
                pairs.push((x, y));
            }
        }
        assert_eq!(h.both, both, "{h:?}");
        let want = (both > 0).then(|| a / b);
        assert_eq!(h.length_ratio.map(f64::to_bits), want.map(f64::to_bits), "{h:?}");
        assert_eq!((h.shorter, h.longer), (shorter, longer), "{h:?}");
        // A resample's ratio of totals is a mean of the problems' own ratios, so the
        // interval lies within them.
        let want = ratio_interval(&pairs, BOOTSTRAP_RESAMPLES, 0.95, INTERVAL_SEED);
        assert_eq!(h.length_interval, want, "{h:?}");
        assert_eq!(h.length_interval.is_some(), both > 0, "{h:?}");
        if let Some([lo, hi]) = h.length_interval {
            let min = ratios.iter().copied().fold(f64::INFINITY, f64::min);
            let max = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert!(min - 1e-12 <= lo && lo <= hi && hi <= max + 1e-12, "{h:?} {ratios:?}");
        }
        let summary = out.summaries.iter().find(|s| s.kind == h.suite).unwrap();
        let median = |label: &str| {
            summary.planners.iter().find(|p| p.planner == label).unwrap().time_median_s.unwrap()
        };
        let speedup = median(ORACLE_SEARCH_LABEL) / median("c2g-adaptive+search");
        assert_eq!(h.speedup_median, Some(speedup), "{h:?}");
    }

    // The searches at each of `search_weights` are set beside the profile's weight, on the
    // problems that all of them solved, and no network weight is said to beat an oracle
    // weight it does not beat on both length and median time.
    let sweep = weight_sweep(&out);
    assert!(versus.iter().all(|v| !v.planner.contains('@')), "{versus:?}");
    for kind in WEIGHTED {
        let rows: Vec<&WeightRow> = sweep.iter().filter(|r| r.suite == kind).collect();
        let labels: Vec<&str> = rows.iter().map(|r| r.planner.as_str()).collect();
        assert_eq!(
            labels,
            [
                "c2g-adaptive+search",
                ORACLE_SEARCH_LABEL,
                "c2g-adaptive+search@2",
                "c2g-oracle+search@2"
            ],
            "{kind:?}"
        );
        let solved = |label: &str, i: usize| {
            full.iter()
                .find(|r| r.suite == kind && r.problem == i && r.planner == label)
                .and_then(|r| r.result.success.then_some(r.result.length).flatten())
        };
        let problems = out.suites.iter().find(|s| s.kind == kind).unwrap().problems.len();
        let common: Vec<usize> =
            (0..problems).filter(|&i| labels.iter().all(|l| solved(l, i).is_some())).collect();
        for r in &rows {
            assert_eq!(r.common, common.len(), "{r:?}");
            let total: f64 = common.iter().map(|&i| solved(&r.planner, i).unwrap()).sum();
            assert_eq!(r.length.to_bits(), total.to_bits(), "{r:?}");
            assert_eq!(r.weight, if r.planner.ends_with("@2") { 2.0 } else { 1.5 });
            // The median where there is something to search: over this row's runs on the
            // problems whose straight RS curve is blocked, and none where none is.
            let blocked: Vec<usize> = full
                .iter()
                .filter(|x| x.suite == kind && x.planner == "RS" && !x.result.success)
                .map(|x| x.problem)
                .collect();
            let times: Vec<f64> = full
                .iter()
                .filter(|x| x.suite == kind && x.planner == r.planner)
                .filter(|x| blocked.contains(&x.problem))
                .map(|x| x.result.planning_time_s)
                .collect();
            let want = (!times.is_empty()).then(|| quantile(&times, 0.5));
            assert_eq!(r.time_median_searched_s, want, "{r:?}");
            // Exactly the network rows that beat it on all three counts.
            let beats = |n: &&&WeightRow| {
                !n.oracle
                    && n.successes >= r.successes
                    && n.length <= r.length
                    && n.time_median_s.unwrap() < r.time_median_s.unwrap()
            };
            let want: Vec<&str> = if r.oracle {
                rows.iter().filter(beats).map(|n| n.planner.as_str()).collect()
            } else {
                Vec::new()
            };
            assert_eq!(r.dominated_by, want, "{r:?}");
            for n in &r.dominated_by {
                let n = rows.iter().find(|x| &x.planner == n).unwrap();
                assert!(r.oracle && !n.oracle && n.length <= r.length, "{r:?} {n:?}");
                assert!(n.successes >= r.successes && r.common > 0, "{r:?} {n:?}");
                assert!(n.time_median_s.unwrap() < r.time_median_s.unwrap(), "{r:?} {n:?}");
            }
        }
    }

    // Some problem of the small suites needs a search, so the searched medians are there.
    assert!(sweep.iter().any(|r| r.time_median_searched_s.is_some()), "{sweep:?}");
    let suites: Vec<SuiteKind> = sweep.iter().map(|r| r.suite).collect();
    assert!(suites.iter().all(|k| WEIGHTED.contains(k)));
    // A network weight that solves everything, shorter and faster than every row, beats
    // every oracle weight; where no problem was solved by every row, none is beaten.
    let mut doctored = out.clone();
    let fast = "c2g-adaptive+search@2";
    for r in doctored.records.iter_mut().filter(|r| r.suite == SuiteKind::Cluttered) {
        r.result.success = true;
        let length = r.result.length.unwrap_or(10.0);
        r.result.length = Some(if r.planner == fast { 0.5 } else { length.max(1.0) });
    }
    for s in doctored.summaries.iter_mut().filter(|s| s.kind == SuiteKind::Cluttered) {
        for p in s.planners.iter_mut() {
            p.successes = p.runs;
            if p.planner == fast {
                p.time_median_s = Some(1e-12);
            }
        }
    }
    let rows = weight_sweep(&doctored);
    let oracles: Vec<&WeightRow> =
        rows.iter().filter(|r| r.suite == SuiteKind::Cluttered && r.oracle).collect();
    assert_eq!(oracles.len(), 2, "{rows:?}");
    for r in &oracles {
        assert!(r.common > 0 && r.dominated_by.contains(&fast.to_string()), "{r:?}");
    }
    for r in doctored.records.iter_mut().filter(|r| r.planner == ORACLE_SEARCH_LABEL) {
        r.result.success = false;
    }
    for r in weight_sweep(&doctored).iter().filter(|r| r.suite == SuiteKind::Cluttered) {
        assert!(r.common == 0 && r.dominated_by.is_empty() && r.length_ratio.is_none(), "{r:?}");
    }

    // The oracle planner is exact in free space; RS is optimal there by definition.
    let free = out.summaries.iter().find(|s| s.kind == SuiteKind::FreeSpace).unwrap();
    let oracle = free.planners.iter().find(|p| p.planner == "c2g-oracle").unwrap();
    assert_eq!(oracle.successes, oracle.runs);
    assert!(oracle.length_ratio.unwrap() < 1.05, "{oracle:?}");
    // Every planner ran on every problem of every suite it belongs to.
    for s in &out.suites {
        let kinds = lineup.planners_for(s.kind, &cfg);
        let n = full.iter().filter(|r| r.suite == s.kind).count();
        assert_eq!(n, kinds.len() * s.problems.len(), "{:?}", s.kind);
    }
    // Successful results are collision-free paths from start to goal.
    for r in full.iter().filter(|r| r.result.success) {
        let s = out.suites.iter().find(|s| s.kind == r.suite).unwrap();
        let p = &s.problems[r.problem].problem;
        let (first, last) =
            (r.result.waypoints.first().unwrap(), r.result.waypoints.last().unwrap());
        assert!(
            (first[0] - p.start.x).hypot(first[1] - p.start.y) < 1e-6,
            "{} {}",
            r.planner,
            p.name
        );
        assert!((last[0] - p.goal.x).hypot(last[1] - p.goal.y) < 0.11, "{} {}", r.planner, p.name);
        assert!(r.result.length.unwrap() >= s.problems[r.problem].rs_length - 1e-6);
    }

    // Export: one problem file per problem, one result per run, all parseable.
    let dir = tmp.0.join("eval");
    let files = write_eval(&out, &full, &dir).unwrap();
    assert_eq!(
        files.len(),
        out.suites.iter().map(|s| s.problems.len()).sum::<usize>() + full.len() + 1
    );
    let p0 = &out.suites[0].problems[0].problem;
    let text =
        std::fs::read_to_string(dir.join("problems/free_space").join(format!("{}.json", p0.name)))
            .unwrap();
    assert_eq!(&world::Problem::from_json_str(&text).unwrap(), p0);
    let text = std::fs::read_to_string(
        dir.join("results/free_space").join(format!("{}.rrt_star.json", p0.name)),
    )
    .unwrap();
    world::PlanResult::from_json_str(&text).unwrap();
    assert_eq!(read_eval(&dir).unwrap(), out);

    // Figures and report.
    let report_dir = tmp.0.join("report");
    let hist = vec![
        ("uniform".to_string(), vec![1.0, 1.5, 2.0, 3.0], vec![10.0, 2.0, 1.0]),
        ("adaptive".to_string(), vec![1.0, 1.5, 2.0, 3.0], vec![5.0, 4.0, 3.0]),
    ];
    let figs = draw_figures(
        &out,
        &FigureInputs { models: &lineup.models, histograms: &hist },
        &figures_dir(&report_dir),
    )
    .unwrap();
    let ids: Vec<&str> = figs.iter().map(|f| f.id.as_str()).collect();
    for want in [
        "fig5_ratio_histograms",
        "fig6_c2g_free",
        "fig7_c2g_cluttered",
        "fig8_traj_free",
        "fig9_traj_five",
        "fig10_traj_cluttered",
        "fig11_length",
        "fig12_time",
        "front_search_weights",
    ] {
        assert!(ids.contains(&want), "{want} missing from {ids:?}");
    }
    let ctx = ReportContext {
        profile_text: "(name: \"test\")".into(),
        figures: figs,
        ..ReportContext::default()
    };
    let (md, summary) = write_report(&out, &ctx, &report_dir).unwrap();
    let md = std::fs::read_to_string(md).unwrap();
    for needle in [
        "Table I",
        "Table II",
        "Table III",
        "Table IV a",
        "fig6_c2g_free.png",
        "c2g-adaptive",
        "RRT*",
        "## c2g against Hybrid A*",
        "c2g-classical+search",
        "expansions / solved",
        "## The heuristic across search weights",
        "| cluttered | RS oracle | 2 |",
        "| heuristic_cluttered | RS oracle | 2 |",
        "## Heuristic set a — ",
        "## Heuristic set b — ",
    ] {
        assert!(md.contains(needle), "report lacks {needle}");
    }
    assert!(!md.contains("NaN") && !md.contains("inf "), "non-finite number in the report");
    let summary: ReportSummary =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    assert!(!summary.headlines.is_empty());
    // Each suite's length ratio against the oracle comes with its interval and counts.
    for suite in ["five obstacles", "cluttered", "heuristic five obstacles", "heuristic cluttered"]
    {
        let rows: Vec<&str> = summary
            .headlines
            .iter()
            .map(|h| h.what.as_str())
            .filter(|w| w.starts_with(&format!("{suite}: ")))
            .collect();
        for needle in [
            "95 % bootstrap interval",
            "interval's high end",
            "is shorter than",
            "longer by over 1 mm",
        ] {
            assert!(
                rows.iter().any(|w| w.contains(needle)),
                "{suite}: no headline with {needle:?}: {rows:?}"
            );
        }
    }
    for s in &summary.suites {
        for p in &s.planners {
            assert!(p.success_rate.is_finite() && p.time_median_s.unwrap().is_finite());
        }
    }
}

#[test]
fn bench_rows_are_finite_and_positive() {
    let tmp = crate::tmp("bench");
    let m = untrained_model(&tmp.0.join("model"));
    let cfg = BenchConfig { pairs: 200, repeats: 1, batch: 16, rrt_star_s: 0.05, seed: 2 };
    let rows = run_benches(&cfg, &context(), &[("untrained".into(), m.model.as_ref())]).unwrap();
    assert!(rows.len() >= 9, "{rows:?}");
    for r in &rows {
        assert!(r.value.is_finite() && r.value > 0.0, "{r:?}");
    }
    let table = bench_table(&rows);
    assert!(table.contains("RS length only") && table.contains("network cost-to-go (untrained)"));
}

#[test]
fn runs_are_the_same_on_one_and_two_threads_apart_from_times() {
    let tmp = crate::tmp("threads");
    let mut cfg = small_config();
    cfg.rrt.budget = Budget::iterations(3000);
    let ctx = context();
    let lineup = Lineup {
        models: vec![untrained_model(&tmp.0.join("model"))],
        planner: planner::PlannerConfig::default(),
        variants: Vec::new(),
    };
    let run = |threads: usize| {
        let cfg = EvalConfig { threads, ..cfg.clone() };
        let suites = build_suites(&cfg, &ctx).unwrap();
        let (_, mut full) = evaluate("test", 1.0, suites, &lineup, &cfg, &|_, _| {}).unwrap();
        for r in &mut full {
            r.result.planning_time_s = 0.0;
            r.setup_s = 0.0;
            r.precompute_s = r.precompute_s.map(|_| 0.0);
            // How many timing runs fit the budget is a matter of time too.
            r.timing_runs = None;
        }
        full
    };
    assert_eq!(run(1), run(2));
}

/// A model that makes each run's network alone, as the runner did before it batched them:
/// the trait's default `prepare`.
struct OneByOne(HofModel);

impl CostModel for OneByOne {
    fn instantiate(
        &self,
        workspace: &world::Workspace,
        rho: f64,
    ) -> Result<Box<dyn planner::CostToGo + Send>, EvalError> {
        self.0.instantiate(workspace, rho)
    }
}

#[test]
fn batched_networks_give_the_runs_of_networks_made_one_by_one() {
    let tmp = crate::tmp("batched");
    let mut cfg = small_config();
    cfg.rrt.budget = Budget::iterations(3000);
    cfg.floored_variant = true;
    let ctx = context();
    let batched = untrained_model(&tmp.0.join("model"));
    let alone = NamedModel {
        model: Arc::new(OneByOne(HofModel::load(&tmp.0.join("model")).unwrap())),
        ..batched.clone()
    };
    let run = |m: NamedModel| {
        let lineup = Lineup {
            models: vec![m],
            planner: planner::PlannerConfig::default(),
            variants: Vec::new(),
        };
        let suites = build_suites(&cfg, &ctx).unwrap();
        let (_, mut full) = evaluate("test", 1.0, suites, &lineup, &cfg, &|_, _| {}).unwrap();
        let mut networks = 0;
        for r in &mut full {
            networks += usize::from(r.setup_s > 0.0 && r.planner.starts_with("c2g-adaptive"));
            r.result.planning_time_s = 0.0;
            r.setup_s = 0.0;
            r.precompute_s = r.precompute_s.map(|_| 0.0);
            // How many timing runs fit the budget is a matter of time too.
            r.timing_runs = None;
        }
        (full, networks)
    };
    let (a, na) = run(batched);
    let (b, nb) = run(alone);
    // Every network run counted a setup, and some workspaces had several of them.
    assert!(na > 0 && na == nb, "{na} vs {nb}");
    assert!(a.iter().filter(|r| r.planner == "c2g-adaptive+floor").count() > 0);
    assert_eq!(a, b);
}
