"""Gymnasium environments over the benchmark's episode driver.

One episode is one execution of a scenario's task (the approach, the touch-down period and
the counted periods), stepped once per control tick through the driver's own loop, with the
scenario's sensor models (noise, bias, drift, latency, the tracker's rate, occlusions and
calibration), its fieldbus delay, its randomised world and its safety layer.

- ``reset(seed=K)``: the world of seed K (sensing seed K and the world drawn from the
  ``[randomize]`` preset, ``"standard"`` by default), execution 0: reproducible to the bit.
  ``reset()``: a new world, its seed drawn from the environment's generator.
  ``reset(options={"next_execution": True})``: the next execution of the same world, the
  sensor streams going on as in the driver (for methods that learn across executions).
- Observation: a dict of float64 arrays, what a Rust controller sees: ``q``, ``dq`` (7),
  ``mass`` (7x7), ``bias`` (7), ``jacobian`` (6x7), ``tcp_position``, ``tcp_quaternion``
  (w, x, y, z), ``tcp_twist`` (6), the raw ``wrist_force`` and ``wrist_torque`` (sensor
  frame) and ``wrist_quaternion``, the tracked ``surface_position``,
  ``surface_quaternion``, ``surface_linvel``, ``surface_angvel``, ``surface_age`` (s since
  the estimate), ``time``. Never the simulator's truth.
- Action (``action="torque"``, the default): the 7 joint torques scaled to [-1, 1] by the
  arm's torque limits, gravity compensation included (``bias`` is in the observation).
  ``action="impedance"``: ``[x, y, z]`` in [-1, 1], the target of the harness's Cartesian
  impedance law in the perceived surface frame, x and y scaled to +-0.1 m along the
  surface and z to +-0.02 m along its normal (negative presses in), the pad aligned with
  the perceived normal.
- Reward: ``-((F - F_g) / F_g) ** 2`` per tick, F MuJoCo's normal contact force on the pad
  after the action, F_g the scenario's target force.
- ``terminated``: the safety layer (the filtered wrist force over the scenario's limit, a
  link touching the surface) or the physics stopped the run; ``truncated``: the
  execution's last tick.
- ``info``: ``execution``, ``period``, ``normal_force`` (MuJoCo's), ``stopped`` (why), and
  at the episode's end ``metrics`` (the benchmark's summary of the execution) and
  ``periods`` (its per-period figures). For logging; not for the policy.
"""

import json

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _native

NAMESPACE = "ccdmp_bench"

#: The observation's entries and shapes.
OBSERVATION_SHAPES = {
    "q": (7,),
    "dq": (7,),
    "mass": (7, 7),
    "bias": (7,),
    "jacobian": (6, 7),
    "tcp_position": (3,),
    "tcp_quaternion": (4,),
    "tcp_twist": (6,),
    "wrist_force": (3,),
    "wrist_torque": (3,),
    "wrist_quaternion": (4,),
    "surface_position": (3,),
    "surface_quaternion": (4,),
    "surface_linvel": (3,),
    "surface_angvel": (3,),
    "surface_age": (1,),
    "time": (1,),
}


def _observation_space():
    return spaces.Dict(
        {
            k: spaces.Box(-np.inf, np.inf, shape=s, dtype=np.float64)
            for k, s in OBSERVATION_SHAPES.items()
        }
    )


def _check_options(options, known):
    """Refuses an option this environment does not read (a misspelt one would be ignored)."""
    unknown = sorted(set(options or {}) - known)
    if unknown:
        raise ValueError(f"reset(options=...): unknown {unknown}; this environment reads {sorted(known)}")


def _info(native_info):
    info = dict(native_info)
    if "metrics_json" in info:
        info["metrics"] = json.loads(info.pop("metrics_json"))
        info["periods"] = json.loads(info.pop("periods_json"))
    return info


class WipingEnv(gym.Env):
    """One scenario of the benchmark as a Gymnasium environment (see the module)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario="wipe_flat", overrides=(), action="torque", world="standard"):
        self._env = _native.Env(scenario, list(overrides), action, world)
        self.robot = self._env.robot
        self.task = self._env.task
        self.observation_space = _observation_space()
        n = self._env.action_size
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        _check_options(options, {"next_execution"})
        if options and options.get("next_execution"):
            return self._env.reset(None, True).as_dict(), {}
        if seed is None:
            seed = int(self.np_random.integers(0, 2**62))
        return self._env.reset(int(seed), False).as_dict(), {}

    def step(self, action):
        obs, reward, terminated, truncated, info = self._env.step(
            np.asarray(action, dtype=np.float64)
        )
        return obs.as_dict(), reward, terminated, truncated, _info(info)


class WipingVecEnv(gym.vector.VectorEnv):
    """N environments of one scenario stepped in one call from Rust, next-step autoreset."""

    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs, scenario="wipe_flat", overrides=(), action="torque", world="standard"):
        self._env = _native.VecEnv(num_envs, scenario, list(overrides), action, world)
        self.num_envs = num_envs
        self.robot = self._env.robot
        self.task = self._env.task
        self.single_observation_space = _observation_space()
        n = 3 if action == "impedance" else 7
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float64)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)

    def reset(self, *, seed=None, options=None):
        _check_options(options, set())
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**62))
        return self._env.reset(int(seed)), {}

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self._env.step(
            np.ascontiguousarray(actions, dtype=np.float64)
        )
        info = {"per_env": [_info(i) for i in infos]}
        return (
            obs,
            np.asarray(rewards),
            np.asarray(terminated),
            np.asarray(truncated),
            info,
        )


def env_ids():
    """The registered ids: one per shipped scenario, and ``Scenario-v0`` for any file."""
    return [f"{NAMESPACE}/{name}-v0" for name, _ in _native.shipped_scenarios()] + [
        f"{NAMESPACE}/Scenario-v0"
    ]


def register_envs():
    """Registers every shipped scenario as ``ccdmp_bench/NAME-v0`` and
    ``ccdmp_bench/Scenario-v0`` (pass ``scenario="path.toml"``), with their vector form."""
    entries = [(name, {"scenario": name}) for name, _ in _native.shipped_scenarios()]
    entries.append(("Scenario", {}))
    for name, kwargs in entries:
        env_id = f"{NAMESPACE}/{name}-v0"
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="ccdmp_bench.envs:WipingEnv",
            vector_entry_point="ccdmp_bench.envs:WipingVecEnv",
            kwargs=kwargs,
            disable_env_checker=True,
        )
