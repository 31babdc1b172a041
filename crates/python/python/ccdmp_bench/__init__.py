"""ccdmp_bench: the reference benchmark for force-adaptive movement primitives, from Python.

A 7-DOF arm simulated in MuJoCo 3.17.0 wipes surfaces (flat, tilted, curved, rotating,
moving) at a target contact force. This package is a door into the Rust benchmark:

- ``gymnasium.make("ccdmp_bench/wipe_flat-v0")``: every shipped scenario as a Gymnasium
  environment (ids registered on import), and ``ccdmp_bench/Scenario-v0`` for any scenario
  file; ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` steps N
  simulations in one call from Rust.
- ``evaluate(MyController, "wipe_flat", seeds=range(1, 11))``: your controller through the
  same episode driver, realistic sensing, randomised worlds and metrics as a built-in
  method, written as a results folder the report takes as one more method.

The observation is what a Rust controller sees (joint state, the model's mass matrix and
bias torques, the raw wrist wrench, the tracked surface pose, time), never the simulator.
"""

import ctypes
import os
import pathlib

MUJOCO_VERSION = "3.17.0"


def _load_mujoco():
    """The mujoco wheel's library, checked and loaded before the native module.

    The native module finds it by its RPATH ($ORIGIN/../mujoco); loading it here first is
    the fallback where a loader ignores that path, and the version check comes first.
    """
    try:
        import mujoco
    except ImportError as e:
        raise ImportError(
            f"ccdmp_bench needs the mujoco=={MUJOCO_VERSION} wheel: "
            f"pip install mujoco=={MUJOCO_VERSION} ({e})"
        ) from e
    if mujoco.__version__ != MUJOCO_VERSION:
        raise ImportError(
            f"ccdmp_bench is built against MuJoCo {MUJOCO_VERSION}, but the installed "
            f"mujoco is {mujoco.__version__} ({mujoco.__file__}): "
            f"pip install mujoco=={MUJOCO_VERSION}"
        )
    lib = pathlib.Path(mujoco.__file__).parent / f"libmujoco.so.{MUJOCO_VERSION}"
    if lib.exists():
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)


_load_mujoco()

_DATA = pathlib.Path(__file__).parent / "data"
if _DATA.is_dir():
    # The installed package's scenarios and models (the Rust side's project root).
    os.environ.setdefault("CCDMP_BENCH_ROOT", str(_DATA))

from . import _native  # noqa: E402

if _native.MUJOCO_VERSION != MUJOCO_VERSION:
    raise ImportError(
        f"ccdmp_bench's native module runs MuJoCo {_native.MUJOCO_VERSION}, "
        f"expected {MUJOCO_VERSION}"
    )

from ._native import (  # noqa: E402
    CartesianImpedance,
    LowPass,
    Observation,
    Pose,
    RobotInfo,
    Tare,
    TaskInfo,
    Telemetry,
    WristCompensation,
    aligned_orientation,
    approach_pose,
)
from .envs import WipingEnv, WipingVecEnv, env_ids, register_envs  # noqa: E402
from .evaluate import Evaluation, evaluate, run_method  # noqa: E402


def scenarios():
    """The shipped scenarios: a list of ``(name, path)``."""
    return _native.shipped_scenarios()


register_envs()

__all__ = [
    "CartesianImpedance",
    "Evaluation",
    "LowPass",
    "MUJOCO_VERSION",
    "Observation",
    "Pose",
    "RobotInfo",
    "Tare",
    "TaskInfo",
    "Telemetry",
    "WipingEnv",
    "WipingVecEnv",
    "WristCompensation",
    "aligned_orientation",
    "approach_pose",
    "env_ids",
    "evaluate",
    "register_envs",
    "run_method",
    "scenarios",
]
