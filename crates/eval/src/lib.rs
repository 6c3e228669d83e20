//! Evaluation of the c2g planner against RRT, RRT* and exact Reeds-Shepp curves (the paper's
//! §VI); the crate documentation is its README below.
#![doc = include_str!("../README.md")]

mod bench;
mod config;
mod error;
mod figures;
mod metrics;
mod models;
mod output;
mod parking;
mod planners;
mod report;
mod runner;
mod scenes;
mod seeds;
mod solve;
mod suite;
mod versus;

pub use bench::{BenchConfig, BenchRow, bench_table, run_benches};
pub use config::{EntryCost, EvalConfig, HeuristicSet, PlannerEntry};
pub use error::EvalError;
pub use figures::{
    BarFigure, DrawnPath, FigureFiles, FrontFigure, FrontPanel, FrontPoint, HeatPanel,
    HeatmapFigure, HistogramFigure, Rect, Shape, TrajectoryFigure, TrajectoryPanel, write_bars,
    write_front, write_heatmaps, write_histogram, write_trajectories,
};
pub use metrics::{
    AMORTISE_QUERIES, BOOTSTRAP_RESAMPLES, Outcome, PlannerSummary, mean, quantile, ratio_interval,
    summarize,
};
pub use models::HofModel;
pub use output::{
    EvalOutput, MachineInfo, ModelInfo, RESULTS_FILE, evaluate, read_eval, slug, write_eval,
};
pub use parking::ParkingSuite;
pub use planners::{
    CostModel, Lineup, NamedModel, PlannerKind, Prepared, RunStats, TrainedOn, run_one,
};
pub use report::{
    Headline, REPORT_FILE, ReportContext, ReportSummary, SUMMARY_FILE, StageTiming, TrainingRow,
    headlines, seconds, write_report,
};
pub use runner::{
    RunRecord, SuiteSummary, failure_kind, reference_label, run_suites, summarize_suites,
};
pub use scenes::{FigureEntry, FigureInputs, draw_figures, figures_dir, main_c2g_label};
pub use seeds::{derive_seed, rng_for};
pub use solve::{
    BatchPass, C2gCost, FolderSummary, NetworkInfo, SolveDetail, SolveOptions, SolveRun, Solver,
    batch_functions, problem_files, solve, solve_generated, tree_seed_summary,
};
pub use suite::{Suite, SuiteContext, SuiteKind, SuiteProblem, build_suites};
pub use versus::{
    HYBRID_LABEL, HeuristicRow, INTERVAL_SEED, LENGTH_TIE_M, ORACLE_SEARCH_LABEL, VersusRow,
    WeightRow, heuristic_versus_oracle, versus_hybrid, weight_sweep,
};
