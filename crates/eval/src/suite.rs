//! The evaluation suites: free space, the fixed five-obstacle map, fresh cluttered
//! workspaces, and the two hard cases of the paper's Fig. 10; every problem is generated
//! deterministically from the eval seed, on workspaces never seen in training.

use std::collections::BTreeSet;
use std::f64::consts::PI;

use rand::Rng;
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use world::{Bounds, CollisionChecker, GeneratorConfig, Obstacle, Problem, Workspace};

use crate::seeds::{derive_seed, rng_for};
use crate::{EvalConfig, EvalError};

/// The five-obstacle map of the reference problems (`shared/reference/problems/boxes5.json`).
const BOXES5: &str = world::BOXES5_JSON;

/// Draws tried per problem before a suite gives up.
const MAX_DRAWS: usize = 10_000;

/// Which experiment a suite reproduces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SuiteKind {
    /// No obstacles: c2g against the optimal RS path (the paper's Fig. 8 and 11a).
    FreeSpace,
    /// One fixed map of five boxes, many start/goal pairs (Fig. 9 and 12a).
    FiveObstacles,
    /// Fresh random workspaces from the training generator (Fig. 10, 11b, 12b).
    Cluttered,
    /// Goal heading reversed (relative angle π) at a short distance (Fig. 13, bottom left).
    HardReversed,
    /// Goal parallel to the start and beside it (Fig. 13, bottom right).
    HardParallel,
    /// Held-out workspaces on the profile's site: bay to bay and entrance to bay (beyond the
    /// paper; `eval.parking`).
    Parking,
    /// More five-obstacle problems, drawn apart from that suite's, for the heuristic line
    /// alone (`eval.heuristic_set`): only the network's search, the RS oracle's and the
    /// straight RS curve run on them, so that their length ratio rests on hundreds of
    /// problems rather than a few dozen (beyond the paper).
    #[serde(rename = "heuristic_five_obstacles")]
    HeuristicFive,
    /// More cluttered workspaces, drawn as the cluttered suite's but apart from them, for the
    /// heuristic line alone (as [`SuiteKind::HeuristicFive`]).
    HeuristicCluttered,
}

impl SuiteKind {
    /// Every suite, in report order.
    pub const ALL: [SuiteKind; 8] = [
        SuiteKind::FreeSpace,
        SuiteKind::FiveObstacles,
        SuiteKind::Cluttered,
        SuiteKind::HardReversed,
        SuiteKind::HardParallel,
        SuiteKind::Parking,
        SuiteKind::HeuristicFive,
        SuiteKind::HeuristicCluttered,
    ];

    /// The file-name-safe name (`free_space`, ...).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            SuiteKind::FreeSpace => "free_space",
            SuiteKind::FiveObstacles => "five_obstacles",
            SuiteKind::Cluttered => "cluttered",
            SuiteKind::HardReversed => "hard_reversed",
            SuiteKind::HardParallel => "hard_parallel",
            SuiteKind::Parking => "parking",
            SuiteKind::HeuristicFive => "heuristic_five_obstacles",
            SuiteKind::HeuristicCluttered => "heuristic_cluttered",
        }
    }

    /// A title for tables and figures.
    #[must_use]
    pub fn title(self) -> &'static str {
        match self {
            SuiteKind::FreeSpace => "Free space",
            SuiteKind::FiveObstacles => "Five obstacles (boxes5)",
            SuiteKind::Cluttered => "Cluttered, unseen workspaces",
            SuiteKind::HardReversed => "Hard: reversed heading, close by",
            SuiteKind::HardParallel => "Hard: parallel, beside",
            SuiteKind::Parking => "Parking lot: bay to bay, entrance to bay",
            SuiteKind::HeuristicFive => "Five obstacles (boxes5), the heuristic line's problems",
            SuiteKind::HeuristicCluttered => "Cluttered, the heuristic line's workspaces",
        }
    }

    /// Whether lengths are normalised by the optimal RS path (free space, hard cases) rather
    /// than by RRT*.
    #[must_use]
    pub fn obstacle_free(self) -> bool {
        matches!(self, SuiteKind::FreeSpace | SuiteKind::HardReversed | SuiteKind::HardParallel)
    }

    /// Whether this is one of the two hard cases.
    #[must_use]
    pub fn is_hard(self) -> bool {
        matches!(self, SuiteKind::HardReversed | SuiteKind::HardParallel)
    }

    /// Whether this is one of the heuristic line's own sets, on which only the two
    /// searches and the straight RS curve run.
    #[must_use]
    pub fn is_heuristic_set(self) -> bool {
        matches!(self, SuiteKind::HeuristicFive | SuiteKind::HeuristicCluttered)
    }
}

/// What a five-obstacle or cluttered suite is drawn as: its size, the names its seeds are
/// derived under (so that two suites of one kind never share a problem) and the prefix of
/// its problems' names.
struct Draw {
    /// The suite, for errors.
    suite: SuiteKind,
    /// Problems on boxes5, or cluttered workspaces.
    count: usize,
    /// The name the start/goal pairs' seeds are derived under.
    pair_stream: &'static str,
    /// The name the workspaces' seeds are derived under (cluttered draws only).
    workspace_stream: &'static str,
    /// The problems' names begin with it.
    prefix: &'static str,
}

/// One problem of a suite with its free-space RS distance (a lower bound on any path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuiteProblem {
    /// The problem, in the shared JSON schema.
    pub problem: Problem,
    /// The optimal obstacle-free Reeds-Shepp length from start to goal.
    pub rs_length: f64,
    /// The seed the workspace was generated from (cluttered and parking suites only).
    pub workspace_seed: Option<u64>,
}

/// A named list of problems.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Suite {
    /// Which experiment.
    pub kind: SuiteKind,
    /// The problems, in a fixed order.
    pub problems: Vec<SuiteProblem>,
}

/// What the suites need to know of the run: the training workspace distribution and ρ.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteContext {
    /// The generator the training workspaces came from (its bounds and robot are used in
    /// every suite; its obstacle settings in the cluttered one).
    pub generator: GeneratorConfig,
    /// Minimum turning radius, metres.
    pub rho: f64,
    /// Generator seeds of the training and validation workspaces: the cluttered suite never
    /// uses them.
    pub excluded_seeds: BTreeSet<u64>,
}

/// Builds every suite of `cfg` (suites of size 0 are left out).
pub fn build_suites(cfg: &EvalConfig, ctx: &SuiteContext) -> Result<Vec<Suite>, EvalError> {
    cfg.validate()?;
    let rs = ReedsShepp::new(ctx.rho).map_err(|e| EvalError::upstream("rs-curves", e))?;
    let mut suites = Vec::new();
    for kind in SuiteKind::ALL {
        let problems = match kind {
            SuiteKind::FreeSpace => free_space(cfg, ctx, &rs)?,
            SuiteKind::FiveObstacles => five_obstacles(cfg, ctx, &rs, &five_draw(cfg))?,
            SuiteKind::Cluttered => cluttered(cfg, ctx, &rs, &cluttered_draw(cfg))?,
            SuiteKind::HeuristicFive => five_obstacles(
                cfg,
                ctx,
                &rs,
                &Draw {
                    suite: kind,
                    count: cfg.heuristic_set.five_obstacle_problems,
                    pair_stream: "heuristic_five_obstacles",
                    workspace_stream: "",
                    prefix: "hfive",
                },
            )?,
            SuiteKind::HeuristicCluttered => cluttered(
                cfg,
                ctx,
                &rs,
                &Draw {
                    suite: kind,
                    count: cfg.heuristic_set.cluttered_workspaces,
                    pair_stream: "heuristic_cluttered_pair",
                    workspace_stream: "heuristic_cluttered_workspace",
                    prefix: "hcluttered",
                },
            )?,
            SuiteKind::HardReversed | SuiteKind::HardParallel => hard(cfg, ctx, &rs, kind)?,
            SuiteKind::Parking => crate::parking::parking(cfg, ctx, &rs)?,
        };
        if !problems.is_empty() {
            suites.push(Suite { kind, problems });
        }
    }
    Ok(suites)
}

/// The obstacle-free workspace with the training bounds and robot.
#[must_use]
pub(crate) fn open_workspace(ctx: &SuiteContext, name: &str) -> Workspace {
    let mut ws = Workspace::open(name, ctx.generator.bounds);
    ws.robot = ctx.generator.robot;
    ws
}

/// boxes5, mapped affinely from its `[0, 10]²` onto the training bounds, with the training
/// robot.
pub(crate) fn five_obstacle_workspace(ctx: &SuiteContext) -> Result<Workspace, EvalError> {
    let p = Problem::from_json_str(BOXES5).map_err(|e| EvalError::upstream("world", e))?;
    let src = p.workspace.bounds;
    let dst = ctx.generator.bounds;
    let map = |q: [f64; 2]| {
        [
            dst.xmin + (q[0] - src.xmin) / src.width() * dst.width(),
            dst.ymin + (q[1] - src.ymin) / src.height() * dst.height(),
        ]
    };
    let obstacles = p
        .workspace
        .obstacles
        .iter()
        .map(|o| match o {
            Obstacle::Aabb { min, max } => Ok(Obstacle::Aabb { min: map(*min), max: map(*max) }),
            other => Err(EvalError::Suite {
                suite: "five_obstacles".into(),
                reason: format!("boxes5 holds a non-box obstacle {other:?}"),
            }),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Workspace { name: "boxes5".into(), bounds: dst, obstacles, robot: ctx.generator.robot })
}

fn checker(ws: &Workspace, rho: f64) -> Result<CollisionChecker, EvalError> {
    CollisionChecker::new(ws, rho).map_err(|e| EvalError::upstream("world", e))
}

pub(crate) fn rs_length(rs: &ReedsShepp, a: &Pose, b: &Pose) -> Result<f64, EvalError> {
    rs.distance(a, b).map_err(|e| EvalError::upstream("rs-curves", e))
}

impl SuiteProblem {
    /// The problem `name` from `start` to `goal` in `workspace`, with its RS length.
    pub(crate) fn new(
        rs: &ReedsShepp,
        name: String,
        workspace: &Workspace,
        (start, goal): (Pose, Pose),
        workspace_seed: Option<u64>,
    ) -> Result<SuiteProblem, EvalError> {
        Ok(SuiteProblem {
            rs_length: rs_length(rs, &start, &goal)?,
            problem: Problem { name, workspace: workspace.clone(), start, goal, rho: rs.rho() },
            workspace_seed,
        })
    }
}

/// A free start/goal pair at least `min_sep` apart, or an error after [`MAX_DRAWS`].
fn random_pair(
    checker: &CollisionChecker,
    rng: &mut impl Rng,
    min_sep: f64,
    suite: SuiteKind,
) -> Result<(Pose, Pose), EvalError> {
    for _ in 0..MAX_DRAWS {
        let (Some(s), Some(g)) = (checker.sample_free(rng, 1000), checker.sample_free(rng, 1000))
        else {
            continue;
        };
        if s.distance(&g) >= min_sep {
            return Ok((s, g));
        }
    }
    Err(EvalError::Suite {
        suite: suite.as_str().into(),
        reason: format!("no free start/goal pair {min_sep} m apart in {MAX_DRAWS} draws"),
    })
}

fn free_space(
    cfg: &EvalConfig,
    ctx: &SuiteContext,
    rs: &ReedsShepp,
) -> Result<Vec<SuiteProblem>, EvalError> {
    let ws = open_workspace(ctx, "free");
    let ck = checker(&ws, ctx.rho)?;
    (0..cfg.free_problems)
        .map(|i| {
            let mut rng = rng_for(cfg.seed, "free_space", i as u64);
            let (start, goal) =
                random_pair(&ck, &mut rng, cfg.min_separation_rho * ctx.rho, SuiteKind::FreeSpace)?;
            SuiteProblem::new(rs, format!("free-{i:03}"), &ws, (start, goal), None)
        })
        .collect()
}

fn five_draw(cfg: &EvalConfig) -> Draw {
    Draw {
        suite: SuiteKind::FiveObstacles,
        count: cfg.five_obstacle_problems,
        pair_stream: "five_obstacles",
        workspace_stream: "",
        prefix: "five",
    }
}

fn cluttered_draw(cfg: &EvalConfig) -> Draw {
    Draw {
        suite: SuiteKind::Cluttered,
        count: cfg.cluttered_workspaces,
        pair_stream: "cluttered_pair",
        workspace_stream: "cluttered_workspace",
        prefix: "cluttered",
    }
}

/// `draw.count` start/goal pairs on boxes5.
fn five_obstacles(
    cfg: &EvalConfig,
    ctx: &SuiteContext,
    rs: &ReedsShepp,
    draw: &Draw,
) -> Result<Vec<SuiteProblem>, EvalError> {
    if draw.count == 0 {
        return Ok(Vec::new());
    }
    let ws = five_obstacle_workspace(ctx)?;
    let ck = checker(&ws, ctx.rho)?;
    (0..draw.count)
        .map(|i| {
            let mut rng = rng_for(cfg.seed, draw.pair_stream, i as u64);
            let (start, goal) =
                random_pair(&ck, &mut rng, cfg.min_separation_rho * ctx.rho, draw.suite)?;
            SuiteProblem::new(rs, format!("{}-{i:03}", draw.prefix), &ws, (start, goal), None)
        })
        .collect()
}

/// `draw.count` fresh workspaces with `problems_per_workspace` start/goal pairs each.
fn cluttered(
    cfg: &EvalConfig,
    ctx: &SuiteContext,
    rs: &ReedsShepp,
    draw: &Draw,
) -> Result<Vec<SuiteProblem>, EvalError> {
    let mut out = Vec::new();
    let mut index = 0u64;
    for w in 0..draw.count {
        // Skip any seed the training or validation sets used.
        let seed = loop {
            let s = derive_seed(cfg.seed, draw.workspace_stream, index);
            index += 1;
            if !ctx.excluded_seeds.contains(&s) {
                break s;
            }
        };
        let mut ws = ctx.generator.generate(seed).map_err(|e| EvalError::upstream("world", e))?;
        ws.name = format!("eval-{}-{w:03}", draw.prefix);
        let ck = checker(&ws, ctx.rho)?;
        for k in 0..cfg.problems_per_workspace {
            let mut rng =
                rng_for(cfg.seed, draw.pair_stream, (w * cfg.problems_per_workspace + k) as u64);
            let (start, goal) =
                random_pair(&ck, &mut rng, cfg.min_separation_rho * ctx.rho, draw.suite)?;
            out.push(SuiteProblem::new(
                rs,
                format!("{}-{w:03}-{k}", draw.prefix),
                &ws,
                (start, goal),
                Some(seed),
            )?);
        }
    }
    Ok(out)
}

/// The hard cases, in the open workspace: a start drawn in the bounds' central region and a
/// goal either reversed at 0.5–1.5 ρ in a random direction, or parallel at 1–2 ρ to the side
/// with up to ±0.5 ρ along the heading.
fn hard(
    cfg: &EvalConfig,
    ctx: &SuiteContext,
    rs: &ReedsShepp,
    kind: SuiteKind,
) -> Result<Vec<SuiteProblem>, EvalError> {
    let ws = open_workspace(ctx, "free");
    let ck = checker(&ws, ctx.rho)?;
    let b: Bounds = ws.bounds;
    let rho = ctx.rho;
    (0..cfg.hard_problems)
        .map(|i| {
            let mut rng = rng_for(cfg.seed, kind.as_str(), i as u64);
            for _ in 0..MAX_DRAWS {
                let x = b.xmin + b.width() * rng.random_range(0.25..0.75);
                let y = b.ymin + b.height() * rng.random_range(0.25..0.75);
                let th = rng.random_range(-PI..PI);
                let start = Pose::new(x, y, th);
                let goal = if kind == SuiteKind::HardReversed {
                    let d = rho * rng.random_range(0.5..1.5);
                    let a = rng.random_range(-PI..PI);
                    Pose::new(x + d * a.cos(), y + d * a.sin(), th + PI)
                } else {
                    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    let lateral = side * rho * rng.random_range(1.0..2.0);
                    let along = rho * rng.random_range(-0.5..0.5);
                    let (s, c) = th.sin_cos();
                    Pose::new(x + along * c - lateral * s, y + along * s + lateral * c, th)
                };
                if ck.pose_free(&start) && ck.pose_free(&goal) {
                    let name = format!("{}-{i:03}", kind.as_str().replace('_', "-"));
                    return SuiteProblem::new(rs, name, &ws, (start, goal), None);
                }
            }
            Err(EvalError::Suite {
                suite: kind.as_str().into(),
                reason: format!("no free problem in {MAX_DRAWS} draws"),
            })
        })
        .collect()
}
