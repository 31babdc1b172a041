"""The replay logic of `cargo xtask view`, apart from any window so that a test can drive
it headless (`test_replay.py`, run by `cargo test -p xtask`): which recorded frame shows at
a given moment of wall time, pausing and resuming, stepping, and the text beside the arm
(the execution, numbered from 1, the time, the contact force and the target).

Standard library only: `view.py` brings MuJoCo's viewer around it.
"""

import bisect
import csv


class Run:
    """A finished run's frames (frames.csv) and force trace (timeseries.csv)."""

    def __init__(self, executions, times, positions, trace):
        if not times:
            raise ValueError("no frames recorded")
        self.executions = executions
        self.times = times
        self.positions = positions
        # Each execution starts where the one before it ended: one time axis for the run.
        ends = {}
        for e, t in zip(executions, times):
            ends[e] = max(ends.get(e, 0.0), t)
        offset, self.offsets = 0.0, {}
        for e in sorted(ends):
            self.offsets[e] = offset
            offset += ends[e]
        self.run_times = [self.offsets[e] + t for e, t in zip(executions, times)]
        self.duration = self.run_times[-1]
        # The trace: (run time, force, target), sorted by run time.
        self.trace = sorted(
            (self.offsets.get(e, 0.0) + t, f, g) for e, t, f, g in trace
        )
        self.trace_times = [r[0] for r in self.trace]

    def frame_at(self, run_time):
        """The last frame at or before `run_time` (s on the run's axis)."""
        i = bisect.bisect_right(self.run_times, run_time) - 1
        return min(max(i, 0), len(self.run_times) - 1)

    def force_at(self, run_time):
        """(contact force, target) of the last tick at or before `run_time`; NaNs before."""
        i = bisect.bisect_right(self.trace_times, run_time) - 1
        if i < 0:
            return float("nan"), float("nan")
        return self.trace[i][1], self.trace[i][2]


def read_run(frames_csv, timeseries_csv):
    """Reads a results folder's two files; a missing column is a ValueError naming it."""
    with open(frames_csv, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2 or rows[0][:2] != ["execution", "t"]:
        raise ValueError(f"{frames_csv}: expected the columns execution, t, qpos0, ...")
    executions = [int(r[0]) for r in rows[1:]]
    times = [float(r[1]) for r in rows[1:]]
    positions = [[float(v) for v in r[2:]] for r in rows[1:]]
    trace = []
    with open(timeseries_csv, newline="") as f:
        reader = csv.DictReader(f)
        for name in ("execution", "t", "force_contact", "force_target"):
            if name not in (reader.fieldnames or []):
                raise ValueError(f"{timeseries_csv}: no column `{name}`")
        for r in reader:
            trace.append(
                (int(r["execution"]), float(r["t"]), float(r["force_contact"]),
                 float(r["force_target"]))
            )
    return Run(executions, times, positions, trace)


class Clock:
    """Run time against wall time at `speed` (1 = real time), with pause and steps."""

    def __init__(self, run, speed=1.0):
        self.run = run
        self.speed = speed
        self.paused = False
        self.run_time = 0.0
        self.last_wall = None

    def tick(self, wall):
        """Advances to wall time `wall` (s) and returns the frame to show."""
        if self.last_wall is not None and not self.paused:
            self.run_time += (wall - self.last_wall) * self.speed
        self.last_wall = wall
        self.run_time = min(self.run_time, self.run.duration)
        return self.run.frame_at(self.run_time)

    def toggle_pause(self):
        self.paused = not self.paused

    def step(self, frames):
        """Moves `frames` recorded frames on (or back, when negative), paused."""
        self.paused = True
        i = self.run.frame_at(self.run_time) + frames
        i = min(max(i, 0), len(self.run.run_times) - 1)
        self.run_time = self.run.run_times[i]

    def ended(self):
        return self.run_time >= self.run.duration

    def overlay(self):
        """The text beside the arm: (left column, right column)."""
        i = self.run.frame_at(self.run_time)
        force, target = self.run.force_at(self.run_time)
        state = "paused (space: play)" if self.paused else "playing (space: pause)"
        left = "\n".join(["execution", "time", "contact force", "target", state])
        right = "\n".join([
            f"{self.run.executions[i] + 1} of {len(self.run.offsets)}",
            f"{self.run.times[i]:.2f} s",
            f"{force:.2f} N",
            f"{target:.2f} N",
            "arrows: step",
        ])
        return left, right
