//! Evaluation of the c2g planner against RRT, RRT* and exact Reeds-Shepp curves: scenario
//! suites, runners, metrics, figures, the Markdown report and the JSON export of every
//! problem and result (the paper's §VI).

mod config;
mod error;
mod figures;
mod metrics;
mod seeds;

pub use config::EvalConfig;
pub use error::EvalError;
pub use figures::{
    BarFigure, DrawnPath, FigureFiles, HeatPanel, HeatmapFigure, HistogramFigure, Rect, Shape,
    TrajectoryFigure, TrajectoryPanel, planner_color, write_bars, write_heatmaps, write_histogram,
    write_trajectories,
};
pub use metrics::{Outcome, PlannerSummary, mean, quantile, summarize};
pub use seeds::{derive_seed, rng_for};
