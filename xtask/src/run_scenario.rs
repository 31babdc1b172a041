//! `cargo xtask run-scenario [NAME]`: builds the runner in release mode and runs one
//! scenario; the runner itself resolves NAME, shows progress and writes results.

use std::path::Path;

pub fn run(scenario: Option<&str>, out: Option<&Path>) -> Result<(), String> {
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
        "run",
    ]);
    // cargo runs in the project root: make paths given relative to the caller absolute.
    let cwd = std::env::current_dir().map_err(|e| e.to_string())?;
    if let Some(s) = scenario {
        let as_path = cwd.join(s);
        if as_path.is_file() {
            cmd.arg(as_path);
        } else {
            cmd.arg(s);
        }
    }
    if let Some(o) = out {
        cmd.arg("--out").arg(cwd.join(o));
    }
    crate::run_checked(&mut cmd, "the scenario runner")
}
