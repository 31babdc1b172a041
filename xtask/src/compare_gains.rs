//! `cargo xtask compare-gains [SPEC] [--out DIR]`: runs the gain sets of
//! `scenarios/sweeps/compare-gains.toml` (or SPEC) over the inclinations and writes the
//! Markdown table, CSV and SVG plot under `results/compare-gains/`, through the runner.

use std::path::Path;

pub fn run(spec: Option<&str>, out: Option<&Path>) -> Result<(), String> {
    let mut cmd = crate::sweep::bench("compare-gains")?;
    if let Some(s) = spec {
        cmd.arg(crate::sweep::arg_path(s));
    }
    if let Some(o) = out {
        cmd.arg("--out").arg(crate::sweep::out_path(o));
    }
    crate::run_checked(&mut cmd, "the gain comparison")
}
