//! The commands the scenario runner does the work of: `run-scenario`, `bench` (the
//! runner's `perf`), `sweep`, `merge`, `regress`, `compare-gains`, `report`, `robustness`,
//! `tune` and `convergence`. Each builds the `bench` binary in release mode (MuJoCo
//! fetched first) and hands it its arguments unchanged, in the caller's folder, so paths
//! mean what they meant where they were typed. `cargo xtask sweep --help` shows the
//! runner's own help for that command.
//!
//! `cargo run` execs the runner in place, so the xtask's child is `bench` itself: a
//! SIGINT, SIGTERM or SIGHUP sent to the xtask is passed on to it ([`crate::child`]), the
//! xtask waits for it and exits with its code; a SIGKILL of the xtask ends the runner too
//! (`BENCH_EXIT_WITH_PARENT`, see `bench`'s `exit_with_parent`). The runner prints its own errors, so its
//! failure adds no line of the xtask's.

/// Runs `bench SUBCOMMAND ARGS...` through `cargo run --release`.
pub fn run(subcommand: &str, args: &[String]) -> anyhow::Result<()> {
    let dir = crate::mujoco::ensure()?;
    let mut cmd = crate::mujoco::cargo(&dir);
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
    // The runner asks the kernel to end it when this process dies, even by SIGKILL
    // (PR_SET_PDEATHSIG; `bench` reads the pid to know it started under the xtask).
    cmd.env("BENCH_EXIT_WITH_PARENT", std::process::id().to_string());
    crate::child::run_checked(&mut cmd, &format!("`bench {subcommand}`"), true)
}
