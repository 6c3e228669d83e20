//! The problem JSON schema, RON, the result record, and bad input.

use std::path::PathBuf;

use world::{Bounds, Footprint, Obstacle, PlanResult, Problem, Workspace, WorldError};

/// Copies of `shared/reference/problems/*.json`, so that the tests run from a fresh clone.
pub fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data")
}

pub fn reference(name: &str) -> Problem {
    Problem::load(reference_dir().join(format!("{name}.json"))).unwrap()
}

#[test]
fn reads_the_three_reference_problems() {
    let boxes5 = reference("boxes5");
    assert_eq!(boxes5.name, "boxes5");
    assert_eq!(boxes5.workspace.bounds, Bounds::new(0.0, 10.0, 0.0, 10.0).unwrap());
    assert_eq!(boxes5.workspace.obstacles.len(), 5);
    assert_eq!(boxes5.workspace.obstacles[0], Obstacle::Aabb { min: [2.0, 2.0], max: [3.0, 6.0] });
    assert_eq!(boxes5.workspace.robot, Footprint::Point);
    assert_eq!((boxes5.start.x, boxes5.start.y, boxes5.start.theta), (1.0, 1.0, 0.0));
    assert_eq!(boxes5.goal.theta, std::f64::consts::FRAC_PI_2);
    assert_eq!(boxes5.rho, 1.0);

    let mixed = reference("mixed_rect");
    assert_eq!(
        mixed.workspace.robot,
        Footprint::Rectangle { length: 0.8, width: 0.4, ref_to_center: 0.2 }
    );
    assert_eq!(
        mixed.workspace.obstacles[0],
        Obstacle::Box { center: [5.0, 2.0], size: [1.0, 4.0], angle: 0.0 }
    );
    assert_eq!(mixed.workspace.obstacles[2], Obstacle::Circle { center: [2.5, 6.5], radius: 1.0 });

    let open = reference("open10");
    assert!(open.workspace.obstacles.is_empty());
}

#[test]
fn json_and_ron_round_trip_exactly() {
    for name in ["boxes5", "mixed_rect", "open10"] {
        let p = reference(name);
        let json = p.to_json_pretty();
        assert_eq!(Problem::from_json_str(&json).unwrap(), p, "{name} JSON");
        let ron = p.to_ron_pretty();
        assert_eq!(Problem::from_ron_str(&ron).unwrap(), p, "{name} RON:\n{ron}");
        // The written JSON is the reference schema: same value tree as the file.
        let file: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(reference_dir().join(format!("{name}.json"))).unwrap(),
        )
        .unwrap();
        let ours: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(normalise_numbers(ours), normalise_numbers(file), "{name} schema");
    }
}

/// Writes every number as f64 so that `0` and `0.0` compare equal.
fn normalise_numbers(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Number(n) => serde_json::json!(n.as_f64().unwrap()),
        Value::Array(a) => Value::Array(a.into_iter().map(normalise_numbers).collect()),
        Value::Object(o) => {
            Value::Object(o.into_iter().map(|(k, v)| (k, normalise_numbers(v))).collect())
        }
        other => other,
    }
}

#[test]
fn every_obstacle_and_footprint_form_round_trips() {
    let ws = Workspace {
        name: "forms".into(),
        bounds: Bounds::new(-5.0, 5.0, -2.0, 8.0).unwrap(),
        obstacles: vec![
            Obstacle::Aabb { min: [0.0, 0.0], max: [1.0, 2.0] },
            Obstacle::Box { center: [2.0, 3.0], size: [1.0, 0.5], angle: 0.3 },
            Obstacle::Box { center: [-2.0, 3.0], size: [1.0, 0.5], angle: 0.0 },
            Obstacle::Circle { center: [-3.0, -1.0], radius: 0.4 },
            Obstacle::Polygon {
                points: vec![[0.0, 5.0], [1.0, 5.0], [1.5, 6.0], [0.5, 7.0], [-0.5, 6.0]],
            },
        ],
        robot: Footprint::Disc { radius: 0.25 },
    };
    let json = ws.to_json_pretty();
    assert!(json.contains("\"angle\": 0.3") && json.matches("angle").count() == 1, "{json}");
    assert_eq!(Workspace::from_json_str(&json).unwrap(), ws);
    assert_eq!(Workspace::from_ron_str(&ws.to_ron_pretty()).unwrap(), ws);
    for robot in
        [Footprint::Point, Footprint::Rectangle { length: 1.0, width: 0.5, ref_to_center: -0.1 }]
    {
        let w = Workspace { robot, ..ws.clone() };
        assert_eq!(Workspace::from_json_str(&w.to_json_pretty()).unwrap(), w);
    }
}

/// One bad-input case: the text, its format, and what the error must say.
struct Bad {
    what: &'static str,
    json: String,
    ron: bool,
    expect: fn(&WorldError) -> bool,
    mentions: &'static [&'static str],
}

fn problem_with(workspace: &str, tail: &str) -> String {
    format!(r#"{{"name": "p", "workspace": {workspace}, {tail}}}"#)
}

const GOOD_WS: &str =
    r#"{"name": "w", "bounds": [0, 10, 0, 10], "obstacles": [], "robot": {"type": "point"}}"#;
const GOOD_TAIL: &str = r#""start": [1, 1, 0], "goal": [9, 9, 0], "rho": 1.0"#;

fn ws_with_obstacle(o: &str) -> String {
    format!(
        r#"{{"name": "w", "bounds": [0, 10, 0, 10], "obstacles": [{{"type": "box", "min": [1, 1], "max": [2, 2]}}, {o}]}}"#
    )
}

fn check_bad(cases: Vec<Bad>) {
    for case in cases {
        let result = if case.ron {
            Problem::from_ron_str(&case.json)
        } else {
            Problem::from_json_str(&case.json)
        };
        let err = match result {
            Err(e) => e,
            Ok(p) => panic!("{}: accepted {p:?}", case.what),
        };
        assert!((case.expect)(&err), "{}: wrong variant {err:?}", case.what);
        let msg = err.to_string();
        for m in case.mentions {
            assert!(msg.contains(m), "{}: message `{msg}` does not mention `{m}`", case.what);
        }
    }
}

#[test]
fn bad_input_is_an_error_naming_field_and_value() {
    use WorldError as E;
    let invalid = |e: &E| matches!(e, E::InvalidValue { .. });
    let inverted = |e: &E| matches!(e, E::InvertedRange { .. });
    let parse = |e: &E| matches!(e, E::Parse { .. });
    let not_simple = |e: &E| matches!(e, E::BadPolygon { .. });
    let cases = vec![
        Bad {
            what: "rho = 0",
            json: problem_with(GOOD_WS, r#""start": [1, 1, 0], "goal": [9, 9, 0], "rho": 0"#),
            ron: false,
            expect: invalid,
            mentions: &["`rho` = 0"],
        },
        Bad {
            what: "rho < 0",
            json: problem_with(GOOD_WS, r#""start": [1, 1, 0], "goal": [9, 9, 0], "rho": -2.5"#),
            ron: false,
            expect: invalid,
            mentions: &["`rho` = -2.5"],
        },
        Bad {
            what: "inverted x bounds",
            json: problem_with(
                r#"{"name": "w", "bounds": [10, 0, 0, 10], "obstacles": []}"#,
                GOOD_TAIL,
            ),
            ron: false,
            expect: inverted,
            mentions: &["workspace.bounds.xmin/xmax", "10", "0"],
        },
        Bad {
            what: "empty y bounds",
            json: problem_with(
                r#"{"name": "w", "bounds": [0, 10, 3, 3], "obstacles": []}"#,
                GOOD_TAIL,
            ),
            ron: false,
            expect: inverted,
            mentions: &["workspace.bounds.ymin/ymax", "3"],
        },
        Bad {
            what: "two-point polygon",
            json: problem_with(
                &ws_with_obstacle(r#"{"type": "polygon", "points": [[3, 3], [4, 4]]}"#),
                GOOD_TAIL,
            ),
            ron: false,
            expect: |e| matches!(e, E::TooFewPoints { count: 2, .. }),
            mentions: &["workspace.obstacles[1].points", "got 2"],
        },
        Bad {
            what: "bow-tie polygon",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "polygon", "points": [[3, 3], [6, 6], [6, 3], [3, 6]]}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: not_simple,
            mentions: &[
                "workspace.obstacles[1].points",
                "point 0 = [3, 3]",
                "crosses or touches the edge from point 2",
            ],
        },
        Bad {
            what: "self-intersecting star",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "polygon", "points": [[5, 9], [7.35, 1.9], [1.2, 6.3], [8.8, 6.3], [2.65, 1.9]]}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: not_simple,
            mentions: &["workspace.obstacles[1].points", "crosses or touches"],
        },
        Bad {
            what: "outline touching itself at a vertex",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "polygon", "points": [[3, 3], [7, 3], [5, 5], [7, 7], [3, 7], [5, 5]]}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: not_simple,
            mentions: &["crosses or touches"],
        },
        Bad {
            what: "outline doubling back",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "polygon", "points": [[3, 3], [6, 3], [6, 6], [6, 4], [3, 6]]}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: not_simple,
            mentions: &["point 2 = [6, 6]", "doubles back"],
        },
        Bad {
            what: "repeated point",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "polygon", "points": [[3, 3], [6, 3], [6, 3], [3, 6]]}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: not_simple,
            mentions: &["point 2 = [6, 3]", "repeats the previous point"],
        },
        Bad {
            what: "collinear polygon",
            json: problem_with(
                &ws_with_obstacle(r#"{"type": "polygon", "points": [[3, 3], [4, 4], [5, 5]]}"#),
                GOOD_TAIL,
            ),
            ron: false,
            expect: not_simple,
            mentions: &["zero area"],
        },
        Bad {
            what: "no bounds and no map",
            json: problem_with(r#"{"name": "w", "obstacles": []}"#, GOOD_TAIL),
            ron: false,
            expect: |e| matches!(e, E::MissingField { .. }),
            mentions: &["workspace.bounds"],
        },
        Bad {
            what: "missing map file",
            json: problem_with(r#"{"name": "w", "map": "no/such/map.yaml"}"#, GOOD_TAIL),
            ron: false,
            expect: |e| matches!(e, E::Io { .. }),
            mentions: &["no/such/map.yaml"],
        },
        Bad {
            what: "negative radius",
            json: problem_with(
                &ws_with_obstacle(r#"{"type": "circle", "center": [5, 5], "radius": -1}"#),
                GOOD_TAIL,
            ),
            ron: false,
            expect: invalid,
            mentions: &["`workspace.obstacles[1].radius` = -1"],
        },
        Bad {
            what: "zero box size",
            json: problem_with(
                &ws_with_obstacle(r#"{"type": "box", "center": [5, 5], "size": [0, 1]}"#),
                GOOD_TAIL,
            ),
            ron: false,
            expect: invalid,
            mentions: &["`workspace.obstacles[1].size[0]` = 0"],
        },
        Bad {
            what: "inverted box",
            json: problem_with(
                &ws_with_obstacle(r#"{"type": "box", "min": [5, 5], "max": [4, 6]}"#),
                GOOD_TAIL,
            ),
            ron: false,
            expect: inverted,
            mentions: &["workspace.obstacles[1].min/max (x)", "5", "4"],
        },
        Bad {
            what: "both box forms",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "box", "min": [5, 5], "max": [6, 6], "center": [5, 5], "size": [1, 1]}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: |e| matches!(e, E::BoxForm { .. }),
            mentions: &["workspace.obstacles[1]", "both forms"],
        },
        Bad {
            what: "unknown top-level field",
            json: problem_with(
                GOOD_WS,
                r#""start": [1, 1, 0], "goal": [9, 9, 0], "rho": 1.0, "horizon": 3"#,
            ),
            ron: false,
            expect: parse,
            mentions: &["unknown field `horizon`"],
        },
        Bad {
            what: "unknown workspace field",
            json: problem_with(
                r#"{"name": "w", "bounds": [0, 10, 0, 10], "walls": true}"#,
                GOOD_TAIL,
            ),
            ron: false,
            expect: parse,
            mentions: &["unknown field `walls`"],
        },
        Bad {
            what: "unknown obstacle field",
            json: problem_with(
                &ws_with_obstacle(
                    r#"{"type": "circle", "center": [5, 5], "radius": 1, "height": 2}"#,
                ),
                GOOD_TAIL,
            ),
            ron: false,
            expect: parse,
            mentions: &["unknown field `height`"],
        },
        Bad {
            what: "unknown robot field",
            json: problem_with(
                r#"{"name": "w", "bounds": [0, 10, 0, 10], "robot": {"type": "disc", "radius": 1, "mass": 3}}"#,
                GOOD_TAIL,
            ),
            ron: false,
            expect: parse,
            mentions: &["unknown field `mass`"],
        },
        Bad {
            what: "unknown field on the point robot",
            json: problem_with(
                r#"{"name": "w", "bounds": [0, 10, 0, 10], "robot": {"type": "point", "size": 1}}"#,
                GOOD_TAIL,
            ),
            ron: false,
            expect: parse,
            mentions: &["size"],
        },
        Bad {
            what: "unknown obstacle type",
            json: problem_with(
                &ws_with_obstacle(r#"{"type": "torus", "center": [5, 5]}"#),
                GOOD_TAIL,
            ),
            ron: false,
            expect: parse,
            mentions: &["torus"],
        },
        Bad {
            what: "overflowing number",
            json: problem_with(GOOD_WS, r#""start": [1e999, 1, 0], "goal": [9, 9, 0], "rho": 1.0"#),
            ron: false,
            expect: parse,
            mentions: &["out of range"],
        },
        Bad {
            what: "NaN start in RON",
            json: ron_problem("start: (NaN, 1.0, 0.0)", "goal: (9.0, 9.0, 0.0)", "rho: 1.0"),
            ron: true,
            expect: invalid,
            mentions: &["`start[0]` = NaN"],
        },
        Bad {
            what: "infinite goal heading in RON",
            json: ron_problem("start: (1.0, 1.0, 0.0)", "goal: (9.0, 9.0, inf)", "rho: 1.0"),
            ron: true,
            expect: invalid,
            mentions: &["`goal[2]` = inf"],
        },
        Bad {
            what: "NaN rho in RON",
            json: ron_problem("start: (1.0, 1.0, 0.0)", "goal: (9.0, 9.0, 0.0)", "rho: NaN"),
            ron: true,
            expect: invalid,
            mentions: &["`rho` = NaN"],
        },
        Bad {
            what: "unknown field in RON",
            json: ron_problem(
                "start: (1.0, 1.0, 0.0)",
                "goal: (9.0, 9.0, 0.0)",
                "rho: 1.0, speed: 2.0",
            ),
            ron: true,
            expect: parse,
            mentions: &["speed"],
        },
    ];
    check_bad(cases);
}

fn ron_problem(start: &str, goal: &str, rho: &str) -> String {
    format!(
        r#"(name: "p", workspace: (name: "w", bounds: (0.0, 10.0, 0.0, 10.0), obstacles: [], robot: (type: "point")), {start}, {goal}, {rho})"#
    )
}

#[test]
fn programmatic_bad_input_is_an_error_too() {
    assert!(matches!(Bounds::new(0.0, f64::NAN, 0.0, 1.0), Err(WorldError::InvalidValue { .. })));
    assert!(matches!(
        Bounds::new(0.0, 1.0, f64::INFINITY, 1.0),
        Err(WorldError::InvalidValue { .. })
    ));
    let ws = Workspace::open("w", Bounds::default());
    for rho in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = world::CollisionChecker::new(&ws, rho).unwrap_err();
        assert!(
            matches!(e, WorldError::InvalidValue { ref field, .. } if field == "rho"),
            "{rho}: {e}"
        );
    }
    let mut bad = ws.clone();
    bad.obstacles.push(Obstacle::Circle { center: [f64::NAN, 1.0], radius: 1.0 });
    let e = world::CollisionChecker::new(&bad, 1.0).unwrap_err();
    assert_eq!(e.to_string(), "`obstacles[0].center[0]` = NaN is invalid: it must be finite");
    let e = Problem::load("/nonexistent/problem.json").unwrap_err();
    assert!(
        matches!(e, WorldError::Io { .. }) && e.to_string().contains("/nonexistent/problem.json")
    );
}

#[test]
fn plan_result_skips_absent_fields_and_round_trips() {
    let ok = PlanResult {
        problem: "boxes5".into(),
        planner: "rrt_star".into(),
        success: true,
        length: Some(12.25),
        planning_time_s: 1.5,
        iterations: 860,
        waypoints: vec![[1.0, 1.0, 0.0], [9.0, 9.0, 1.5]],
        failure: None,
        failure_kind: None,
        gear_switches: Some(2),
    };
    let json = ok.to_json();
    assert!(!json.contains("failure"), "{json}");
    assert_eq!(PlanResult::from_json_str(&json).unwrap(), ok);
    let failed = PlanResult {
        success: false,
        length: None,
        waypoints: vec![],
        failure: Some("time budget spent".into()),
        failure_kind: Some(world::FailureKind::NoSolution),
        gear_switches: None,
        ..ok.clone()
    };
    let json = failed.to_json_pretty();
    assert!(json.contains("\"failure_kind\": \"no_solution\""), "{json}");
    assert!(
        !json.contains("length") && !json.contains("gear_switches") && json.contains("time budget"),
        "{json}"
    );
    assert_eq!(PlanResult::from_json_str(&json).unwrap(), failed);
    let e =
        PlanResult::from_json_str(&ok.to_json().replace("\"success\"", "\"cost\": 1, \"success\""))
            .unwrap_err();
    assert!(e.to_string().contains("unknown field `cost`"), "{e}");
}

/// Byte offsets and lengths of the number literals in a JSON text.
fn number_tokens(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric());
        if starts {
            let j = (i..b.len()).find(|&j| !b"0123456789.eE+-".contains(&b[j])).unwrap_or(b.len());
            out.push((i, j - i));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn mangled_problem_files_are_errors_or_usable_never_panics() {
    use rand::{Rng, SeedableRng};
    use rs_curves::{Pose, RsPath, Segment, SegmentKind};
    let weird = [
        "0", "-0", "-1", "1e308", "-1e308", "5e-324", "1e999", "null", "\"x\"", "[]", "{}", "true",
        "3.5",
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let (mut parsed, mut rejected) = (0, 0);
    for name in ["boxes5", "mixed_rect"] {
        let text = std::fs::read_to_string(reference_dir().join(format!("{name}.json"))).unwrap();
        let tokens = number_tokens(&text);
        for _ in 0..1500 {
            let mut s = text.clone();
            match rng.random_range(0..3) {
                0 => {
                    let (at, len) = tokens[rng.random_range(0..tokens.len())];
                    s.replace_range(at..at + len, weird[rng.random_range(0..weird.len())]);
                }
                1 => {
                    let at = rng.random_range(0..s.len());
                    s.remove(at);
                }
                _ => {
                    let at = rng.random_range(0..s.len());
                    let c = s.as_bytes()[rng.random_range(0..s.len())] as char;
                    s.insert(at, c);
                }
            }
            let Ok(p) = Problem::from_json_str(&s) else {
                rejected += 1;
                continue;
            };
            parsed += 1;
            let c = world::CollisionChecker::new(&p.workspace, p.rho).unwrap();
            let _ = c.pose_free(&p.start);
            let _ = c.arc_free(&p.start, 1.0 / p.rho, 3.0 * p.rho);
            let _ = c.arc_free(&p.goal, -1.0 / p.rho, -1e6);
            let segs = [
                Segment { kind: SegmentKind::Left, length: 1.0 },
                Segment { kind: SegmentKind::Straight, length: -2.0 },
                Segment { kind: SegmentKind::Right, length: 0.5 },
            ];
            if let Ok(path) = RsPath::from_segments(p.rho, &segs) {
                let _ = c.path_free(&Pose::new(p.start.x, p.start.y, p.start.theta), &path);
            }
            let _ = c.sample_free(&mut rng, 10);
            assert_eq!(p.workspace.point_cloud(8, &mut rng).len(), 8);
        }
    }
    assert!(parsed > 300 && rejected > 300, "parsed {parsed} rejected {rejected}");
}
