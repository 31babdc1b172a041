//! The commands the scenario runner does the work of: `run-scenario`, `bench` (the
//! runner's `perf`), `sweep`, `merge`, `regress`, `compare-gains`, `report`, `robustness`,
//! `tune`, `convergence`, `bandwidth` and `crossover`. Each builds the `bench` binary in release mode (MuJoCo
//! fetched first) and hands it its arguments unchanged, in the caller's folder, so paths
//! mean what they meant where they were typed. `cargo xtask sweep --help` shows the
//! runner's own help for that command.
//!
//! `cargo run` execs the runner in place, so the xtask's child is `bench` itself: a
//! SIGINT, SIGTERM or SIGHUP sent to the xtask is passed on to it ([`crate::child`]), the
//! xtask waits for it and exits with its code; a SIGKILL of the xtask ends the runner too
//! (`BENCH_EXIT_WITH_PARENT`, see `bench`'s `exit_with_parent`). The runner prints its own errors, so its
//! failure adds no line of the xtask's.
//!
//! The first build (no runner binary yet) says so and shows cargo's progress; later ones,
//! a few seconds where nothing changed, stay quiet. The runner's `--help` names the xtask
//! command it was started as (`BENCH_XTASK_COMMAND`).

/// The xtask command a runner subcommand is started as, for its `--help`: the one place the
/// two names are mapped (the runner reads its own subcommand from its arguments).
fn xtask_name(subcommand: &str) -> &str {
    match subcommand {
        "run" => "run-scenario",
        "perf" => "bench",
        other => other,
    }
}

/// Whether the runner binary has been built (in this workspace's target folder, or the one
/// `CARGO_TARGET_DIR` names).
fn runner_built() -> bool {
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(
        || crate::workspace::project_root().join("target"),
        Into::into,
    );
    target.join("release").join("bench").is_file()
}

/// Runs `bench SUBCOMMAND ARGS...` through `cargo run --release`.
pub fn run(subcommand: &str, args: &[String]) -> anyhow::Result<()> {
    let dir = crate::mujoco::ensure()?;
    let mut cmd = crate::mujoco::cargo(&dir);
    // Stay in the caller's folder (cargo finds the workspace from there).
    cmd.current_dir(std::env::current_dir()?);
    cmd.arg("run");
    if runner_built() {
        cmd.arg("--quiet");
    } else {
        eprintln!(
            "Building the benchmark in release mode (the first time only: a few minutes; about 3 on 2 cores) …"
        );
    }
    cmd.args(["--release", "-p", "bench", "--bin", "bench", "--"]);
    cmd.arg(subcommand).args(args);
    // The runner asks the kernel to end it when this process dies, even by SIGKILL
    // (PR_SET_PDEATHSIG; `bench` reads the pid to know it started under the xtask).
    cmd.env("BENCH_EXIT_WITH_PARENT", std::process::id().to_string());
    cmd.env("BENCH_XTASK_COMMAND", xtask_name(subcommand));
    crate::child::run_checked(&mut cmd, &format!("`bench {subcommand}`"), true)
}
