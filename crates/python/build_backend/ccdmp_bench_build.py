"""The package's PEP 517 build backend: maturin's, after two preparations.

1. MuJoCo's library for the link. `mujoco-rs` links `libmujoco.so` from
   `MUJOCO_DYNAMIC_LINK_DIR`; the workspace's `.cargo/config.toml` names
   `target/mujoco-3.17.0/lib` when the variable is unset (as `cargo xtask` fills it). A
   variable already set is honoured; otherwise, where that folder is missing, it is filled
   from the `mujoco==3.17.0` wheel this build requires (its `libmujoco.so.3.17.0`, and the
   `libmujoco.so` link), staged and moved into place in one rename.
2. The scenarios and models, copied into the package (`ccdmp_bench/data/`), so the
   installed package runs the shipped scenarios wherever the checkout goes.
"""

import os
import pathlib
import shutil

import maturin

CRATE = pathlib.Path(__file__).resolve().parents[1]
ROOT = CRATE.parents[1]
VERSION = "3.17.0"
SONAME = f"libmujoco.so.{VERSION}"


def _mujoco_for_the_link():
    if os.environ.get("MUJOCO_DYNAMIC_LINK_DIR"):
        return
    lib = ROOT / "target" / f"mujoco-{VERSION}" / "lib"
    if (lib / "libmujoco.so").exists() and (lib / SONAME).exists():
        return
    import mujoco

    if mujoco.__version__ != VERSION:
        raise RuntimeError(f"the build needs mujoco=={VERSION}, found {mujoco.__version__}")
    source = pathlib.Path(mujoco.__file__).parent / SONAME
    staging = lib.parent.with_name(f"mujoco-{VERSION}.partial-{os.getpid()}")
    shutil.rmtree(staging, ignore_errors=True)
    (staging / "lib").mkdir(parents=True)
    shutil.copy2(source, staging / "lib" / SONAME)
    os.symlink(SONAME, staging / "lib" / "libmujoco.so")
    shutil.rmtree(lib.parent, ignore_errors=True)
    os.rename(staging, lib.parent)


def _data_into_the_package():
    data = CRATE / "python" / "ccdmp_bench" / "data"
    shutil.rmtree(data, ignore_errors=True)
    for part in ("scenarios", "models"):
        shutil.copytree(ROOT / part, data / part)


def _prepare():
    _mujoco_for_the_link()
    _data_into_the_package()


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _prepare()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _prepare()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)


def build_sdist(sdist_directory, config_settings=None):
    _prepare()
    return maturin.build_sdist(sdist_directory, config_settings)


get_requires_for_build_wheel = maturin.get_requires_for_build_wheel
get_requires_for_build_sdist = maturin.get_requires_for_build_sdist
prepare_metadata_for_build_wheel = maturin.prepare_metadata_for_build_wheel
