//! `cargo xtask plan`: the command line around the planner (search on request, a folder of
//! problems, planner settings from a file). The planner's own robustness tests are in
//! `crates/planner/tests/it/robustness.rs`.

#[test]
fn plan_command_searches_on_request() {
    // `cargo xtask plan --planner c2g --cost rs` on boxes5: the greedy descent as driven
    // (`shortcut_checks: 0` from `--config`) reaches the goal along the walls; `--search N`
    // plans with the best-first search instead and prints a shorter, successful result; a
    // search without budget is refused by clap. With the default shortcut pass the greedy
    // path comes out about as short as the search's.
    let file = crate::root().join("crates/world/data/boxes5.json");
    let dir = crate::TempDir::new("plan-search");
    let driven = dir.path().join("driven.ron");
    std::fs::write(&driven, "(shortcut_checks: 0)").unwrap();
    let driven = driven.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut c = crate::xtask(1);
        c.args(["plan", "--planner", "c2g", "--cost", "rs", "--problem"]).arg(&file).args(extra);
        let out = crate::ok(c);
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["success"], true, "{out}");
        (v["planner"].as_str().unwrap().to_string(), v["length"].as_f64().unwrap())
    };
    let (greedy_name, greedy) = run(&["--config", driven]);
    let (search_name, search) = run(&["--search", "3000", "--config", driven]);
    let (_, fallback) = run(&["--search", "3000", "--search-fallback", "--config", driven]);
    assert_eq!((greedy_name.as_str(), search_name.as_str()), ("c2g_rs", "c2g_rs+search"));
    assert!(search < 0.8 * greedy, "search {search} vs greedy {greedy}");
    let (_, shortened) = run(&[]);
    assert!(shortened < 1.01 * search, "shortened {shortened} vs search {search}");
    // The greedy descent succeeds here, so the fallback never runs.
    assert_eq!(fallback.to_bits(), greedy.to_bits());
    let mut c = crate::xtask(1);
    c.args(["plan", "--planner", "c2g", "--cost", "rs", "--search-fallback", "--problem"])
        .arg(&file);
    assert!(!crate::output(c).status.success());
}

/// `cargo xtask plan --problem DIR`: one JSON line per problem file, in name order, and
/// the summary on stderr; an empty folder and `--seeds` with a folder are errors.
#[test]
fn plan_solves_every_problem_of_a_folder() {
    let dir = crate::TempDir::new("plan-folder");
    let data = crate::root().join("crates/world/data");
    for name in ["open10.json", "boxes5.json"] {
        std::fs::copy(data.join(name), dir.path().join(name)).unwrap();
    }
    std::fs::write(dir.path().join("notes.txt"), "not a problem").unwrap();
    let mut c = crate::xtask(1);
    c.args(["plan", "--planner", "c2g", "--cost", "rs", "--problem"]).arg(dir.path());
    let out = crate::output(c);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let names: Vec<&str> = lines.iter().filter_map(|v| v["problem"].as_str()).collect();
    assert_eq!(names, ["boxes5", "open10"]);
    assert!(lines.iter().all(|v| v["success"] == true));
    assert!(String::from_utf8_lossy(&out.stderr).contains("2/2 solved"));

    let mut c = crate::xtask(1);
    c.args(["plan", "--planner", "c2g", "--cost", "rs", "--seeds", "3", "--problem"])
        .arg(dir.path());
    let out = crate::output(c);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--seeds takes one problem file"));

    let empty = crate::TempDir::new("plan-empty");
    let mut c = crate::xtask(1);
    c.args(["plan", "--planner", "c2g", "--cost", "rs", "--problem"]).arg(empty.path());
    let out = crate::output(c);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no .json or .ron problem files"));
}

#[test]
fn plan_reads_planner_settings_from_a_file_and_names_what_is_wrong_in_it() {
    // The shipped coarse-to-fine file is the library's preset.
    let file = crate::root().join("docs/examples/coarse_to_fine.ron");
    let text = std::fs::read_to_string(&file).unwrap();
    let shipped: planner::PlannerConfig = ron::from_str(&text).unwrap();
    assert_eq!(shipped, planner::PlannerConfig::coarse_to_fine(5000));

    let boxes5 = crate::root().join("crates/world/data/boxes5.json");
    let run = |config: &std::path::Path| {
        let mut c = crate::xtask(1);
        c.args(["plan", "--planner", "c2g", "--cost", "rs", "--problem"]).arg(&boxes5);
        c.arg("--config").arg(config);
        crate::output(c)
    };
    let out = run(&file);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["success"], true);
    assert_eq!(v["planner"], "c2g_rs+search+fallback");
    // It drove lattice steps before its Reeds-Shepp finish.
    assert!(v["iterations"].as_u64().is_some_and(|n| n > 0), "{v}");

    let dir = crate::TempDir::new("plan-config");

    // `--step` reaches the fallback too: in a pocket no 1ρ arc leaves, the fine search plans,
    // and its waypoints are 0.1 m apart, not the file's default 0.05 m.
    let pocket = dir.path().join("pocket.json");
    std::fs::write(
        &pocket,
        r#"{"name": "pocket", "rho": 1.0, "start": [5, 5, 0], "goal": [5, 9, 1.5707963267948966],
            "workspace": {"name": "pocket", "bounds": [0, 10, 0, 10], "robot": {"type": "point"},
              "obstacles": [{"type": "box", "min": [5.45, 3.0], "max": [6.5, 7.0]},
                            {"type": "box", "min": [3.5, 3.0], "max": [4.55, 7.0]}]}}"#,
    )
    .unwrap();
    let mut c = crate::xtask(1);
    c.args(["plan", "--planner", "c2g", "--cost", "rs", "--step", "0.1", "--problem"]).arg(&pocket);
    c.arg("--config").arg(&file);
    let out = crate::output(c);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["success"], true, "{v}");
    let w: Vec<[f64; 3]> = serde_json::from_value(v["waypoints"].clone()).unwrap();
    let gaps: Vec<f64> =
        w.windows(2).map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1])).collect();
    let longest = gaps.iter().copied().fold(0.0, f64::max);
    assert!(longest > 0.07 && longest <= 0.1 + 1e-9, "waypoint gaps up to {longest}");
    for (name, text, expected) in [
        ("unknown.ron", "(nope: 1)", "nope"),
        (
            "weight.ron",
            "(fallback: Some((search_weight: 0.5)))",
            "fallback 1 of the planner config",
        ),
        ("broken.json", "{\"curvature_levels\": ", "planner config"),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = run(&path);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}");
        assert!(err.contains(expected), "{name}: {err}");
    }
    let out = run(&dir.path().join("missing.ron"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reading planner config"));
}

/// `cargo xtask plan --planner hybrid-astar --config FILE` reads Hybrid A*'s settings: its
/// heuristic's Dijkstra deferred or complete gives the same path, the shortcut pass off
/// another, and a c2g planner's field is refused by name.
#[test]
fn plan_reads_hybrid_astar_settings_from_a_file() {
    let boxes5 = crate::root().join("crates/world/data/boxes5.json");
    let dir = crate::TempDir::new("plan-hybrid-config");
    let run = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let mut c = crate::xtask(1);
        c.args(["plan", "--planner", "hybrid-astar", "--problem"]).arg(&boxes5);
        c.arg("--config").arg(&path);
        crate::output(c)
    };
    let waypoints = |out: &std::process::Output| {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["success"], true, "{v}");
        (v["length"].as_f64().unwrap(), v["waypoints"].as_array().unwrap().len())
    };
    let deferred = waypoints(&run("deferred.ron", "(heuristic: (deferred: true))"));
    let complete = waypoints(&run("complete.ron", "(heuristic: (deferred: false))"));
    assert_eq!(deferred, complete);
    let driven = waypoints(&run("driven.ron", "(shortcut_checks: 0)"));
    assert!(driven.0 > complete.0 + 1e-6, "as driven {driven:?}, shortened {complete:?}");
    let out = run("c2g.ron", "(search_weight: 2.0)");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("search_weight"));
}

/// `cargo xtask plan --problem DIR --cost network`: the folder's workspaces get their
/// functions from one pass over the head (`Model::functions`), and every problem's result
/// is the same, bit for bit apart from its planning time, as planning that problem's file
/// alone, which generates its one workspace's function (`Model::function`).
#[test]
fn a_folder_plans_with_batched_networks_exactly_as_its_files_one_by_one() {
    let dir = crate::TempDir::new("plan-folder-network");
    let problems = dir.path().join("problems");
    std::fs::create_dir_all(&problems).unwrap();
    let data = crate::root().join("crates/world/data");
    for name in ["open10.json", "boxes5.json"] {
        std::fs::copy(data.join(name), problems.join(name)).unwrap();
    }
    // The same workspace twice (one function serves both), with another start.
    let boxes5 = std::fs::read_to_string(data.join("boxes5.json")).unwrap();
    let mut again: serde_json::Value = serde_json::from_str(&boxes5).unwrap();
    again["name"] = "boxes5b".into();
    again["start"] = serde_json::json!([1.5, 8.5, 0.0]);
    std::fs::write(problems.join("boxes5b.json"), again.to_string()).unwrap();
    let cfg = hof_net::ModelConfig {
        width: 16,
        point_layers: vec![16, 32],
        global_layers: vec![32],
        points_per_cloud: 64,
        inputs: hof_net::Inputs::Geodesic { resolution: 0.5 },
        ..hof_net::ModelConfig::default()
    };
    let model = dir.path().join("model");
    hof_net::Model::init(&cfg, 5).unwrap().save(&model).unwrap();
    let plan = |problem: &std::path::Path, cost: &str| {
        let mut c = crate::xtask(1);
        c.args(["plan", "--planner", "c2g", "--cost", cost, "--model"]).arg(&model);
        c.arg("--problem").arg(problem).env("RUST_LOG", "info");
        let out = crate::output(c);
        let log = without_colours(&String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "{log}");
        let lines = String::from_utf8_lossy(&out.stdout).lines().map(without_time).collect();
        (lines, log)
    };
    for cost in ["network", "floored"] {
        let (folder, log): (Vec<String>, _) = plan(&problems, cost);
        // One batch: two distinct workspaces for the three problems.
        assert!(log.contains("in one pass over the head"), "{log}");
        assert!(log.contains("workspaces=2 problems=3"), "{log}");
        let names = ["boxes5.json", "boxes5b.json", "open10.json"];
        let alone: Vec<String> =
            names.iter().flat_map(|n| plan(&problems.join(n), cost).0).collect();
        assert_eq!(folder.len(), 3);
        assert_eq!(folder, alone, "--cost {cost}");
        assert!(folder.iter().all(|l| l.contains("\"waypoints\"")));
    }
}

/// A result line without its `planning_time_s` value, the only field that differs run to
/// run; every other number keeps the text it was written with.
fn without_time(line: &str) -> String {
    let key = "\"planning_time_s\":";
    let Some(at) = line.find(key) else { return line.to_string() };
    let rest = &line[at + key.len()..];
    let end = rest.find([',', '}']).unwrap_or(rest.len());
    format!("{}{}", &line[..at], &rest[end..])
}

/// `text` without its ANSI colour sequences (`ESC [ … m`), as the log writes them.
fn without_colours(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            for d in chars.by_ref() {
                if d == 'm' {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}
