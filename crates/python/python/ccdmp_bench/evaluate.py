"""Your controller through the benchmark: the same episode driver, realistic sensing,
randomised worlds, safety layer, metrics and results folder as a built-in method.

A controller is any object with the Rust trait's shape::

    class MyController:
        def __init__(self, robot, task): ...        # RobotInfo, TaskInfo
        def reset(self, execution, obs): ...        # before each execution
        def tick(self, obs): return torques         # 7 joint torques (N m), every tick
        def end_execution(self): ...                # optional: learn between executions
        def learned_state(self): return None        # optional: a JSON string to keep
        # optional: self.telemetry = ccdmp_bench.Telemetry(), its fields set each tick

``evaluate`` calls ``controller(robot, task)`` once per seed, so every seed starts fresh.
Without a ``telemetry``, the harness measures the normal force as every shipped method does
(the wrist reading compensated for the tool, along the perceived normal, filtered at the
scenario's cut-off) for the safety limit, and counts the periods on the scenario's clock.
"""

import csv
import json
import pathlib

from . import _native


class Evaluation:
    """What ``evaluate`` wrote: the folder, and one summary row per seed (dicts with
    ``method``, ``case``, ``seed``, ``scenario`` and the benchmark's summary columns)."""

    def __init__(self, folder, rows):
        self.folder = folder
        self.rows = rows

    def mean(self, column):
        """The mean of a summary column over the seeds."""
        values = [float(r[column]) for r in self.rows]
        return sum(values) / len(values)

    def __repr__(self):
        return f"Evaluation({self.folder}, {len(self.rows)} seeds)"


def _seeded(overrides, seed, world):
    sets = list(overrides) + [f"sensing.seed={seed}"]
    if world is not None:
        sets.append(f'randomize.preset="{world}"')
    return sets


def _write_summary(folder, rows):
    path = folder / "summary.csv"
    partial = folder / "summary.csv.partial"
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(partial, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)
    partial.replace(path)


def evaluate(
    controller,
    scenario,
    seeds=(1,),
    overrides=(),
    out="results/python",
    method=None,
    case=None,
    world="standard",
    timeseries=False,
):
    """Runs ``controller`` (a factory: ``controller(robot, task)`` makes one) on
    ``scenario`` (a shipped name or a file) with ``overrides`` (``"path=value"``), once per
    seed in ``seeds``: seed K is the sensing seed K and the world drawn from the
    ``[randomize]`` preset ``world`` with seed K, as the report's seed K.

    Writes ``out/cells/METHOD__CASE__sK/`` (each a results folder like ``bench run``'s:
    ``summary.csv``, ``periods.csv``, ``executions.csv``, ``config.toml``, ``run.json``,
    the plot) and ``out/summary.csv`` (one row per seed: ``method``, ``case``, ``seed``,
    ``scenario``, then the summary columns), the form ``bench report --with out`` reads as
    one more method. ``method`` defaults to the factory's name, ``case`` to the scenario's.
    """
    method = method or getattr(controller, "__name__", type(controller).__name__)

    def run(sets, cell):
        return _native.run_controller(controller, scenario, sets, method, cell, timeseries)

    return _over_seeds(run, method, scenario, seeds, overrides, out, case, world)


def _over_seeds(run, method, scenario, seeds, overrides, out, case, world):
    """``run(overrides, cell folder)`` once per seed, each row joined to ``out/summary.csv``."""
    name = pathlib.Path(scenario).stem
    case = case or name
    folder = pathlib.Path(out)
    kept = _kept_rows(folder)
    (folder / "cells").mkdir(parents=True, exist_ok=True)
    rows = []
    for k in seeds:
        _, summary = run(_seeded(overrides, k, world), folder / "cells" / f"{method}__{case}__s{k}")
        summary = json.loads(summary)
        summary["scenario"] = name
        rows.append({"method": method, "case": case, "seed": k, **summary})
    new = {(r["method"], r["case"], str(r["seed"])) for r in rows}
    _write_summary(folder, [r for r in kept if (r["method"], r["case"], r["seed"]) not in new] + rows)
    return Evaluation(folder, rows)


def _kept_rows(folder):
    """The rows of ``out/summary.csv`` written there before (a folder may hold several
    methods and cases), read before any cell runs. A ``summary.csv`` there that ``evaluate``
    did not write (no ``method``, ``case`` and ``seed`` columns) is refused, not overwritten."""
    path = folder / "summary.csv"
    if not path.exists():
        return []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if not {"method", "case", "seed"} <= set(reader.fieldnames or []):
            raise ValueError(
                f"{path} is not a summary evaluate wrote (no method, case and seed columns): not overwritten"
            )
        return list(reader)


def run_method(method, scenario, seeds=(1,), overrides=(), out="results/python-rust", case=None, world="standard"):
    """A method of the workspace run the way ``evaluate`` runs yours (the same seeds and
    folder layout): ``"scenario"`` (the scenario's own method) or ``"circles"`` (the Rust
    twin of ``examples/circles.py``)."""

    def run(sets, cell):
        return _native.run_method(method, scenario, sets, cell)

    return _over_seeds(run, method, scenario, seeds, overrides, out, case, world)
