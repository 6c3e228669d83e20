//! Turns workspaces, models and evaluation records into the figures of the report: the
//! cost-to-go cross-sections (the paper's Figs. 6 and 7), the ratio histograms (Fig. 5),
//! trajectories on their workspaces (Figs. 8–10 and 13) and the bar charts (Figs. 11, 12).

use std::path::{Path, PathBuf};

use planner::{CostToGo, RsCost};
use rs_curves::Pose;
use serde::{Deserialize, Serialize};
use world::{Bounds, CollisionChecker, Footprint, Obstacle, Workspace};

use crate::EvalError;
use crate::figures::{
    BarFigure, DrawnPath, FigureFiles, FrontFigure, FrontPanel, FrontPoint, HeatPanel,
    HeatmapFigure, HistogramFigure, Rect, Shape, TrajectoryFigure, TrajectoryPanel, write_bars,
    write_front, write_heatmaps, write_histogram, write_trajectories,
};
use crate::output::EvalOutput;
use crate::planners::{NamedModel, TrainedOn, is_weight_row};
use crate::suite::SuiteKind;

/// One figure of the report.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FigureEntry {
    /// A short identifier, also the file stem (`fig6_c2g_free`, ...).
    pub id: String,
    /// The caption written under it in the report.
    pub caption: String,
    /// Where it was written.
    pub files: FigureFiles,
}

/// The bounds as a figure rectangle.
#[must_use]
pub(crate) fn rect(b: &Bounds) -> Rect {
    [b.xmin, b.xmax, b.ymin, b.ymax]
}

/// The obstacles of a workspace as outlines.
#[must_use]
pub(crate) fn shapes_of(ws: &Workspace) -> Vec<Shape> {
    ws.obstacles
        .iter()
        .filter_map(|o| match o {
            Obstacle::Circle { center, radius } => {
                Some(Shape::Circle { center: *center, radius: *radius })
            }
            other => other.vertices().ok().flatten().map(Shape::Polygon),
        })
        .collect()
}

/// The car's outline in its body frame. A point robot is drawn as a 0.5 ρ × 0.25 ρ
/// rectangle ahead of its reference point, only so that its heading can be seen.
#[must_use]
pub(crate) fn footprint_outline(robot: &Footprint, rho: f64) -> Vec<[f64; 2]> {
    let rectangle = |length: f64, width: f64, ahead: f64| {
        let (l, w) = (0.5 * length, 0.5 * width);
        vec![[ahead - l, -w], [ahead + l, -w], [ahead + l, w], [ahead - l, w]]
    };
    match *robot {
        Footprint::Point => rectangle(0.5 * rho, 0.25 * rho, 0.15 * rho),
        Footprint::Disc { radius } => (0..24)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 24.0;
                [radius * a.cos(), radius * a.sin()]
            })
            .collect(),
        Footprint::Rectangle { length, width, ref_to_center } => {
            rectangle(length, width, ref_to_center)
        }
    }
}

/// The cost-to-go from every cell centre of an `n × n` grid over the bounds, at θ = 0, to
/// `goal`; cells where `checker` says the car collides are `NaN`.
pub(crate) fn cross_section(
    ws: &Workspace,
    checker: Option<&CollisionChecker>,
    goal: &Pose,
    n: usize,
    title: String,
    cost: &mut dyn CostToGo,
) -> HeatPanel {
    let b = ws.bounds;
    let (dx, dy) = (b.width() / n as f64, b.height() / n as f64);
    let configs: Vec<Pose> = (0..n * n)
        .map(|k| {
            Pose::new(
                b.xmin + ((k % n) as f64 + 0.5) * dx,
                b.ymin + ((k / n) as f64 + 0.5) * dy,
                0.0,
            )
        })
        .collect();
    let mut values = vec![f64::NAN; configs.len()];
    cost.set_goal(goal);
    cost.costs(&configs, &mut values);
    if let Some(ck) = checker {
        for (v, q) in values.iter_mut().zip(&configs) {
            if !ck.pose_free(q) {
                *v = f64::NAN;
            }
        }
    }
    HeatPanel {
        title,
        bounds: rect(&b),
        nx: n,
        ny: n,
        values,
        shapes: shapes_of(ws),
        goal: Some([goal.x, goal.y, goal.theta]),
    }
}

/// The label of the main c2g planner of an output: the adaptive-trained network, or the RS
/// oracle when no model was evaluated.
#[must_use]
pub fn main_c2g_label(out: &EvalOutput) -> String {
    out.models
        .iter()
        .find(|m| m.trained_on == TrainedOn::Adaptive && !m.lower_bound_head)
        .map_or_else(|| "c2g-oracle".to_string(), |m| format!("c2g-{}", m.label))
}

/// The label of the uniform-trained plain network, if one was evaluated.
#[must_use]
pub(crate) fn uniform_c2g_label(out: &EvalOutput) -> Option<String> {
    out.models
        .iter()
        .find(|m| m.trained_on == TrainedOn::Uniform && !m.lower_bound_head)
        .map(|m| format!("c2g-{}", m.label))
}

/// What the figures need besides the evaluation output.
pub struct FigureInputs<'a> {
    /// The models of the lineup (for the cross-sections).
    pub models: &'a [NamedModel],
    /// Ratio histograms of the datasets: `(dataset label, bin edges, counts)`.
    pub histograms: &'a [(String, Vec<f64>, Vec<f64>)],
}

fn model_of(models: &[NamedModel], on: TrainedOn) -> Option<&NamedModel> {
    models.iter().find(|m| m.trained_on == on && !m.lower_bound_head)
}

/// Draws every figure of the report into `dir` (SVG and PNG each) and returns them in
/// report order. Figures whose inputs are missing (no model, no histogram) are left out.
pub fn draw_figures(
    out: &EvalOutput,
    inputs: &FigureInputs<'_>,
    dir: &Path,
) -> Result<Vec<FigureEntry>, EvalError> {
    let mut figs = Vec::new();
    let mut push = |id: &str, caption: String, files: FigureFiles| {
        figs.push(FigureEntry { id: id.to_string(), caption, files });
    };
    let n = out.config.figure_grid;
    let rho = out.rho;
    let mut rs = RsCost::new(rho).map_err(|e| EvalError::upstream("planner", e))?;

    // Fig. 5: ratio histograms.
    if !inputs.histograms.is_empty() {
        let edges = inputs.histograms.first().map(|h| h.1.clone()).unwrap_or_default();
        let fig = HistogramFigure {
            title: "Ratio of cost-to-go to Euclidean distance (Fig. 5)".into(),
            x_label: "cost / Euclidean distance".into(),
            edges,
            series: inputs.histograms.iter().map(|(l, _, c)| (l.clone(), c.clone())).collect(),
        };
        push(
            "fig5_ratio_histograms",
            "Ratio histograms of the uniform and adaptive datasets (the paper's Fig. 5): the share \
             of training pairs in each bin of cost / Euclidean distance."
                .into(),
            write_histogram(&fig, dir, "fig5_ratio_histograms")?,
        );
    }

    // Fig. 6: exact RS against the prediction in free space.
    let free_ws = out
        .suites
        .iter()
        .find(|s| s.kind == SuiteKind::FreeSpace)
        .and_then(|s| s.problems.first())
        .map(|p| p.problem.workspace.clone());
    if let Some(ws) = &free_ws {
        let b = ws.bounds;
        let goals: Vec<Pose> = out
            .config
            .figure_goals
            .iter()
            .map(|g| Pose::new(b.xmin + g[0] * b.width(), b.ymin + g[1] * b.height(), g[2]))
            .collect();
        let mut panels: Vec<HeatPanel> = goals
            .iter()
            .map(|g| {
                cross_section(
                    ws,
                    None,
                    g,
                    n,
                    format!("RS, goal ({:.1}, {:.1}, {:.2})", g.x, g.y, g.theta),
                    &mut rs,
                )
            })
            .collect();
        let mut caption = String::from(
            "Cost-to-go at θ = 0 in free space for several goals (the paper's Fig. 6): top row the exact \
             Reeds-Shepp length",
        );
        if let Some(m) = model_of(inputs.models, TrainedOn::Adaptive) {
            for g in &goals {
                let mut c = m.model.instantiate(ws, rho)?;
                panels.push(cross_section(
                    ws,
                    None,
                    g,
                    n,
                    format!("network ({})", m.label),
                    c.as_mut(),
                ));
            }
            caption.push_str(&format!(", bottom row the `{}` network's prediction", m.label));
        }
        caption.push_str("; one colour scale, in metres.");
        let vmax = panels
            .iter()
            .take(goals.len())
            .flat_map(|p| p.values.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let fig = HeatmapFigure {
            title: "Cost-to-go at θ = 0, free space".into(),
            cols: goals.len().max(1),
            panels,
            vmax: Some(vmax),
        };
        push("fig6_c2g_free", caption, write_heatmaps(&fig, dir, "fig6_c2g_free")?);
    }

    // Fig. 7: uniform- against adaptive-trained prediction in an unseen cluttered workspace.
    let clutter_ws = out
        .suites
        .iter()
        .find(|s| s.kind == SuiteKind::Cluttered)
        .and_then(|s| s.problems.first())
        .map(|p| p.problem.workspace.clone());
    if let Some(ws) = &clutter_ws {
        let ck = CollisionChecker::new(ws, rho).map_err(|e| EvalError::upstream("world", e))?;
        let b = ws.bounds;
        let goal = nearest_free(
            &ck,
            &Pose::new(b.xmin + 0.5 * b.width(), b.ymin + 0.5 * b.height(), 0.0),
            &b,
        );
        let mut panels = vec![cross_section(
            ws,
            Some(&ck),
            &goal,
            n,
            "RS (obstacle-free bound)".into(),
            &mut rs,
        )];
        let mut names = Vec::new();
        for on in [TrainedOn::Uniform, TrainedOn::Adaptive] {
            if let Some(m) = model_of(inputs.models, on) {
                let mut c = m.model.instantiate(ws, rho)?;
                panels.push(cross_section(
                    ws,
                    Some(&ck),
                    &goal,
                    n,
                    format!("network ({})", m.label),
                    c.as_mut(),
                ));
                names.push(m.label.clone());
            }
        }
        for m in inputs.models.iter().filter(|m| m.lower_bound_head) {
            let mut c = m.model.instantiate(ws, rho)?;
            panels.push(cross_section(
                ws,
                Some(&ck),
                &goal,
                n,
                format!("network ({})", m.label),
                c.as_mut(),
            ));
            names.push(m.label.clone());
        }
        let cols = panels.len();
        let fig = HeatmapFigure {
            title: format!("Cost-to-go at θ = 0, workspace {}", ws.name),
            panels,
            cols,
            vmax: None,
        };
        let caption = format!(
            "Cost-to-go at θ = 0 to the goal ({:.2}, {:.2}, 0) in the unseen cluttered workspace `{}` (the \
             paper's Fig. 7): the obstacle-free RS length{}; grey cells collide.",
            goal.x,
            goal.y,
            ws.name,
            if names.is_empty() {
                String::new()
            } else {
                format!(", then the networks {}", names.join(", "))
            }
        );
        push("fig7_c2g_cluttered", caption, write_heatmaps(&fig, dir, "fig7_c2g_cluttered")?);
    }

    // Figs. 8–10 and 13: trajectories.
    let main = main_c2g_label(out);
    let uniform = uniform_c2g_label(out);
    for s in &out.suites {
        let (id, paper) = match s.kind {
            SuiteKind::FreeSpace => ("fig8_traj_free", "Fig. 8"),
            SuiteKind::FiveObstacles => ("fig9_traj_five", "Fig. 9"),
            SuiteKind::Cluttered => ("fig10_traj_cluttered", "Fig. 10"),
            SuiteKind::HardReversed => ("fig13_traj_hard_reversed", "Fig. 13, bottom left"),
            SuiteKind::HardParallel => ("fig13_traj_hard_parallel", "Fig. 13, bottom right"),
            SuiteKind::Parking => ("traj_parking", ""),
            // The heuristic line's sets are for its totals; their paths are like the suites'.
            SuiteKind::HeuristicFive | SuiteKind::HeuristicCluttered => continue,
        };
        let wanted: Vec<String> = if s.kind.is_hard() {
            // The paper's Fig. 13 compares the networks without help from the RS expansion.
            let has = |l: &str| out.records.iter().any(|r| r.suite == s.kind && r.planner == l);
            let pick = |l: &str| {
                let noexp = format!("{l}-noexp");
                if has(&noexp) { noexp } else { l.to_string() }
            };
            let mut v: Vec<String> = uniform.iter().map(|u| pick(u)).collect();
            v.push(pick(&main));
            v.push("RS".into());
            v
        } else {
            let mut v = vec!["RRT".into(), "RRT*".into(), "RS".into(), main.clone()];
            // The best-first search (beyond the paper) next to the greedy descent.
            let searched = format!("{main}+search");
            if out.records.iter().any(|r| r.suite == s.kind && r.planner == searched) {
                v.push(searched);
            }
            // On a real site, also the classical baseline and the coarse-to-fine search.
            if s.kind == SuiteKind::Parking {
                for l in ["Hybrid A*".to_string(), format!("{main}+coarse")] {
                    if out.records.iter().any(|r| r.suite == s.kind && r.planner == l) {
                        v.push(l);
                    }
                }
            }
            v
        };
        let panels: Vec<TrajectoryPanel> = s
            .problems
            .iter()
            .enumerate()
            .take(out.config.figure_trajectories)
            .map(|(i, p)| {
                let paths = wanted
                    .iter()
                    .filter_map(|label| {
                        out.records
                            .iter()
                            .find(|r| {
                                r.suite == s.kind
                                    && r.problem == i
                                    && &r.planner == label
                                    && r.result.success
                            })
                            .map(|r| DrawnPath {
                                label: label.clone(),
                                poses: r.result.waypoints.clone(),
                            })
                    })
                    .collect();
                let pr = &p.problem;
                TrajectoryPanel {
                    title: pr.name.clone(),
                    bounds: rect(&pr.workspace.bounds),
                    shapes: shapes_of(&pr.workspace),
                    footprint: footprint_outline(&pr.workspace.robot, pr.rho),
                    start: [pr.start.x, pr.start.y, pr.start.theta],
                    goal: [pr.goal.x, pr.goal.y, pr.goal.theta],
                    paths,
                }
            })
            .collect();
        if panels.is_empty() {
            continue;
        }
        let cols = panels.len().min(4);
        // The parking suite has no figure in the paper: its trajectories are drawn over the site.
        let (title, source) = if paper.is_empty() {
            (s.kind.title().to_string(), "over the site's obstacles and parked cars".to_string())
        } else {
            (format!("{} ({paper})", s.kind.title()), format!("the paper's {paper}"))
        };
        let fig = TrajectoryFigure { title, panels, cols };
        let caption = format!(
            "{}: trajectories of {} ({source}); the start is blue, the goal red, with a black \
             tick along the heading; thin outlines show the car along each path. Only successful runs are drawn.",
            s.kind.title(),
            wanted.join(", ")
        );
        push(id, caption, write_trajectories(&fig, dir, id)?);
    }

    // Figs. 11 and 12: bar charts of length and time.
    let main_suites: Vec<&crate::runner::SuiteSummary> =
        out.summaries.iter().filter(|s| !s.kind.is_hard() && !s.kind.is_heuristic_set()).collect();
    if !main_suites.is_empty() {
        let mut labels: Vec<String> = Vec::new();
        for s in &main_suites {
            for p in &s.planners {
                let shown = p.planner != "c2g-oracle" && !is_weight_row(&p.planner);
                if shown && !labels.contains(&p.planner) {
                    labels.push(p.planner.clone());
                }
            }
        }
        let categories: Vec<String> =
            main_suites.iter().map(|s| s.kind.as_str().replace('_', " ")).collect();
        let series = |f: &dyn Fn(&crate::metrics::PlannerSummary) -> Option<f64>| -> Vec<(String, Vec<Option<f64>>)> {
            labels
                .iter()
                .map(|l| {
                    let v = main_suites
                        .iter()
                        .map(|s| s.planners.iter().find(|p| &p.planner == l).and_then(f))
                        .collect();
                    (l.clone(), v)
                })
                .collect()
        };
        let fig = BarFigure {
            title: "Mean length, normalised (Fig. 11)".into(),
            y_label: "length / reference".into(),
            categories: categories.clone(),
            series: series(&|p| p.length_ratio),
            log_y: false,
        };
        push(
            "fig11_length",
            "Mean path length normalised by the optimal RS length (free space) or by RRT* (with obstacles), \
             over the problems both solved (the paper's Fig. 11)."
                .into(),
            write_bars(&fig, dir, "fig11_length")?,
        );
        let fig = BarFigure {
            title: "Median planning time (Fig. 12)".into(),
            y_label: "seconds (log)".into(),
            categories,
            series: series(&|p| p.time_median_s),
            log_y: true,
        };
        push(
            "fig12_time",
            "Median planning time per problem, log scale (the paper's Fig. 12); RRT* runs to its time \
             budget, RRT stops at its first solution."
                .into(),
            write_bars(&fig, dir, "fig12_time")?,
        );
    }

    // Beyond the paper: the search's length-time front per heuristic (`search_weights`).
    let sweep = crate::weight_sweep(out);
    let panels: Vec<FrontPanel> = SuiteKind::ALL
        .iter()
        .filter_map(|&kind| {
            let rows: Vec<_> = sweep.iter().filter(|r| r.suite == kind).collect();
            let series = |oracle: bool| -> Vec<FrontPoint> {
                rows.iter()
                    .filter(|r| r.oracle == oracle)
                    .filter_map(|r| {
                        Some((r.time_median_searched_s?, r.length_ratio?, r.weight.to_string()))
                    })
                    .collect()
            };
            let (network, oracle) = (series(false), series(true));
            // A panel with nothing to place (no problem every weight solved, or none whose
            // straight RS curve is blocked) is left out.
            let drawn = !network.is_empty() || !oracle.is_empty();
            drawn.then(|| FrontPanel {
                title: kind.title().to_string(),
                series: vec![("network".into(), network), ("RS oracle".into(), oracle)],
            })
        })
        .collect();
    if !panels.is_empty() {
        let fig = FrontFigure {
            title: "The search's length against its time, by search weight".into(),
            x_label: "median time where the straight RS curve is blocked, µs".into(),
            y_label: "total length / oracle's at the profile's weight".into(),
            panels,
        };
        push(
            "front_search_weights",
            "The best-first search with the network and with the RS oracle as its heuristic, at \
             each search weight (the labels): total length over the problems every weight \
             solved, over the oracle's at the profile's weight, against the median planning \
             time over the problems where the straight RS curve is blocked (the report's \
             \"heuristic across search weights\" table, its second time column). Down and left is \
             better."
                .into(),
            write_front(&fig, dir, "front_search_weights")?,
        );
    }
    Ok(figs)
}

/// The free pose closest to `want` on a grid of ρ/4 steps, `want` itself when free.
fn nearest_free(ck: &CollisionChecker, want: &Pose, b: &Bounds) -> Pose {
    if ck.pose_free(want) {
        return *want;
    }
    let step = 0.25 * ck.rho();
    let mut best: Option<(f64, Pose)> = None;
    let (nx, ny) = ((b.width() / step) as usize, (b.height() / step) as usize);
    for i in 0..=nx {
        for j in 0..=ny {
            let q = Pose::new(b.xmin + i as f64 * step, b.ymin + j as f64 * step, want.theta);
            let d = q.distance(want);
            if best.is_none_or(|(bd, _)| d < bd) && ck.pose_free(&q) {
                best = Some((d, q));
            }
        }
    }
    best.map_or(*want, |(_, q)| q)
}

/// The figure folder of a report folder.
#[must_use]
pub fn figures_dir(report_dir: &Path) -> PathBuf {
    report_dir.join("figures")
}
