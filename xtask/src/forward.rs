//! The commands the scenario runner does the work of: `run-scenario`, `sweep`, `merge`,
//! `regress`, `compare-gains`. Each builds the `bench` binary in release mode (MuJoCo
//! fetched first) and hands it its arguments unchanged, in the caller's folder, so paths
//! mean what they meant where they were typed. `cargo xtask sweep --help` shows the
//! runner's own help for that command.

/// Runs `bench SUBCOMMAND ARGS...` through `cargo run --release`.
pub fn run(subcommand: &str, args: &[String]) -> anyhow::Result<()> {
    let dir = crate::mujoco::ensure()?;
    let mut cmd = crate::cargo(&dir);
    // Stay in the caller's folder (cargo finds the workspace from there).
    cmd.current_dir(std::env::current_dir()?);
    cmd.args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "bench",
        "--bin",
        "bench",
        "--",
    ]);
    cmd.arg(subcommand).args(args);
    crate::run_checked(&mut cmd, &format!("`bench {subcommand}`"))
}
