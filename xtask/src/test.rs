//! `cargo xtask test`: what CI runs. Format check, clippy with warnings denied, then
//! every test of the workspace (MuJoCo fetched first, so a fresh clone passes), then the
//! Python package's wheel built and its pytest suite run (`python.rs`), then the
//! regression gate (`cargo xtask regress`), so every change is gated on force error, then
//! `slurm-check` (the README's Slurm job array on a throwaway cluster, and a failing shard
//! named) where the machine allows it.

pub fn run() -> anyhow::Result<()> {
    let dir = crate::mujoco::ensure()?;
    crate::child::run_checked(
        crate::mujoco::cargo(&dir).args(["fmt", "--all", "--", "--check"]),
        "cargo fmt --check",
        false,
    )?;
    crate::child::run_checked(
        crate::mujoco::cargo(&dir).args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]),
        "cargo clippy",
        false,
    )?;
    crate::child::run_checked(
        crate::mujoco::cargo(&dir).args(["test", "--workspace", "--release"]),
        "cargo test",
        false,
    )?;
    // The Python package: its wheel built, installed beside pinned packages, its suite.
    crate::python::check(&dir)?;
    crate::forward::run("regress", &[])?;
    // The README's Slurm job array, for real, where the machine allows (root, apt).
    match crate::slurm::unavailable() {
        Some(why) => println!("slurm-check: NOT RUN on this machine: {why}"),
        None => {
            crate::slurm::check(crate::slurm::DEFAULT_SWEEP, crate::slurm::DEFAULT_SHARDS)?;
            crate::slurm::check_failing_shard()?;
            crate::slurm::check_report(2)?;
        }
    }
    Ok(())
}
