#![doc = include_str!("../README.md")]

mod error;
mod evaluate;
mod generate;
mod layout;
mod pipeline;
mod profile;
mod rows;
mod stamps;
mod train;

pub use error::{Result, RunError};
pub use evaluate::{
    EvalRun, evaluate_profile, load_models, one_screen, suite_context, write_report,
};
pub use generate::{GenOptions, Summary as GenSummary, data_fingerprint, generate};
pub use layout::{EVALUATION_FILE, HISTOGRAM_FILE, LOWER_BOUND_SUFFIX, Layout};
pub use pipeline::{
    Observer, PipelineOptions, PipelineSummary, Silent, models_of, pipeline, stage_timings,
};
pub use profile::{
    DatasetSection, Profile, ProfileSource, QUICK, Stream, derive_seed, project_root,
};
pub use rows::{
    TreeInvariants, histogram_table, read_histogram, row_triplet, triplet_row, write_histogram,
};
pub use stamps::{
    EVAL_VERSION, REPORT_VERSION, Stamp, Stamps, eval_key, gen_key, key_of, models_key, report_key,
    train_key,
};
pub use train::{
    HeldOutErrors, TrainPlan, TrainRun, evaluation_table, read_held_out, train_plan, train_profile,
    training_row, write_held_out,
};

/// An error and its sources, joined by `: ` (the form `anyhow` prints with `{:#}`).
#[must_use]
pub fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(cause) = next {
        s.push_str(": ");
        s.push_str(&cause.to_string());
        next = cause.source();
    }
    s
}
