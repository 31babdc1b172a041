//! MuJoCo 3.17.0 on a fresh machine.
//!
//! `mujoco-rs = "=7.0.0+mj-3.17.0"` links `libmujoco.so` from the folder named by
//! `MUJOCO_DYNAMIC_LINK_DIR`. When that variable is already set we use it and fetch
//! nothing. Otherwise the library comes from the official `mujoco==3.17.0` wheel on
//! PyPI (fetched with `pip download`; nothing comes from GitHub), checked against the
//! SHA-256 pinned in [`WHEELS`] (a wheel whose bytes differ is refused, naming both
//! hashes), and unpacked into `target/mujoco-3.17.0/lib/` with a `libmujoco.so` link. That
//! folder is also the default that `.cargo/config.toml` gives plain `cargo` commands.

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::pinned::{check_pinned, Pinned};

/// The MuJoCo release the workspace binds (mujoco-rs 7.0.0+mj-3.17.0), and the wheel
/// fetched for it.
pub(crate) const VERSION: &str = "3.17.0";
const LIB_IN_WHEEL: &str = "mujoco/libmujoco.so.3.17.0";
const SONAME: &str = "libmujoco.so.3.17.0";

/// The official `mujoco==3.17.0` wheels for x86_64 Linux, CPython 3.11-3.14, by SHA-256:
/// the library fetch takes the CPython 3.11 one, the renderer the one of the local Python
/// (3.11 at least: its numpy 2.4.6 has no older build). From PyPI's index, each checked
/// against `pip download --no-deps --only-binary=:all: --platform manylinux_2_28_x86_64
/// --python-version 3.X 'mujoco==3.17.0'` and `sha256sum`.
pub(crate) const WHEELS: &[Pinned] = &[
    Pinned {
        file: "mujoco-3.17.0-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
        sha256: "d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874",
    },
    Pinned {
        file: "mujoco-3.17.0-cp312-cp312-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
        sha256: "42371356efe53a5f5f73ed03fcb967bdf04048017f80e2fca01e71a360e42da2",
    },
    Pinned {
        file: "mujoco-3.17.0-cp313-cp313-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
        sha256: "83856dd75b8d32468f9189d92d1e09ceae8312d8f795a79cba9778a76e4e9b7c",
    },
    Pinned {
        file: "mujoco-3.17.0-cp314-cp314-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
        sha256: "54e49ea1b8866f594502ff7c168bfbc2b951904d66eb3f927de8f51f2c288713",
    },
];

/// The folder holding `libmujoco.so`, fetching the library first if needed.
pub fn ensure() -> anyhow::Result<PathBuf> {
    let default_dir = crate::workspace::project_root()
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
    fetch_into(&dir, WHEELS)?;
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

/// Fetches the library into `dir` (`.../mujoco-3.17.0/lib`): the wheel from PyPI, taken
/// only when it is one of `pins` with that SHA-256, then its one shared library. The work
/// is staged beside `dir`'s parent and moved into place in one rename, so an interrupted or
/// refused fetch leaves nothing that looks complete.
fn fetch_into(dir: &Path, pins: &[Pinned]) -> anyhow::Result<()> {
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
    if let Err(e) = fetch_staged(&python, &staging, pins) {
        let _ = fs::remove_dir_all(&staging);
        return Err(e);
    }
    // Move into place in one rename so an interrupted fetch never looks complete.
    let _ = fs::remove_dir_all(parent);
    fs::rename(&staging, parent).map_err(|e| anyhow::anyhow!("{}: {e}", parent.display()))?;
    eprintln!("MuJoCo {VERSION} is in {}", dir.display());
    Ok(())
}

/// Downloads the wheel into `staging/wheel/`, checks it against `pins`, and unpacks the
/// library into `staging/lib/` (the wheel removed again).
fn fetch_staged(python: &str, staging: &Path, pins: &[Pinned]) -> anyhow::Result<()> {
    fs::create_dir_all(staging.join("wheel"))
        .map_err(|e| anyhow::anyhow!("{}: {e}", staging.display()))?;
    eprintln!("Fetching MuJoCo {VERSION} (the official `mujoco` wheel from PyPI) ...");
    let status = Command::new(python)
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
    // Nothing of the wheel is used before its bytes are known to be the pinned ones.
    check_pinned(&wheel, pins)?;
    let lib_dir = staging.join("lib");
    fs::create_dir_all(&lib_dir)?;
    // A wheel is a zip archive; Python (needed for pip anyway) unpacks the one member.
    let status = Command::new(python)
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
        return Err(anyhow::anyhow!(
            "could not unpack {LIB_IN_WHEEL} from {}",
            wheel.display()
        ));
    }
    std::os::unix::fs::symlink(SONAME, lib_dir.join("libmujoco.so"))?;
    let _ = fs::remove_dir_all(staging.join("wheel"));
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

/// A `cargo` command (the one that runs us, through `$CARGO`) in the project root,
/// with MuJoCo's location in its environment.
pub fn cargo(mujoco_dir: &Path) -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(crate::workspace::project_root());
    apply_env(&mut cmd, mujoco_dir);
    cmd
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch `.../mujoco-3.17.0/lib` folder of this test, removed when it ends.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let root = std::env::temp_dir()
                .join(format!("xtask-mujoco-test-{}-{name}", std::process::id()));
            let _ = fs::remove_dir_all(&root);
            fs::create_dir_all(&root).unwrap();
            Scratch(root)
        }

        fn lib(&self) -> PathBuf {
            self.0.join(format!("mujoco-{VERSION}")).join("lib")
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// The fetch into a scratch folder: the pinned wheel is accepted and its library
    /// unpacked (an ELF file behind the `libmujoco.so` link).
    #[test]
    #[ignore = "downloads the 26 MB MuJoCo wheel from PyPI (pip's cache may hold it)"]
    fn the_pinned_wheel_is_fetched_and_unpacked() {
        let scratch = Scratch::new("fetch");
        fetch_into(&scratch.lib(), WHEELS).unwrap_or_else(|e| panic!("{e:#}"));
        let lib = fs::read(scratch.lib().join("libmujoco.so")).unwrap();
        assert!(lib.starts_with(b"\x7fELF"), "libmujoco.so is an ELF file");
        assert!(scratch.lib().join(SONAME).is_file());
    }

    /// The same fetch with the pin's hash changed: the wheel is refused naming the file and
    /// both hashes, and nothing is left in place or staged.
    #[test]
    #[ignore = "downloads the 26 MB MuJoCo wheel from PyPI (pip's cache may hold it)"]
    fn a_wheel_that_does_not_match_its_pin_is_refused() {
        let scratch = Scratch::new("refuse");
        let wrong = "0000000000000000000000000000000000000000000000000000000000000000";
        let pins: Vec<Pinned> = WHEELS
            .iter()
            .map(|p| Pinned {
                file: p.file,
                sha256: wrong,
            })
            .collect();
        let message = format!("{:#}", fetch_into(&scratch.lib(), &pins).unwrap_err());
        println!("{message}");
        assert!(message.contains(WHEELS[0].file), "{message}");
        assert!(message.contains(&format!("expected {wrong}")), "{message}");
        assert!(
            message.contains(&format!("got {}", WHEELS[0].sha256)),
            "{message}"
        );
        let left: Vec<_> = fs::read_dir(&scratch.0).unwrap().collect();
        assert!(left.is_empty(), "nothing left behind: {left:?}");
    }
}
