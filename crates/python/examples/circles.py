"""The Python twin of the Rust user-controller example (controllers::example::Circles):
circles of 2 cm radius on the perceived surface with a PI force loop along its normal. Every
operation on vectors and poses is the Rust building block's, and the scalar arithmetic is
written in the Rust code's order, so it computes the same summary as its twin, to the bit
(tests/test_twin.py)."""

import math

import ccdmp_bench as cb

APPROACH_S = 1.5
PERIOD_S = 2.0
RADIUS_M = 0.02
TAU = 2.0 * math.pi


class Circles:
    def __init__(self, robot, task):
        self.dt = robot.control_dt
        self.target_n = task.force_target_n
        self.compensation = cb.WristCompensation(robot)
        self.telemetry = cb.Telemetry()

    def reset(self, execution, obs):
        self.start = obs.tcp
        self.rotation = cb.aligned_orientation(obs.tcp, obs.surface_normal)
        self.impedance = cb.CartesianImpedance(obs.q)
        self.filter = cb.LowPass(50.0, self.dt)
        self.depth = -0.01
        self.tick_count = 0

    def tick(self, obs):
        dt = self.dt
        t = self.tick_count * dt
        self.tick_count += 1
        surface = obs.surface
        force = self.compensation.normal_force(obs)
        filtered = self.filter.update(force)
        phase = TAU * (max(t - APPROACH_S, 0.0) / PERIOD_S)
        c, s = math.cos(phase), math.sin(phase)
        local = [RADIUS_M * c, RADIUS_M * s, 0.0]
        if t < APPROACH_S:
            above = surface.transform_point([RADIUS_M, 0.0, 0.01])
            pose = cb.approach_pose(self.start, above, self.rotation, (t + dt) / APPROACH_S)
            torques = self.impedance.torques(obs, pose)
        else:
            error = self.target_n - filtered
            self.depth += min(max(0.04 * error, -0.02), 0.02) * dt
            k = self.depth + 2e-3 * error
            p = surface.transform_point([local[0] - 0.0 * k, local[1] - 0.0 * k, local[2] - 1.0 * k])
            pose = self.rotation.at(p)
            w = TAU / PERIOD_S
            rw, rww = RADIUS_M * w, RADIUS_M * w * w
            v = surface.rotate([-s * rw, c * rw, 0.0 * rw])
            a = surface.rotate([-c * rww, -s * rww, -0.0 * rww])
            torques = self.impedance.torques(obs, pose, [*v, 0.0, 0.0, 0.0], [*a, 0.0, 0.0, 0.0])
        tm = self.telemetry
        tm.period = 0 if t < APPROACH_S else int((t - APPROACH_S) / PERIOD_S)
        tm.normal_force = force
        tm.normal_force_filtered = filtered
        tm.desired = local
        tm.surface_frame = surface
        return torques


if __name__ == "__main__":
    sets = ["wiping.executions=1", "wiping.periods=3"]
    py = cb.evaluate(Circles, "wipe_flat", seeds=[1], overrides=sets, out="results/python-circles")
    rust = cb.run_method("circles", "wipe_flat", seeds=[1], overrides=sets, out="results/python-circles-rust")
    for e in (py, rust):
        r = e.rows[0]
        print(f"{r['method']}: converged RMSE {float(r['converged_rmse']):.6f} N, wall {float(r['wall_time_s']):.2f} s")
