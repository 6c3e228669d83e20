//! The console helpers every subcommand shares (and that import no subcommand): progress
//! bars, the pipeline's observer, and CSV number fields.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps with `template`, hidden when `quiet`.
pub(crate) fn bar(quiet: bool, template: &str) -> ProgressBar {
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(0) };
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// The generation's bar.
pub(crate) fn gen_bar(quiet: bool) -> ProgressBar {
    bar(quiet, "{elapsed_precise} [{bar:40}] {pos}/{len} workspaces, eta {eta} {msg}")
}

/// The training's bar.
pub(crate) fn train_bar(quiet: bool) -> ProgressBar {
    bar(quiet, "{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
}

/// The evaluation's bar.
pub(crate) fn eval_bar(quiet: bool) -> ProgressBar {
    bar(quiet, "eval {elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}")
}

/// Sets a bar to (done, total).
pub(crate) fn set(bar: &ProgressBar, done: usize, total: usize) {
    bar.set_length(total as u64);
    bar.set_position(done as u64);
}

/// Shows one training step on a bar.
pub(crate) fn train_step(bar: &ProgressBar, total: u64, pr: &hof_net::Progress) {
    bar.set_length(total);
    bar.set_position(pr.step);
    let val = pr.val.map_or(String::from("-"), |v| format!("{v:.3e}"));
    bar.set_message(format!(
        "loss {:.3e} val {val} lr {:.1e} | {:.0} pairs/s {:.3} s/step",
        pr.loss, pr.lr, pr.pairs_per_second, pr.seconds_per_step
    ));
}

/// A spinner with a message, hidden when `quiet`.
pub(crate) fn spinner(quiet: bool, message: &'static str) -> ProgressBar {
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new_spinner() };
    bar.set_message(message);
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

/// The pipeline's console: stage lines, summaries and one bar per stage on stderr.
pub(crate) struct Console {
    quiet: bool,
    profile: String,
    origin: String,
    generation: ProgressBar,
    train: std::sync::Mutex<(ProgressBar, u64)>,
    eval: ProgressBar,
    report: std::sync::Mutex<Option<ProgressBar>>,
}

impl Console {
    /// A console for a run of `src`.
    pub(crate) fn new(src: &runs::ProfileSource, quiet: bool) -> Console {
        Console {
            quiet,
            profile: src.profile.name.clone(),
            origin: src.origin.clone(),
            generation: gen_bar(quiet),
            train: std::sync::Mutex::new((train_bar(quiet), 0)),
            eval: eval_bar(quiet),
            report: std::sync::Mutex::new(None),
        }
    }

    fn clear_bars(&self) {
        self.generation.finish_and_clear();
        self.eval.finish_and_clear();
        if let Ok(t) = self.train.lock() {
            t.0.finish_and_clear();
        }
        if let Ok(mut r) = self.report.lock()
            && let Some(b) = r.take()
        {
            b.finish_and_clear();
        }
    }
}

impl runs::Observer for Console {
    fn stage_started(&self, n: usize, of: usize, stage: &str) {
        if !self.quiet {
            eprintln!("[{n}/{of}] {stage} ...");
        }
    }

    fn stage_skipped(&self, n: usize, of: usize, stage: &str) {
        if !self.quiet {
            eprintln!("[{n}/{of}] {stage}: up to date, skipped");
        }
    }

    fn stage_done(&self, n: usize, of: usize, stage: &str, seconds: f64) {
        self.clear_bars();
        if !self.quiet {
            eprintln!("[{n}/{of}] {stage}: done in {seconds:.1} s");
        }
    }

    fn summary(&self, text: &str) {
        self.clear_bars();
        if !self.quiet {
            eprint!("{text}");
        }
    }

    fn training(&self, plan: &runs::TrainPlan) {
        if let Ok(mut t) = self.train.lock() {
            t.0 = train_bar(self.quiet);
            t.1 = plan.train.steps;
        }
        if !self.quiet {
            eprintln!("train: profile {} ({}), {plan}", self.profile, self.origin);
        }
    }

    fn gen_progress(&self, done: usize, total: usize) {
        set(&self.generation, done, total);
    }

    fn train_progress(&self, p: &hof_net::Progress) {
        if let Ok(t) = self.train.lock() {
            train_step(&t.0, t.1, p);
        }
    }

    fn eval_progress(&self, done: usize, total: usize) {
        set(&self.eval, done, total);
    }

    fn drawing(&self) {
        if let Ok(mut r) = self.report.lock() {
            *r = Some(spinner(self.quiet, "report: drawing figures"));
        }
    }
}

/// The first `N` fields of CSV line `lineno` of `path` as numbers, named by `columns` in the
/// errors (too few columns, a field that is not a number). Shared by `rs --csv` and `c2g`.
pub(crate) fn numbers<const N: usize>(
    path: &std::path::Path,
    lineno: usize,
    fields: &[&str],
    columns: &[&str; N],
) -> anyhow::Result<[f64; N]> {
    if fields.len() < N {
        anyhow::bail!(
            "{}:{lineno}: expected at least {N} columns ({}), found {}",
            path.display(),
            columns.join(","),
            fields.len()
        );
    }
    let mut v = [0.0f64; N];
    for ((slot, field), name) in v.iter_mut().zip(fields).zip(columns) {
        *slot = field.parse().map_err(|e| {
            anyhow::anyhow!(
                "{}:{lineno}: column `{name}` = {field:?} is not a number ({e})",
                path.display()
            )
        })?;
    }
    Ok(v)
}
