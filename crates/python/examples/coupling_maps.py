"""Whether a run's coupling term is a function of the contact position, as eq. 5 learns it.

The coupling C that the force loop ended up using in each tick (`timeseries.csv`'s
`coupling`: LWPR's prediction plus eq. 6's online correction, in contact, from period 2 of
each execution on) is averaged over cells of the contact position u (1 cm by default). The
maps of consecutive executions are then correlated over the cells both visited. On a still
surface the coupling a position needs is the same in every execution, and the maps correlate
near 1; a C(u) learned from one execution then suits the next. Where the coupling follows
something other than u (a moving surface's motion, whose phase each execution draws anew),
the maps of two executions do not correlate, or correlate negatively, and a C(u) learned from
one mispredicts the next.

    python crates/python/examples/coupling_maps.py RUN_FOLDER [RUN_FOLDER ...]

A run folder is one with `timeseries.csv` (`cargo xtask run-scenario`, `bench run`). Needs
numpy only.
"""

import sys

import numpy as np

#: Columns read from `timeseries.csv`.
COLUMNS = ("execution", "period", "in_contact", "contact_x", "contact_y", "coupling")


def read(path):
    """The columns of `path`'s `timeseries.csv` that the maps need, by name."""
    table = np.genfromtxt(f"{path}/timeseries.csv", delimiter=",", names=True)
    missing = [c for c in COLUMNS if c not in table.dtype.names]
    if missing:
        raise ValueError(f"{path}/timeseries.csv: no column {', '.join(missing)}")
    return table


def maps(table, cell_m=0.01, min_ticks=20, first_period=2):
    """Per execution, the mean coupling (K m) in each cell of u (a dict keyed by the
    cell's integer indices) over that execution's ticks in contact from `first_period` on;
    cells with fewer than `min_ticks` ticks are left out."""
    out = []
    for e in np.unique(table["execution"]).astype(int):
        m = (
            (table["execution"] == e)
            & (table["period"] >= first_period)
            & (table["in_contact"] == 1)
        )
        cells = np.stack(
            [np.floor(table["contact_x"][m] / cell_m), np.floor(table["contact_y"][m] / cell_m)],
            axis=1,
        ).astype(int)
        sums, counts = {}, {}
        for key, c in zip(map(tuple, cells), table["coupling"][m]):
            sums[key] = sums.get(key, 0.0) + c
            counts[key] = counts.get(key, 0) + 1
        out.append({k: sums[k] / counts[k] for k in sums if counts[k] >= min_ticks})
    return out


def consecutive_correlations(per_execution):
    """For executions k and k + 1, the correlation of their maps over the cells both
    visited, and how many cells that is (NaN where fewer than 3 or a map is flat)."""
    out = []
    for a, b in zip(per_execution, per_execution[1:]):
        keys = [k for k in a if k in b]
        x = np.array([a[k] for k in keys])
        y = np.array([b[k] for k in keys])
        if len(keys) < 3 or x.std() == 0 or y.std() == 0:
            out.append((float("nan"), len(keys)))
        else:
            out.append((float(np.corrcoef(x, y)[0, 1]), len(keys)))
    return out


def main(argv):
    if not argv:
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
        print("usage: coupling_maps.py RUN_FOLDER [RUN_FOLDER ...]", file=sys.stderr)
        return 2
    for path in argv:
        pairs = consecutive_correlations(maps(read(path)))
        text = ", ".join(f"{k}->{k + 1}: {c:.2f} ({n} cells)" for k, (c, n) in enumerate(pairs))
        print(f"{path}: {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
