"""The coupling-maps example: its correlations on tables whose answer is known."""

import numpy as np
import pytest

import coupling_maps


def table(tmp_path, coupling):
    """A run of 4 executions sweeping the same path over 10 x 10 cells of 1 cm, its
    coupling `coupling(execution, x, y)`, written as `timeseries.csv` and read back."""
    rows = []
    for e in range(4):
        for period in (0, 1, 2, 3):
            for i in range(2000):
                x = 0.001 * (i % 100) - 0.05 + 0.0005
                y = 0.001 * (i // 20) - 0.05 + 0.0005
                rows.append((e, period, 1, x, y, coupling(e, x, y)))
    path = tmp_path / "timeseries.csv"
    with path.open("w") as f:
        f.write(",".join(coupling_maps.COLUMNS) + ",other\n")
        for r in rows:
            f.write(",".join(repr(float(v)) for v in r) + ",0.0\n")
    return coupling_maps.read(tmp_path)


def test_a_coupling_of_the_position_alone_correlates_fully(tmp_path):
    t = table(tmp_path, lambda e, x, y: np.sin(60 * x) + 0.5 * y)
    pairs = coupling_maps.consecutive_correlations(coupling_maps.maps(t))
    assert len(pairs) == 3
    for c, n in pairs:
        assert c == pytest.approx(1.0, abs=1e-12)
        assert n == 100


def test_a_coupling_whose_sign_turns_each_execution_anticorrelates(tmp_path):
    t = table(tmp_path, lambda e, x, y: (-1) ** e * (np.sin(60 * x) + 0.5 * y))
    for c, _ in coupling_maps.consecutive_correlations(coupling_maps.maps(t)):
        assert c == pytest.approx(-1.0, abs=1e-12)


def test_the_approach_and_first_period_are_left_out(tmp_path):
    # Periods 0 and 1 carry another map in each execution; from period 2 on it is the same.
    t = table(tmp_path, lambda e, x, y: np.cos(40 * y))
    t["coupling"][(t["period"] < 2) & (t["execution"] == 1)] = 100.0 * t["contact_x"][
        (t["period"] < 2) & (t["execution"] == 1)
    ]
    for c, _ in coupling_maps.consecutive_correlations(coupling_maps.maps(t)):
        assert c == pytest.approx(1.0, abs=1e-12)


def test_a_missing_column_is_named(tmp_path):
    (tmp_path / "timeseries.csv").write_text("execution,period\n0,1\n")
    with pytest.raises(ValueError, match="no column in_contact"):
        coupling_maps.read(tmp_path)
