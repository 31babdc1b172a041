"""The Gymnasium environments: Gymnasium's own checker, seeded resets reproducible to the
bit, the observation free of the simulator's truth, the vector form equal to its parts."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ccdmp_bench

SHORT = ["wiping.executions=1", "wiping.periods=3"]


def make(name="wipe_flat", **kwargs):
    return gym.make(f"ccdmp_bench/{name}-v0", overrides=SHORT, **kwargs).unwrapped


def test_every_shipped_scenario_is_registered():
    names = [n for n, _ in ccdmp_bench.scenarios()]
    assert "wipe_flat" in names and "press_5N_0deg" in names
    for n in names:
        assert f"ccdmp_bench/{n}-v0" in gym.registry


# The observation has no stated bound (infinite Box bounds): Gymnasium advises against
# them, and says so; nothing else is reported.
@pytest.mark.filterwarnings("ignore:.*infinity")
@pytest.mark.parametrize("action", ["torque", "impedance"])
def test_check_env_passes(action):
    check_env(make(action=action), skip_render_check=True)


def rollout(env, seed, ticks=400):
    """Observations and rewards of a fixed, seeded action sequence."""
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    out = [obs]
    for _ in range(ticks):
        a = np.clip(obs["bias"] / env.robot.torque_limits + 0.02 * rng.standard_normal(7), -1, 1)
        obs, r, term, trunc, info = env.step(a)
        out.append({**obs, "reward": np.array([r]), "force": np.array([info["normal_force"]])})
        assert not term and not trunc
    return out


def same(a, b):
    return all(x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(a, b))


def test_a_seeded_reset_reproduces_to_the_bit():
    env = make("wipe_rotating")
    first = rollout(env, seed=7)
    again = rollout(env, seed=7)
    other = rollout(make("wipe_rotating"), seed=7)
    assert same(first, again) and same(first, other)
    # Another seed is another world and other sensor noise.
    assert not same(first, rollout(env, seed=8))


def test_the_observation_is_what_a_controller_sees():
    env = make()
    obs, _ = env.reset(seed=1)
    assert set(obs) == set(ccdmp_bench.envs.OBSERVATION_SHAPES)
    for k, v in obs.items():
        assert v.dtype == np.float64 and v.shape == ccdmp_bench.envs.OBSERVATION_SHAPES[k], k
    # The wrist reading is raw: at rest in free air it carries the tool's weight (its
    # magnitude near m g), which a truth-based contact force would not.
    weight = env.robot.tool_mass * 9.81
    assert abs(np.linalg.norm(obs["wrist_force"]) - weight) < 0.25 * weight + 0.5
    assert not any("contact" in k or "truth" in k for k in obs)


def test_the_vector_form_steps_what_its_environments_step():
    n = 3
    vec = gym.make_vec("ccdmp_bench/wipe_flat-v0", num_envs=n, vectorization_mode="vector_entry_point", overrides=SHORT)
    obs, _ = vec.reset(seed=11)
    singles = [make() for _ in range(n)]
    single_obs = [e.reset(seed=11 + i)[0] for i, e in enumerate(singles)]
    for _ in range(50):
        actions = np.stack([np.clip(o["bias"] / singles[0].robot.torque_limits, -1, 1) for o in single_obs])
        obs, rewards, term, trunc, _ = vec.step(actions)
        steps = [e.step(a) for e, a in zip(singles, actions)]
        single_obs = [s[0] for s in steps]
        for k in obs:
            assert np.array_equal(obs[k], np.stack([o[k] for o in single_obs])), k
        assert np.array_equal(rewards, [s[1] for s in steps])
    assert obs["q"].shape == (n, 7)


def test_a_random_policy_is_stopped_by_the_safety_layer_or_runs_out():
    env = make(action="impedance")
    env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(env.task.ticks_per_execution):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert reward <= 0.0
        if terminated or truncated:
            break
    assert terminated or truncated
    assert "metrics" in info and info["metrics"]["scenario"] == "wipe_flat"


def test_a_scripted_policy_presses_harder_the_deeper_its_target():
    """Impedance mode, the target held 5 mm, then 15 mm into the perceived surface. The
    impedance spring (1500 N/m) in series with the pad presses at most with the spring's
    force at the target's depth plus the tracker's calibration error (a few mm in the
    standard world): MuJoCo's contact force is larger at 15 mm than at 5 mm, and under
    1500 N/m x 20 mm = 30 N."""
    env = make(action="impedance")
    env.reset(seed=2)
    forces = []
    for t in range(env.task.ticks_per_execution):
        z = 0.5 if t < 1500 else (-0.25 if t < 5000 else -0.75)
        _, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, z]))
        forces.append(info["normal_force"])
        if terminated or truncated:
            break
    assert truncated and not terminated
    shallow, deep = np.mean(forces[3000:5000]), np.mean(forces[7000:9000])
    assert 0.0 < shallow < deep < 30.0, (shallow, deep)
    assert info["metrics"]["first_contact_s"] > 1.0


def test_bad_input_names_its_source():
    with pytest.raises(ValueError, match="wiping.periods"):
        gym.make("ccdmp_bench/wipe_flat-v0", overrides=["wiping.periods=1"])
    with pytest.raises(ValueError, match="override `nonsense`"):
        gym.make("ccdmp_bench/wipe_flat-v0", overrides=["nonsense"])
    with pytest.raises(ValueError, match="action mode"):
        gym.make("ccdmp_bench/wipe_flat-v0", action="velocity")
    env = make()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(7))
    env.reset(seed=1)
    with pytest.raises(ValueError, match="7 numbers"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="unknown \\['next_executon'\\]"):
        env.reset(options={"next_executon": True})
    vec = gym.make_vec("ccdmp_bench/wipe_flat-v0", num_envs=2, vectorization_mode="vector_entry_point", overrides=SHORT)
    vec.reset(seed=1)
    with pytest.raises(ValueError, match="has 7 numbers, got 8"):
        vec.step(np.zeros((2, 8)))
