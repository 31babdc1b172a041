//! The studies through the CLI: sweeps (shards, resuming, refusals, failing cells), the
//! regression gate and the gain comparison, on short cells (3-4 s simulated). One test
//! binary, a module per study.

mod compare_gains;
mod gate;
mod report;
mod sweep;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bench(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    bench_in(&std::env::temp_dir(), args)
}

/// Runs the binary in `cwd` (MuJoCo writes MUJOCO_LOG.TXT there on a warning).
fn bench_in(cwd: &Path, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_bench"));
    cmd.current_dir(cwd);
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("bench runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(&f, body).unwrap();
    f
}
