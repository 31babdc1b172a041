//! `cargo xtask regress [--update] [--baseline DIR] [--suite FILE]`: the regression gate.
//! The runner runs the suite (`results/baseline/suite.toml`), compares it with
//! `results/baseline/summary.csv` under `results/baseline/tolerances.toml`, prints what
//! changed and fails when force tracking got worse or a scenario fails. `--update`
//! rewrites the baseline.

use std::path::Path;

pub fn run(update: bool, baseline: Option<&Path>, suite: Option<&Path>) -> Result<(), String> {
    let mut cmd = crate::sweep::bench("regress")?;
    if update {
        cmd.arg("--update");
    }
    if let Some(b) = baseline {
        cmd.arg("--baseline").arg(crate::sweep::out_path(b));
    }
    if let Some(s) = suite {
        cmd.arg("--suite").arg(crate::sweep::out_path(s));
    }
    crate::run_checked(&mut cmd, "the regression gate")
}
