//! `cargo xtask c2g`: a trained model's predicted cost-to-go for a CSV of pose pairs in one
//! problem's workspace, so that predictions can be checked from outside.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use hof_net::Model;
use rs_curves::Pose;

/// Arguments of `cargo xtask c2g`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Model folder (`model.safetensors` + `model.ron`), e.g. `datasets/quick/models/adaptive`.
    #[arg(long)]
    model: PathBuf,
    /// Problem JSON (schema of `shared/reference/problems/README.md`): its workspace and ρ
    /// are used; its start and goal are not.
    #[arg(long)]
    problem: PathBuf,
    /// CSV of `x0,y0,th0,x1,y1,th1` rows (start, then goal; a header line and extra columns
    /// are allowed); printed back with a `cost` column.
    #[arg(long)]
    csv: PathBuf,
}

const COLUMNS: [&str; 6] = ["x0", "y0", "th0", "x1", "y1", "th1"];

/// Runs `cargo xtask c2g`.
pub(crate) fn run(args: Args) -> Result<()> {
    let model = Model::load(&args.model)?;
    let problem = world::Problem::load(&args.problem)
        .with_context(|| format!("reading problem {}", args.problem.display()))?;
    let mut f = model.function(&problem.workspace, problem.rho).with_context(|| {
        format!("model {} in problem {}", args.model.display(), args.problem.display())
    })?;
    let path = &args.csv;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut header_done = false;
    let mut rows = 0usize;
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let line = line.trim_end();
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        // A first line whose first field is not a number is a header: echo it with `cost`.
        if !header_done && fields.first().is_some_and(|f| f.parse::<f64>().is_err()) {
            writeln!(out, "{line},cost")?;
            header_done = true;
            continue;
        }
        if !header_done {
            writeln!(out, "{},cost", COLUMNS.join(","))?;
            header_done = true;
        }
        let v = crate::console::numbers(path, lineno, &fields, &COLUMNS)?;
        if let Some((name, field)) =
            COLUMNS.iter().zip(&fields).zip(&v).find_map(|(nf, x)| (!x.is_finite()).then_some(nf))
        {
            bail!("{}:{lineno}: column `{name}` = {field:?} is not finite", path.display());
        }
        f.set_goal(&Pose::new(v[3], v[4], v[5]));
        let mut cost = [0.0f64];
        f.costs(&[Pose::new(v[0], v[1], v[2])], &mut cost);
        writeln!(out, "{line},{}", cost[0])?;
        rows += 1;
    }
    out.flush()?;
    tracing::info!(rows, model = %args.model.display(), "predicted");
    Ok(())
}
