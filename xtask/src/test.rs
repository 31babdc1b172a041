//! `cargo xtask test`: what CI runs. Format check, clippy with warnings denied, then
//! every test of the workspace (MuJoCo fetched first, so a fresh clone passes), then the
//! regression gate (`cargo xtask regress`), so every change is gated on force error.

pub fn run() -> anyhow::Result<()> {
    let dir = crate::mujoco::ensure()?;
    crate::run_checked(
        crate::cargo(&dir).args(["fmt", "--all", "--", "--check"]),
        "cargo fmt --check",
    )?;
    crate::run_checked(
        crate::cargo(&dir).args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]),
        "cargo clippy",
    )?;
    crate::run_checked(
        crate::cargo(&dir).args(["test", "--workspace", "--release"]),
        "cargo test",
    )?;
    crate::forward::run("regress", &[])?;
    Ok(())
}
