//! `cargo xtask train`: trains a profile's hof-net model on its adaptive or uniform dataset
//! (`runs::train_profile`), shows loss and throughput, and prints the validation errors of
//! the saved model on the held-out workspaces of both datasets.

use anyhow::Result;
use dataset_io::DatasetKind;
use hof_net::{HeadKind, Model};
use runs::{Profile, TrainRun};
use std::path::PathBuf;

/// Which dataset to train on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum DatasetArg {
    /// The adaptive-sampling dataset (the paper's).
    Adaptive,
    /// The uniform-sampling baseline.
    Uniform,
}

/// Which output head, overriding the profile's `model.head`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum HeadArg {
    /// The paper's: the output is the cost.
    Plain,
    /// `cost = RS · (1 + softplus(output))`.
    LowerBound,
}

/// Arguments of `cargo xtask train`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Profile name (`datasets/<name>.ron`) or path to a profile file.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// The dataset to train on.
    #[arg(long, value_enum, default_value = "adaptive")]
    dataset: DatasetArg,
    /// Continue from the model folder's checkpoint.
    #[arg(long)]
    resume: bool,
    /// Override the profile's head; a lower-bound model goes to `models/<dataset>-lower-bound/`.
    #[arg(long, value_enum)]
    head: Option<HeadArg>,
    /// Override `train.steps`.
    #[arg(long)]
    steps: Option<u64>,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// The profile's output folder (default `datasets/<profile>/`).
    #[arg(long)]
    root: Option<PathBuf>,
    /// The model folder (default `<root>/models/<dataset>[-lower-bound]/`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip training: only evaluate the model folder on the held-out workspaces.
    #[arg(long)]
    eval_only: bool,
    /// Train on the first N training workspaces only (a learning curve over the data).
    #[arg(long, value_name = "N")]
    workspaces: Option<usize>,
}

/// Runs `cargo xtask train`.
pub(crate) fn run(args: Args, quiet: bool) -> Result<()> {
    let src = Profile::load_source(&args.profile)?;
    let root = args.root.clone().unwrap_or_else(|| src.profile.output_dir());
    let run = TrainRun {
        root,
        dataset: match args.dataset {
            DatasetArg::Adaptive => DatasetKind::Adaptive,
            DatasetArg::Uniform => DatasetKind::Uniform,
        },
        head: args.head.map(|h| match h {
            HeadArg::Plain => HeadKind::Plain,
            HeadArg::LowerBound => HeadKind::LowerBound,
        }),
        steps: args.steps,
        resume: args.resume,
        out: args.out.clone(),
        workspaces: args.workspaces,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads.unwrap_or(0)).build()?;
    let summary = pool.install(|| -> Result<String> {
        let dir = run.model_dir();
        if args.eval_only {
            let model = Model::load(&dir)?;
            return Ok(runs::evaluation_table(&src.profile, &run.root, &model, &dir)?);
        }
        let plan = runs::train_plan(&src.profile, &run)?;
        if !quiet {
            eprintln!("train: profile {} ({}), {plan}", src.profile.name, src.origin);
        }
        let bar = crate::console::train_bar(quiet);
        let steps = plan.train.steps;
        let (_, text) = runs::train_profile(&src, &run, &mut |pr| {
            crate::console::train_step(&bar, steps, pr);
        })?;
        bar.finish_and_clear();
        Ok(text)
    })?;
    println!("{summary}");
    Ok(())
}
