"""evaluate(): a Python controller through the episode driver, its results folder, its
Rust twin to the bit, and the examples' figures."""

import csv
import subprocess
import sys

import pytest

import ccdmp_bench as cb
from circles import Circles
from impedance_pi import ImpedancePI

SHORT = ["wiping.executions=2", "wiping.periods=3"]


def test_the_python_twin_gives_its_rust_twins_summary_to_the_bit(tmp_path):
    """Every summary column but the method's name and the wall time, and every period's
    row, over a randomised world with the realistic sensing and a learning-free second
    execution."""
    py = cb.evaluate(Circles, "wipe_flat", seeds=[1, 2], overrides=SHORT, out=tmp_path / "py")
    rust = cb.run_method("circles", "wipe_flat", seeds=[1, 2], overrides=SHORT, out=tmp_path / "rust")
    for a, b in zip(py.rows, rust.rows):
        differ = [k for k in a if k not in ("method", "wall_time_s") and a[k] != b[k]]
        assert differ == [], differ
        assert not a["stopped_reason"] and a["executions"] == 2
    for k in (1, 2):
        pa = (tmp_path / "py" / "cells" / f"Circles__wipe_flat__s{k}" / "periods.csv").read_text()
        pb = (tmp_path / "rust" / "cells" / f"circles__wipe_flat__s{k}" / "periods.csv").read_text()
        assert pa == pb


def test_evaluate_writes_the_report_s_form(tmp_path):
    e = cb.evaluate(Circles, "wipe_flat", seeds=[3], overrides=SHORT, out=tmp_path)
    cell = tmp_path / "cells" / "Circles__wipe_flat__s3"
    for f in ("summary.csv", "periods.csv", "executions.csv", "config.toml", "run.json"):
        assert (cell / f).exists(), f
    rows = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert [r["seed"] for r in rows] == ["3"]
    assert list(rows[0])[:4] == ["method", "case", "seed", "scenario"]
    # The config records the seed's world and sensing, as the report's cell of seed 3.
    config = (cell / "config.toml").read_text()
    assert "--set sensing.seed=3" in config and '--set randomize.preset="standard"' in config
    # A second case joins the folder; the first stays.
    cb.evaluate(Circles, "wipe_tilt_15deg", seeds=[3], overrides=SHORT, out=tmp_path)
    rows = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert sorted(r["case"] for r in rows) == ["wipe_flat", "wipe_tilt_15deg"]
    assert e.rows[0]["converged_rmse"] == float(rows[0]["converged_rmse"])


@pytest.mark.parametrize("scenario", ["wipe_flat", "wipe_incline_10deg_unknown"])
def test_the_python_impedance_pi_example_holds_the_force(tmp_path, scenario):
    """Three seeds of the full scenario: no stop, and the converged contact-force RMSE under
    a third of the 5 N target (the shipped fixed-offset baseline, which presses blind,
    scores about 3.6 N)."""
    e = cb.evaluate(ImpedancePI, scenario, seeds=[1, 2, 3], out=tmp_path)
    print(f"{scenario}: {[round(r['converged_rmse'], 3) for r in e.rows]}")
    assert all(not r["stopped_reason"] for r in e.rows)
    assert e.mean("converged_rmse") < 5.0 / 3.0


class Presses:
    """A controller without a telemetry: to 1 cm above the perceived surface's origin over
    the approach, then its target 4 mm into the surface (about 4 N)."""

    def __init__(self, robot, task):
        self.dt, self.approach_s = robot.control_dt, task.approach_time_s

    def reset(self, execution, obs):
        self.law, self.start, self.n = cb.CartesianImpedance(obs.q), obs.tcp, 0
        self.rotation = cb.aligned_orientation(obs.tcp, obs.surface_normal)

    def tick(self, obs):
        t, self.n = self.n * self.dt, self.n + 1
        if t < self.approach_s:
            above = obs.surface.transform_point([0.0, 0.0, 0.01])
            pose = cb.approach_pose(self.start, above, self.rotation, (t + self.dt) / self.approach_s)
        else:
            pose = self.rotation.at(obs.surface.transform_point([0.0, 0.0, -0.004]))
        return self.law.torques(obs, pose)


def test_without_a_telemetry_the_harness_counts_every_executions_periods(tmp_path):
    """The harness's own report (its clock and filter) starts again with each execution:
    the periods of both executions are counted 1, 2, 3, the second's like the first's."""
    cb.evaluate(Presses, "wipe_flat", seeds=[1], overrides=SHORT, out=tmp_path)
    periods = list(csv.DictReader(open(tmp_path / "cells" / "Presses__wipe_flat__s1" / "periods.csv")))
    by_execution = {}
    for r in periods:
        by_execution.setdefault(r["execution"], []).append(r["period"])
    assert by_execution == {"0": ["1", "2", "3"], "1": ["1", "2", "3"]}, by_execution


def test_a_summary_evaluate_did_not_write_is_refused_before_any_run(tmp_path):
    (tmp_path / "summary.csv").write_text("x,y\n1,2\n")
    with pytest.raises(ValueError, match="not a summary evaluate wrote"):
        cb.evaluate(Circles, "wipe_flat", seeds=[1], overrides=SHORT, out=tmp_path)
    assert (tmp_path / "summary.csv").read_text() == "x,y\n1,2\n"
    assert not (tmp_path / "cells").exists()


class Raises:
    def __init__(self, robot, task):
        self.n = 0

    def reset(self, execution, obs):
        pass

    def tick(self, obs):
        self.n += 1
        if self.n == 100:
            raise KeyError("tick 100")
        return obs.bias


def test_an_exception_in_the_controller_is_raised_and_nothing_is_written(tmp_path):
    with pytest.raises(KeyError, match="tick 100"):
        cb.evaluate(Raises, "wipe_flat", seeds=[1], overrides=SHORT, out=tmp_path)
    assert not (tmp_path / "cells" / "Raises__wipe_flat__s1" / "summary.csv").exists()
    with pytest.raises(TypeError, match="has no `reset` method"):
        cb.evaluate(lambda robot, task: object(), "wipe_flat", overrides=SHORT, out=tmp_path)


def test_import_refuses_another_mujoco(tmp_path):
    fake = tmp_path / "mujoco"
    fake.mkdir()
    (fake / "__init__.py").write_text("__version__ = '3.16.0'\n")
    r = subprocess.run(
        [sys.executable, "-c", "import ccdmp_bench"],
        env={"PYTHONPATH": str(tmp_path)},
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0
    assert "built against MuJoCo 3.17.0" in r.stderr and "3.16.0" in r.stderr


def test_the_rpath_finds_mujoco_without_the_preload():
    """The native module alone, its library found by its RPATH into the mujoco wheel."""
    code = (
        "import importlib.machinery, importlib.util, pathlib, sys\n"
        "spec = importlib.util.find_spec('ccdmp_bench')\n"
        "so = next(pathlib.Path(spec.origin).parent.glob('_native*.so'))\n"
        "loader = importlib.machinery.ExtensionFileLoader('_native', str(so))\n"
        "m = importlib.util.module_from_spec(importlib.util.spec_from_loader('_native', loader))\n"
        "loader.exec_module(m)\n"
        "print(m.MUJOCO_VERSION)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "3.17.0"
