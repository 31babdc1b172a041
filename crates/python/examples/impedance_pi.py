"""An impedance-plus-PI wiping controller in Python: back-and-forth strokes on the perceived
surface, the depth of the impedance target set by a PI loop on the wrist force, compensated
for the tool and tared at rest before the approach (as every shipped method does).
No primitive and no learning: the benchmark's simplest honest baseline, written outside it
and judged by MuJoCo's contact force through the same driver, sensing and worlds."""

import math

import ccdmp_bench as cb


class ImpedancePI:
    kp = 0.002  # depth per newton of error, at once (m/N)
    ki = 0.04  # depth rate per newton of error (m/(N s)), at most MAX_RATE
    max_rate = 0.02  # the integral's speed limit (m/s)
    stroke_m = 0.03  # half the stroke (m)
    hover_m = 0.01  # the approach ends this far above the surface (m)

    def __init__(self, robot, task):
        self.dt, self.task = robot.control_dt, task
        self.compensation = cb.WristCompensation(robot)
        self.telemetry = cb.Telemetry()

    def reset(self, execution, obs):
        self.start, self.n, self.tare = obs.tcp, 0, cb.Tare()
        self.rotation = cb.aligned_orientation(obs.tcp, obs.surface_normal)
        self.impedance = cb.CartesianImpedance(obs.q, self.task.impedance)
        self.filter = cb.LowPass(self.task.lowpass_hz, self.dt)
        self.integral = -self.hover_m

    def tick(self, obs):
        n, t_a = self.n, self.task.approach_time_s
        t, self.n, approach = n * self.dt, n + 1, round(t_a / self.dt)
        surface, period_s = obs.surface, self.task.period_s
        force = self.tare.normal_force(self.compensation, n, approach, obs)
        filtered = self.filter.update(force)
        if t < t_a:
            # Still for the tare's window, then to above the surface.
            hold = cb.Tare.window(approach)
            s = max(n + 1 - hold, 0) / max(approach - hold, 1)
            above = surface.transform_point([0.0, 0.0, self.hover_m])
            torques = self.impedance.torques(obs, cb.approach_pose(self.start, above, self.rotation, s))
            period = 0
        else:
            error = self.task.force_target_n - filtered
            rate = min(max(self.ki * error, -self.max_rate), self.max_rate)
            self.integral += rate * self.dt
            depth = self.integral + self.kp * error
            w = 2.0 * math.pi / period_s
            x = self.stroke_m * math.sin(w * (t - t_a))
            v = surface.rotate([self.stroke_m * w * math.cos(w * (t - t_a)), 0.0, 0.0])
            pose = self.rotation.at(surface.transform_point([x, 0.0, -depth]))
            torques = self.impedance.torques(obs, pose, [*v, 0.0, 0.0, 0.0])
            period = int((t - t_a) / period_s)
            self.telemetry.target_depth = depth
            self.telemetry.desired = [x, 0.0, -depth]
        tm = self.telemetry
        tm.period, tm.normal_force, tm.normal_force_filtered = period, force, filtered
        tm.surface_frame = surface
        return torques


if __name__ == "__main__":
    for scenario in ("wipe_flat", "wipe_incline_10deg_unknown"):
        e = cb.evaluate(ImpedancePI, scenario, seeds=range(1, 4), out="results/python-impedance-pi")
        print(f"{scenario}: converged force RMSE {e.mean('converged_rmse'):.3f} N over {len(e.rows)} seeds, "
              f"stopped {[r['stopped_reason'] for r in e.rows if r['stopped_reason']]}")
