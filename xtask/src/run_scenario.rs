//! `cargo xtask run-scenario [NAME]`: builds the runner in release mode and runs one
//! scenario; the runner itself resolves NAME, shows progress and writes results.

use std::path::Path;

pub fn run(scenario: Option<&str>, out: Option<&Path>) -> Result<(), String> {
    let dir = crate::mujoco::ensure()?;
    let mut cmd = crate::cargo(&dir);
    cmd.args(["run", "--quiet", "--release", "-p", "bench", "--bin", "bench", "--", "run"]);
    if let Some(s) = scenario {
        cmd.arg(s);
    }
    if let Some(o) = out {
        cmd.arg("--out").arg(o);
    }
    crate::run_checked(&mut cmd, "the scenario runner")
}
