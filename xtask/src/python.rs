//! `cargo xtask test`'s Python stage: the `ccdmp_bench` package (`crates/python`) built
//! as a wheel from the checkout, installed into a virtual environment whose every other
//! package is pinned by SHA-256 (`crates/python/requirements-test.txt`, installed with
//! `pip --require-hashes`), and its pytest suite run, on a fresh clone like the rest.
//!
//! The environment lives in `target/python-venv/` and is made again when the pinned list
//! changes (its hash is kept beside it). The wheel is built without build isolation by the
//! environment's own maturin, into `target/python-wheels/`, with the workspace's target
//! folder, so a warm build compiles only what changed. The suite runs from a scratch folder
//! without `LD_LIBRARY_PATH` or `CCDMP_BENCH_ROOT`: the package finds MuJoCo through its
//! RPATH into the `mujoco` wheel and its scenarios in its own copy, as a user's would.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context;

/// The pinned list, relative to the workspace root.
const REQUIREMENTS: &str = "crates/python/requirements-test.txt";

/// Builds, installs and tests the package; `mujoco_dir` holds the library the build links.
pub fn check(mujoco_dir: &Path) -> anyhow::Result<()> {
    let root = crate::workspace::project_root();
    let venv = root.join("target").join("python-venv");
    let python = venv_with_pinned(&root, &venv)?;
    let bin = venv.join("bin");
    let path = prepend_path(&bin);
    let wheels = root.join("target").join("python-wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    crate::child::run_checked(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "wheel",
                "--quiet",
                "--no-build-isolation",
                "--no-deps",
            ])
            .arg("--wheel-dir")
            .arg(&wheels)
            .arg(root.join("crates").join("python"))
            .env("PATH", &path)
            .env("MUJOCO_DYNAMIC_LINK_DIR", mujoco_dir),
        "pip wheel crates/python",
        false,
    )?;
    let wheel = std::fs::read_dir(&wheels)
        .with_context(|| format!("{}", wheels.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .ok_or_else(|| anyhow::anyhow!("pip wheel left no wheel in {}", wheels.display()))?;
    crate::child::run_checked(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--force-reinstall",
                "--no-deps",
            ])
            .arg(&wheel),
        "pip install ccdmp_bench",
        false,
    )?;
    let scratch = root.join("target").join("python-tests");
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch)?;
    crate::child::run_checked(
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(root.join("crates").join("python").join("tests"))
            .current_dir(&scratch)
            .env("PATH", &path)
            .env_remove("LD_LIBRARY_PATH")
            .env_remove("CCDMP_BENCH_ROOT")
            .env_remove("MUJOCO_DYNAMIC_LINK_DIR"),
        "pytest crates/python/tests",
        false,
    )
}

/// The environment's Python, the environment made (or made again) with the pinned list.
fn venv_with_pinned(root: &Path, venv: &Path) -> anyhow::Result<PathBuf> {
    let requirements = root.join(REQUIREMENTS);
    let want = crate::pinned::sha256_of(&requirements)?;
    let stamp = venv.join("requirements.sha256");
    let python = venv.join("bin").join("python");
    if python.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s.trim() == want) {
        return Ok(python);
    }
    let _ = std::fs::remove_dir_all(venv);
    let system = crate::mujoco::find_python()?;
    crate::child::run_checked(
        Command::new(system).args(["-m", "venv"]).arg(venv),
        "python3 -m venv target/python-venv",
        false,
    )?;
    crate::child::run_checked(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--require-hashes",
                "--only-binary=:all:",
                "-r",
            ])
            .arg(&requirements),
        "pip install --require-hashes -r crates/python/requirements-test.txt",
        false,
    )?;
    std::fs::write(&stamp, want)?;
    Ok(python)
}

/// `PATH` with `bin` first (maturin's backend runs the `maturin` it installed there).
fn prepend_path(bin: &Path) -> OsString {
    let mut path = bin.as_os_str().to_owned();
    if let Some(old) = std::env::var_os("PATH") {
        path.push(":");
        path.push(old);
    }
    path
}
