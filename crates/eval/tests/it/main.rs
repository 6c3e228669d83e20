//! Integration tests of the eval crate: figures, suites, runs, export and report.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod figures;
mod pipeline;

/// A fresh folder under the system temp dir, removed when dropped (kept when the
/// environment variable `EVAL_IT_KEEP` is set, to look at the figures and report).
pub struct Tmp(pub std::path::PathBuf);

impl Drop for Tmp {
    fn drop(&mut self) {
        if std::env::var_os("EVAL_IT_KEEP").is_none() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

pub fn tmp(name: &str) -> Tmp {
    let d = std::env::temp_dir().join(format!("eval-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Tmp(d)
}
