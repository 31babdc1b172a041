//! MuJoCo 3.17.0 on a fresh machine.
//!
//! `mujoco-rs = "=7.0.0+mj-3.17.0"` links `libmujoco.so` from the folder named by
//! `MUJOCO_DYNAMIC_LINK_DIR`. When that variable is already set we use it and fetch
//! nothing. Otherwise the library comes from the official `mujoco==3.17.0` wheel on
//! PyPI (fetched with `pip download`; nothing comes from GitHub), unpacked into
//! `target/mujoco-3.17.0/lib/` with a `libmujoco.so` link. That folder is also the
//! default that `.cargo/config.toml` gives plain `cargo` commands.

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The MuJoCo release the workspace binds (mujoco-rs 7.0.0+mj-3.17.0), and the wheel
/// fetched for it.
pub(crate) const VERSION: &str = "3.17.0";
const LIB_IN_WHEEL: &str = "mujoco/libmujoco.so.3.17.0";
const SONAME: &str = "libmujoco.so.3.17.0";

/// The folder holding `libmujoco.so`, fetching the library first if needed.
pub fn ensure() -> anyhow::Result<PathBuf> {
    let default_dir = crate::project_root()
        .join("target")
        .join(format!("mujoco-{VERSION}"))
        .join("lib");
    // `.cargo/config.toml` gives every cargo-run process (this one too) the default
    // folder; only a different value is the user's own MuJoCo.
    let user_dir = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR")
        .filter(|d| !d.is_empty() && Path::new(d) != default_dir);
    if let Some(dir) = user_dir {
        let dir = PathBuf::from(dir);
        if !dir.is_absolute() {
            return Err(anyhow::anyhow!(
                "MUJOCO_DYNAMIC_LINK_DIR must be an absolute path (got {})",
                dir.display()
            ));
        }
        if !dir.join("libmujoco.so").exists() {
            return Err(anyhow::anyhow!(
                "MUJOCO_DYNAMIC_LINK_DIR={} holds no libmujoco.so; point it at a folder with \
                 MuJoCo {VERSION}'s libmujoco.so, or unset it to let `cargo xtask setup` fetch one",
                dir.display()
            ));
        }
        return Ok(dir);
    }
    let dir = default_dir;
    if dir.join("libmujoco.so").exists() && dir.join(SONAME).exists() {
        return Ok(dir);
    }
    fetch_into(&dir)?;
    Ok(dir)
}

/// Sets the variables a MuJoCo-linked build and its binaries need.
pub fn apply_env(cmd: &mut Command, dir: &Path) {
    cmd.env("MUJOCO_DYNAMIC_LINK_DIR", dir);
    let mut ld: OsString = dir.as_os_str().to_owned();
    if let Some(old) = std::env::var_os("LD_LIBRARY_PATH").filter(|v| !v.is_empty()) {
        ld.push(":");
        ld.push(old);
    }
    cmd.env("LD_LIBRARY_PATH", ld);
}

fn fetch_into(dir: &Path) -> anyhow::Result<()> {
    if !(cfg!(target_os = "linux") && cfg!(target_arch = "x86_64")) {
        return Err(anyhow::anyhow!(
            "automatic MuJoCo setup supports Linux x86_64 only; install MuJoCo {VERSION} and set \
             MUJOCO_DYNAMIC_LINK_DIR to the folder holding libmujoco.so"
        ));
    }
    let python = find_python()?;
    let parent = dir.parent().expect("lib folder has a parent");
    let staging = parent.with_file_name(format!("mujoco-{VERSION}.partial-{}", std::process::id()));
    let _ = fs::remove_dir_all(&staging);
    fs::create_dir_all(staging.join("wheel"))
        .map_err(|e| anyhow::anyhow!("{}: {e}", staging.display()))?;
    eprintln!("Fetching MuJoCo {VERSION} (the official `mujoco` wheel from PyPI) ...");
    let status = Command::new(&python)
        .args([
            "-m",
            "pip",
            "download",
            "--quiet",
            "--no-deps",
            "--only-binary=:all:",
        ])
        // The shared library is the same in every CPython build of the wheel; ask for one
        // fixed tag so the local Python version does not matter.
        .args([
            "--platform",
            "manylinux_2_28_x86_64",
            "--python-version",
            "311",
        ])
        .args(["--implementation", "cp", "--abi", "cp311"])
        .arg("--dest")
        .arg(staging.join("wheel"))
        .arg(format!("mujoco=={VERSION}"))
        .status()
        .map_err(|e| anyhow::anyhow!("could not run `{python} -m pip`: {e}"))?;
    if !status.success() {
        let _ = fs::remove_dir_all(&staging);
        return Err(anyhow::anyhow!(
            "`{python} -m pip download mujoco=={VERSION}` failed ({status}). Check that PyPI is \
             reachable, or install MuJoCo {VERSION} yourself and set MUJOCO_DYNAMIC_LINK_DIR to \
             the folder holding libmujoco.so"
        ));
    }
    let wheel = fs::read_dir(staging.join("wheel"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .ok_or_else(|| anyhow::anyhow!("pip reported success but left no .whl file"))?;
    let lib_dir = staging.join("lib");
    fs::create_dir_all(&lib_dir)?;
    // A wheel is a zip archive; Python (needed for pip anyway) unpacks the one member.
    let status = Command::new(&python)
        .args([
            "-c",
            "import sys, zipfile; open(sys.argv[3], 'wb').write(zipfile.ZipFile(sys.argv[1]).read(sys.argv[2]))",
        ])
        .arg(&wheel)
        .arg(LIB_IN_WHEEL)
        .arg(lib_dir.join(SONAME))
        .status()
        .map_err(|e| anyhow::anyhow!("could not run {python}: {e}"))?;
    if !status.success() {
        let _ = fs::remove_dir_all(&staging);
        return Err(anyhow::anyhow!(
            "could not unpack {LIB_IN_WHEEL} from {}",
            wheel.display()
        ));
    }
    std::os::unix::fs::symlink(SONAME, lib_dir.join("libmujoco.so"))?;
    let _ = fs::remove_dir_all(staging.join("wheel"));
    // Move into place in one rename so an interrupted fetch never looks complete.
    let _ = fs::remove_dir_all(parent);
    fs::rename(&staging, parent).map_err(|e| anyhow::anyhow!("{}: {e}", parent.display()))?;
    eprintln!("MuJoCo {VERSION} is in {}", dir.display());
    Ok(())
}

pub(crate) fn find_python() -> anyhow::Result<String> {
    for candidate in ["python3", "python"] {
        let ok = Command::new(candidate)
            .args(["-m", "pip", "--version"])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Ok(candidate.to_string());
        }
    }
    Err(anyhow::anyhow!(
        "MuJoCo {VERSION} is fetched with pip, but neither `python3 -m pip` nor `python -m pip` \
         works here. Install Python 3 with pip (Debian: `apt-get install python3-pip`), or install \
         MuJoCo {VERSION} yourself and set MUJOCO_DYNAMIC_LINK_DIR to the folder holding libmujoco.so"
    ))
}
