//! `cargo xtask sweep SPEC [--force] [--shard I/N] [--jobs N] [--out DIR]`: builds the
//! runner in release mode and runs a sweep; the runner does the work (parallel cells,
//! progress, resume, results/sweeps/NAME/). Also the helpers the other sweep-related
//! commands (`merge`, `regress`, `compare-gains`) share to start the runner.

use std::path::{Path, PathBuf};
use std::process::Command;

/// `cargo run --release -p bench --bin bench -- SUBCOMMAND`, MuJoCo fetched first.
pub fn bench(subcommand: &str) -> Result<Command, String> {
    let dir = crate::mujoco::ensure()?;
    let mut cmd = crate::cargo(&dir);
    cmd.args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "bench",
        "--bin",
        "bench",
        "--",
        subcommand,
    ]);
    Ok(cmd)
}

/// cargo runs in the project root: a path given relative to the caller's folder is made
/// absolute when it exists there (else passed as written, e.g. a name).
pub fn arg_path(arg: &str) -> PathBuf {
    let cwd = std::env::current_dir().unwrap_or_default();
    let p = cwd.join(arg);
    if p.exists() {
        p
    } else {
        PathBuf::from(arg)
    }
}

/// An output path: relative to the caller's folder.
pub fn out_path(p: &Path) -> PathBuf {
    std::env::current_dir().unwrap_or_default().join(p)
}

/// Runs the sweep.
pub fn run(
    spec: &str,
    force: bool,
    shard: Option<&str>,
    jobs: Option<usize>,
    out: Option<&Path>,
) -> Result<(), String> {
    let mut cmd = bench("sweep")?;
    cmd.arg(arg_path(spec));
    if force {
        cmd.arg("--force");
    }
    if let Some(s) = shard {
        cmd.args(["--shard", s]);
    }
    if let Some(j) = jobs {
        cmd.args(["--jobs", &j.to_string()]);
    }
    if let Some(o) = out {
        cmd.arg("--out").arg(out_path(o));
    }
    crate::run_checked(&mut cmd, "the sweep")
}
