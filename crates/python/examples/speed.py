"""How fast the Python door is, measured in one run (ratios, never a timed test):

- a Python controller's cost per tick: the Python twin of the Rust example (circles.py)
  against its Rust twin, the same run (wipe_flat, one execution), the driver's own wall time;
- the Gymnasium environment's steps per second, alone and in its vector form (N
  environments stepped in one call from Rust), against the Rust driver's ticks per second.

    python crates/python/examples/speed.py [--repeats 3] [--envs 8]
"""

import argparse
import statistics
import tempfile
import time

import gymnasium as gym
import numpy as np

import ccdmp_bench as cb
from circles import Circles

SETS = ["wiping.executions=1"]


def driver_runs(repeats, out):
    py, rust, ticks = [], [], None
    for i in range(repeats):
        p = cb.evaluate(Circles, "wipe_flat", seeds=[1], overrides=SETS, out=f"{out}/py{i}").rows[0]
        r = cb.run_method("circles", "wipe_flat", seeds=[1], overrides=SETS, out=f"{out}/rust{i}").rows[0]
        py.append(p["wall_time_s"])
        rust.append(r["wall_time_s"])
        ticks = round(p["sim_time_s"] * 1000)
    return statistics.median(py), statistics.median(rust), ticks


def env_steps_per_s(make, steps, n=1):
    env = make()
    obs, _ = env.reset(seed=1)
    limits = np.asarray(env.robot.torque_limits if n == 1 else env.unwrapped.robot.torque_limits)
    start = time.perf_counter()
    for _ in range(steps):
        a = np.clip(obs["bias"] / limits, -1.0, 1.0)
        obs, *_ = env.step(a)
    return n * steps / (time.perf_counter() - start)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--steps", type=int, default=5000)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as out:
        py, rust, ticks = driver_runs(args.repeats, out)
    print(f"driver, wipe_flat, one execution of {ticks} ticks (median of {args.repeats}):")
    print(f"  Rust twin   {rust:.3f} s  {ticks / rust:10.0f} ticks/s")
    print(f"  Python twin {py:.3f} s  {ticks / py:10.0f} ticks/s  ({rust / py:.2f} of Rust)")
    print(f"  the Python controller's cost: {(py - rust) / ticks * 1e6:.1f} us per tick")
    single = lambda: gym.make("ccdmp_bench/wipe_flat-v0", overrides=SETS).unwrapped
    vector = lambda: gym.make_vec(
        "ccdmp_bench/wipe_flat-v0", num_envs=args.envs, vectorization_mode="vector_entry_point", overrides=SETS
    )
    one = statistics.median(env_steps_per_s(single, args.steps) for _ in range(args.repeats))
    vec = statistics.median(
        env_steps_per_s(vector, args.steps // args.envs, args.envs) for _ in range(args.repeats)
    )
    print(f"Gymnasium, torque mode, a numpy policy (median of {args.repeats}):")
    print(f"  one environment         {one:10.0f} steps/s  ({one * rust / ticks:.2f} of the Rust driver)")
    print(f"  vector, {args.envs} environments {vec:10.0f} steps/s  ({vec / one:.2f} of one)")


if __name__ == "__main__":
    main()
