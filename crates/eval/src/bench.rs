//! In-process timings of the hot paths behind the evaluation (RS lengths, collision checks,
//! the generated c2g function, a c2g trajectory, RRT*), collected into one table. These are
//! quick wall-clock medians for a report, not criterion's statistics: the crates' criterion
//! benches (`cargo bench`) are the reference.

use std::hint::black_box;
use std::time::Instant;

use planner::{Planner, PlannerConfig, RsCost};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use tree_sampler::{Budget, RrtStar, RrtStarConfig};
use world::{CollisionChecker, Workspace};

use crate::planners::CostModel;
use crate::suite::{SuiteContext, five_obstacle_workspace};
use crate::{EvalError, quantile};

/// Sizes of the timings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchConfig {
    /// Random pose pairs per RS and collision timing. Default 20,000.
    pub pairs: usize,
    /// Repetitions of each timing; the median is reported. Default 5.
    pub repeats: usize,
    /// Configurations per cost-to-go call (the planner's K). Default 64.
    pub batch: usize,
    /// RRT* budget on boxes5, seconds. Default 1.0.
    pub rrt_star_s: f64,
    /// Seed of the random poses. Default 1.
    pub seed: u64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig { pairs: 20_000, repeats: 5, batch: 64, rrt_star_s: 1.0, seed: 1 }
    }
}

/// One timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    /// What was timed.
    pub what: String,
    /// The median value.
    pub value: f64,
    /// Its unit (`ns/pair`, `µs/call`, ...).
    pub unit: String,
    /// How it was measured.
    pub note: String,
}

/// Median over `repeats` of `f()`'s seconds.
fn median_seconds(repeats: usize, mut f: impl FnMut()) -> f64 {
    let times: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    quantile(&times, 0.5)
}

fn random_poses(ws: &Workspace, n: usize, rng: &mut impl Rng) -> Vec<Pose> {
    let b = ws.bounds;
    (0..n)
        .map(|_| {
            Pose::new(
                rng.random_range(b.xmin..b.xmax),
                rng.random_range(b.ymin..b.ymax),
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            )
        })
        .collect()
}

/// Runs the timings on this thread: boxes5 (mapped onto the context's bounds) for the
/// geometry, and each `(label, model)` for the generated function and a whole trajectory.
pub fn run_benches(
    cfg: &BenchConfig,
    ctx: &SuiteContext,
    models: &[(String, &dyn CostModel)],
) -> Result<Vec<BenchRow>, EvalError> {
    let mut rows = Vec::new();
    let mut row = |what: String, value: f64, unit: &str, note: String| {
        rows.push(BenchRow { what, value, unit: unit.to_string(), note });
    };
    let rho = ctx.rho;
    let rs = ReedsShepp::new(rho).map_err(|e| EvalError::upstream("rs-curves", e))?;
    let ws = five_obstacle_workspace(ctx)?;
    let ck = CollisionChecker::new(&ws, rho).map_err(|e| EvalError::upstream("world", e))?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let n = cfg.pairs.max(1);
    let a = random_poses(&ws, n, &mut rng);
    let b = random_poses(&ws, n, &mut rng);
    let per = |s: f64| s / n as f64 * 1e9;

    let t = median_seconds(cfg.repeats, || {
        for (p, q) in a.iter().zip(&b) {
            black_box(rs.distance(p, q).ok());
        }
    });
    row(
        "RS length only".into(),
        per(t),
        "ns/pair",
        format!("{n} random pairs in the workspace, one thread"),
    );
    let t = median_seconds(cfg.repeats, || {
        for (p, q) in a.iter().zip(&b) {
            black_box(rs.shortest_path(p, q).ok());
        }
    });
    row("RS shortest path".into(), per(t), "ns/pair", "the same pairs".into());
    let t = median_seconds(cfg.repeats, || {
        for p in &a {
            black_box(ck.pose_free(p));
        }
    });
    row("pose collision check (boxes5)".into(), per(t), "ns/query", format!("{n} random poses"));
    let paths: Vec<_> = a
        .iter()
        .zip(&b)
        .take(n.min(2000))
        .filter_map(|(p, q)| rs.shortest_path(p, q).ok().map(|r| (*p, r)))
        .collect();
    let t = median_seconds(cfg.repeats, || {
        for (p, path) in &paths {
            black_box(ck.path_free(p, path));
        }
    });
    row(
        "RS path collision check (boxes5)".into(),
        t / paths.len().max(1) as f64 * 1e6,
        "µs/path",
        format!("{} optimal RS paths between random poses, exact swept check", paths.len()),
    );

    // RRT* on the reference boxes5 problem (start and goal mapped with the bounds).
    let bb = ws.bounds;
    let map = |x: f64, y: f64, th: f64| {
        Pose::new(bb.xmin + x / 10.0 * bb.width(), bb.ymin + y / 10.0 * bb.height(), th)
    };
    let (start, goal) = (map(1.0, 1.0, 0.0), map(9.0, 9.0, std::f64::consts::FRAC_PI_2));
    let star = RrtStar::new(
        RrtStarConfig { budget: Budget::seconds(cfg.rrt_star_s), ..RrtStarConfig::default() },
        &ck,
    )
    .map_err(|e| EvalError::upstream("tree-sampler", e))?;
    let out =
        star.plan(&start, &goal, cfg.seed).map_err(|e| EvalError::upstream("tree-sampler", e))?;
    row(
        "RRT* iterations (boxes5)".into(),
        out.iterations_per_s(),
        "iterations/s",
        format!(
            "{} s budget; best length {}",
            cfg.rrt_star_s,
            out.solution.as_ref().map_or_else(|| "none".into(), |s| format!("{:.3} m", s.length()))
        ),
    );

    // The c2g planner on the same problem: the RS oracle and each model.
    let configs = random_poses(&ws, cfg.batch.max(1), &mut rng);
    let mut outv = vec![0.0; configs.len()];
    let traj_time = |cost: &mut dyn planner::CostToGo,
                     config: PlannerConfig|
     -> Result<(f64, String), EvalError> {
        let mut planner =
            Planner::new(config, rho).map_err(|e| EvalError::upstream("planner", e))?;
        let mut note = String::new();
        let t = median_seconds(cfg.repeats, || {
            note = match planner.plan(&ck, cost, &start, &goal) {
                Ok(t) => t.summary(),
                Err(e) => format!("failed: {e}"),
            };
        });
        Ok((t, note))
    };
    // The search beyond the paper, coarse lattice first (eval's `+coarse`).
    let coarse = PlannerConfig::coarse_to_fine(5000);
    let mut oracle = RsCost::new(rho).map_err(|e| EvalError::upstream("planner", e))?;
    let (t, note) = traj_time(&mut oracle, PlannerConfig::default())?;
    row("c2g trajectory, RS oracle (boxes5)".into(), t * 1e3, "ms/trajectory", note);
    for (label, model) in models {
        let t0 = Instant::now();
        let mut cost = model.instantiate(&ws, rho)?;
        let setup = t0.elapsed().as_secs_f64();
        row(
            format!("network function generation ({label})"),
            setup * 1e3,
            "ms/workspace",
            "encoder + head, once per workspace".into(),
        );
        cost.set_goal(&goal);
        let reps = 200;
        let t = median_seconds(cfg.repeats, || {
            for _ in 0..reps {
                cost.costs(&configs, &mut outv);
                black_box(&outv);
            }
        });
        row(
            format!("network cost-to-go ({label})"),
            t / f64::from(reps) * 1e6,
            "µs/call",
            format!("K = {} configurations per call", configs.len()),
        );
        let (t, note) = traj_time(cost.as_mut(), PlannerConfig::default())?;
        row(format!("c2g trajectory, network {label} (boxes5)"), t * 1e3, "ms/trajectory", note);
        let (t, note) = traj_time(cost.as_mut(), coarse.clone())?;
        row(
            format!("c2g coarse-to-fine search, network {label} (boxes5)"),
            t * 1e3,
            "ms/trajectory",
            note,
        );
    }
    Ok(rows)
}

/// The rows as a Markdown table.
#[must_use]
pub fn bench_table(rows: &[BenchRow]) -> String {
    let mut s = String::from("| what | median | unit | how |\n|---|---|---|---|\n");
    for r in rows {
        let v =
            if r.value >= 100.0 { format!("{:.0}", r.value) } else { format!("{:.3}", r.value) };
        s.push_str(&format!("| {} | {v} | {} | {} |\n", r.what, r.unit, r.note));
    }
    s
}
