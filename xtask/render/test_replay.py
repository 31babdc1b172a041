"""Headless test of the replay logic of `cargo xtask view` (run by `cargo test -p xtask`)."""

import math
import os
import tempfile
import unittest

import replay


def two_executions():
    # Frames at 10 Hz for 1 s in each of two executions; the trace at 100 Hz.
    ex, t, q = [], [], []
    for e in (0, 1):
        for k in range(11):
            ex.append(e)
            t.append(k / 10)
            q.append([float(e), k / 10])
    trace = [(e, k / 100, 5.0 + e + k / 1000, 5.0) for e in (0, 1) for k in range(101)]
    return replay.Run(ex, t, q, trace)


class ReplayTest(unittest.TestCase):
    def test_real_time_shows_the_frame_of_the_moment(self):
        clock = replay.Clock(two_executions())
        self.assertEqual(clock.tick(100.0), 0)
        # 0.55 s later: the frame at 0.5 s of the first execution.
        self.assertEqual(clock.tick(100.55), 5)
        # 1.25 s on the run's axis: the second execution's frame at 0.2 s.
        i = clock.tick(100.0 + 1.25)
        self.assertEqual((clock.run.executions[i], clock.run.times[i]), (1, 0.2))
        # It holds the last frame at the end.
        self.assertEqual(clock.tick(200.0), 21)
        self.assertTrue(clock.ended())

    def test_pause_holds_the_frame_and_play_goes_on_from_it(self):
        clock = replay.Clock(two_executions())
        clock.tick(0.0)
        clock.tick(0.3)
        clock.toggle_pause()
        self.assertEqual(clock.tick(5.0), 3)
        clock.toggle_pause()
        self.assertEqual(clock.tick(5.2), 5)
        clock.step(-2)
        self.assertTrue(clock.paused)
        self.assertEqual(clock.tick(9.0), 3)

    def test_the_overlay_numbers_executions_from_one_and_shows_force_and_target(self):
        clock = replay.Clock(two_executions())
        clock.tick(0.0)
        clock.tick(1.5)
        left, right = clock.overlay()
        self.assertIn("contact force", left)
        self.assertIn("target", left)
        lines = right.split("\n")
        self.assertEqual(lines[0], "2 of 2")
        self.assertEqual(lines[2], "6.05 N")  # 5 + 1 + 50 / 1000 at 0.5 s of the second
        self.assertEqual(lines[3], "5.00 N")
        self.assertTrue(math.isnan(replay.Run([0], [0.5], [[0.0]], []).force_at(0.1)[0]))

    def test_a_results_folder_is_read_and_a_missing_column_named(self):
        with tempfile.TemporaryDirectory() as d:
            frames = os.path.join(d, "frames.csv")
            series = os.path.join(d, "timeseries.csv")
            with open(frames, "w") as f:
                f.write("execution,t,qpos0\n0,0.0,0.1\n0,0.5,0.2\n")
            with open(series, "w") as f:
                f.write("execution,t,force_contact,force_target\n0,0.0,1.0,5.0\n")
            run = replay.read_run(frames, series)
            self.assertEqual(run.positions, [[0.1], [0.2]])
            with open(series, "w") as f:
                f.write("execution,t,force_contact\n0,0.0,1.0\n")
            with self.assertRaisesRegex(ValueError, "force_target"):
                replay.read_run(frames, series)


if __name__ == "__main__":
    unittest.main()
