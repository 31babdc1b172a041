//! `cargo xtask merge INPUTS... [--out FILE]`: joins the shard summaries of a sharded
//! sweep (files, folders or a sweep name) into one `summary.csv`, through the runner.

use std::path::Path;

pub fn run(inputs: &[String], out: Option<&Path>) -> Result<(), String> {
    let mut cmd = crate::sweep::bench("merge")?;
    for i in inputs {
        cmd.arg(crate::sweep::arg_path(i));
    }
    if let Some(o) = out {
        cmd.arg("--out").arg(crate::sweep::out_path(o));
    }
    crate::run_checked(&mut cmd, "the merge")
}
