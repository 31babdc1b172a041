//! Wrist force processing: what a real robot does with its F/T sensor.
//!
//! MuJoCo's `force` sensor at the wrist site reports the interaction between the tool
//! (the site's body) and the flange, in the site frame. That reading contains the weight
//! of everything below the sensor (tool and pad), so the external force is recovered by
//! rotating the reading into the world and removing the tool's weight, which depends on
//! the pose ([`WristCompensation`]). A real sensor's zero is off after mounting and
//! drifts, so the compensation also removes a bias measured in free air just before
//! contact ([`Tare`], what a robot programmer does with an F/T sensor's "bias" command).
//! [`LowPass`] is an optional first-order filter.

use nalgebra::{UnitQuaternion, Vector3};

use crate::Observation;

/// The sign that relates MuJoCo's `force` sensor reading to the force the tool exerts on
/// the flange: `R * reading = SENSOR_SIGN * (force of tool on flange)`. MuJoCo reports
/// the force the parent (flange) exerts on the child (tool), so the sign is -1: a tool
/// hanging at rest reads its weight pointing *up* in the world. Checked against the
/// engine by control-loop's test `wrist_reading_at_rest_is_tool_weight`.
pub const SENSOR_SIGN: f64 = -1.0;

/// Tool-weight compensation of the wrist force reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristCompensation {
    /// Mass below the sensor (kg): the tool and the pad. Typically 0.2-1 kg.
    pub tool_mass: f64,
    /// Gravity in the world (m/s^2), usually (0, 0, -9.81).
    pub gravity: Vector3<f64>,
    /// The sensor's zero offset, sensor frame (N), subtracted from every reading; set by
    /// [`Tare`], zero until then.
    pub bias: Vector3<f64>,
    /// Centre of mass of the tool and pad in the sensor frame (m); its weight's moment is
    /// removed from the torque reading.
    pub tool_com: Vector3<f64>,
    /// The tool-centre point (the pad's face centre) in the sensor frame (m), about which
    /// [`WristCompensation::external_torque_at_tcp`] reports the torque.
    pub tcp_offset: Vector3<f64>,
    /// The torque channels' zero offset, sensor frame (N m); set by [`Tare`].
    pub torque_bias: Vector3<f64>,
}

impl WristCompensation {
    /// The compensation for the tool the robot carries.
    pub fn from_robot(robot: &crate::RobotInfo) -> WristCompensation {
        WristCompensation {
            tool_mass: robot.tool_mass,
            gravity: robot.gravity,
            bias: Vector3::zeros(),
            tool_com: robot.tool_com,
            tcp_offset: robot.tcp_offset,
            torque_bias: Vector3::zeros(),
        }
    }

    /// What a bias-free torque channel reads in free air in `frame` (sensor frame, N m):
    /// the moment of the tool's weight about the sensor.
    pub fn free_air_torque_reading(&self, frame: &UnitQuaternion<f64>) -> Vector3<f64> {
        let moment = (frame * self.tool_com).cross(&(self.tool_mass * self.gravity));
        SENSOR_SIGN * (frame.inverse() * moment)
    }

    /// The moment the environment exerts on the tool about the tool-centre point, world
    /// frame (N m), from the raw force and torque readings (sensor frame).
    ///
    /// Moment balance about the sensor: `T_flange_on_tool + c x m g + T_env = 0` with `c`
    /// the centre of mass; the reading in the world is `-SENSOR_SIGN * T_flange_on_tool`,
    /// so `T_env = SENSOR_SIGN * R t - c x m g`; moved to the tool-centre point `p`:
    /// `T_env - p x F_env`. A flat pad pressed at a point `r` off its centre with normal
    /// force `F n` reads `r x F n` here: the tangential part says where the contact is.
    pub fn external_torque_at_tcp(
        &self,
        force_reading: &Vector3<f64>,
        torque_reading: &Vector3<f64>,
        frame: &UnitQuaternion<f64>,
    ) -> Vector3<f64> {
        let weight = self.tool_mass * self.gravity;
        let about_sensor = SENSOR_SIGN * (frame * (torque_reading - self.torque_bias))
            - (frame * self.tool_com).cross(&weight);
        let force = self.external_force(force_reading, frame);
        about_sensor - (frame * self.tcp_offset).cross(&force)
    }

    /// What a bias-free sensor reads in free air in `frame` (sensor frame, N): the tool's
    /// weight.
    pub fn free_air_reading(&self, frame: &UnitQuaternion<f64>) -> Vector3<f64> {
        SENSOR_SIGN * (frame.inverse() * (self.tool_mass * self.gravity))
    }

    /// The force the environment exerts on the tool, world frame (N), from the raw reading
    /// in the sensor frame and the sensor frame's orientation.
    ///
    /// Static balance of the tool: `F_flange_on_tool + m g + F_env = 0`. The reading in
    /// the world is `R f = -SENSOR_SIGN * F_flange_on_tool`, so
    /// `F_env = SENSOR_SIGN * R f - m g` (with `SENSOR_SIGN = -1`: `-R f - m g`). Inertial forces of the tool (m a) are not removed, as on a real
    /// robot without an accelerometer; they are small at wiping speeds.
    pub fn external_force(
        &self,
        reading: &Vector3<f64>,
        frame: &UnitQuaternion<f64>,
    ) -> Vector3<f64> {
        SENSOR_SIGN * (frame * (reading - self.bias)) - self.tool_mass * self.gravity
    }

    /// Normal force on the surface (N, positive when the tool presses on it): the
    /// external force on the tool along the surface's outward normal.
    pub fn normal_force(
        &self,
        reading: &Vector3<f64>,
        frame: &UnitQuaternion<f64>,
        surface_normal: &Vector3<f64>,
    ) -> f64 {
        self.external_force(reading, frame).dot(surface_normal)
    }
}

/// Taring at rest in free air: over the first [`Tare::TICKS`] control ticks of an
/// execution the arm holds its start pose (the approach waits for it, see
/// [`crate::approach::approach_fraction`]), the readings minus the tool's expected weight
/// are averaged, and that average becomes the compensation's bias: what a robot
/// programmer does with an F/T sensor's "bias" command before moving to contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tare {
    sum: Vector3<f64>,
    torque_sum: Vector3<f64>,
    count: usize,
}

impl Tare {
    /// Ticks averaged (0.1 s at 1 kHz: the noise of the mean is a tenth of a reading's).
    pub const TICKS: usize = 100;

    /// The ticks the arm holds still for the tare in an approach of `approach_ticks`
    /// (at most half of it).
    pub fn window(approach_ticks: usize) -> usize {
        Tare::TICKS.min(approach_ticks / 2)
    }

    /// Feeds the wrist readings of control tick `tick` of an execution whose approach
    /// lasts `approach_ticks`; after the window the averages become `compensation.bias`
    /// and `compensation.torque_bias`. Allocates nothing.
    pub fn track(
        &mut self,
        compensation: &mut WristCompensation,
        (tick, approach_ticks): (usize, usize),
        obs: &Observation,
    ) {
        if tick == 0 {
            *self = Tare::default();
        }
        let window = Tare::window(approach_ticks);
        let frame = &obs.wrist_frame;
        if tick < window {
            self.sum += obs.wrist_force - compensation.free_air_reading(frame);
            self.torque_sum += obs.wrist_torque - compensation.free_air_torque_reading(frame);
            self.count += 1;
        } else if tick == window && self.count > 0 {
            compensation.bias = self.sum / self.count as f64;
            compensation.torque_bias = self.torque_sum / self.count as f64;
        }
    }

    /// [`Tare::track`] with tick `tick`'s readings, then the normal force on the surface
    /// along `surface_normal` (N) from the tared, compensated reading.
    pub fn normal_force(
        &mut self,
        compensation: &mut WristCompensation,
        ticks: (usize, usize),
        obs: &Observation,
        surface_normal: &Vector3<f64>,
    ) -> f64 {
        self.track(compensation, ticks, obs);
        compensation.normal_force(&obs.wrist_force, &obs.wrist_frame, surface_normal)
    }
}

/// First-order low-pass filter `y += alpha (x - y)`, `alpha = dt / (dt + 1 / (2 pi fc))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    alpha: f64,
    state: Option<f64>,
}

impl LowPass {
    /// A filter with cutoff `cutoff_hz` (Hz) sampled every `dt` seconds. A cutoff of
    /// zero or below, or infinite, passes the signal through unchanged.
    pub fn new(cutoff_hz: f64, dt: f64) -> LowPass {
        LowPass {
            alpha: LowPass::alpha(cutoff_hz, dt),
            state: None,
        }
    }

    /// The first-order filter's weight of a new sample, `dt / (dt + RC)` with
    /// `RC = 1 / (2 pi cutoff_hz)`; 1 (no filtering) for a cutoff of zero or below, or
    /// infinite.
    pub fn alpha(cutoff_hz: f64, dt: f64) -> f64 {
        if cutoff_hz > 0.0 && cutoff_hz.is_finite() {
            let rc = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
            dt / (dt + rc)
        } else {
            1.0
        }
    }

    /// Feeds one sample and returns the filtered value (the first sample passes unchanged).
    pub fn update(&mut self, x: f64) -> f64 {
        let y = match self.state {
            None => x,
            Some(y) => y + self.alpha * (x - y),
        };
        self.state = Some(y);
        y
    }

    /// The last output, if any.
    pub fn value(&self) -> Option<f64> {
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn low_pass_step_response_is_first_order() {
        // After n samples of a unit step the output is 1 - (1 - alpha)^n exactly.
        let dt = 0.002;
        let mut f = LowPass::new(10.0, dt);
        f.update(0.0);
        let alpha = dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * 10.0));
        let mut y = 0.0;
        for _ in 0..50 {
            y = f.update(1.0);
        }
        assert_relative_eq!(y, 1.0 - (1.0 - alpha).powi(50), epsilon = 1e-12);
    }

    #[test]
    fn compensation_removes_weight_in_any_pose() {
        // A tool of 0.3 kg at rest, no contact: the sensor (in any orientation) reads the
        // weight rotated into its frame; the compensated force must vanish.
        let comp = WristCompensation {
            tool_mass: 0.3,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            bias: Vector3::zeros(),
            tool_com: Vector3::new(0.004, -0.002, 0.05),
            tcp_offset: Vector3::new(0.0, 0.0, 0.09),
            torque_bias: Vector3::zeros(),
        };
        for angle in [0.0, 0.5, 1.0, std::f64::consts::FRAC_PI_2, 2.5] {
            let frame = UnitQuaternion::from_euler_angles(angle, 0.3 * angle, -angle);
            let weight_world = comp.tool_mass * comp.gravity;
            let reading = frame.inverse() * (SENSOR_SIGN * weight_world);
            let f = comp.external_force(&reading, &frame);
            assert_relative_eq!(f.norm(), 0.0, epsilon = 1e-12);
            let t = comp.free_air_torque_reading(&frame);
            let m = comp.external_torque_at_tcp(&reading, &t, &frame);
            assert_relative_eq!(m.norm(), 0.0, epsilon = 1e-12);
        }
    }

    /// The full balance, closed form: the tool's weight acting at a centre of mass off the
    /// axis and a contact force off the pad's centre at once, the flange holding both. The
    /// readings are built from the flange's force and moment on the tool (not from the
    /// compensation's own formulas); the moment about the tcp must be the contact's alone.
    #[test]
    fn weight_off_the_axis_and_a_contact_leave_only_the_contact_moment() {
        let comp = WristCompensation {
            tool_mass: 0.3,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            bias: Vector3::zeros(),
            tool_com: Vector3::new(0.01, -0.005, 0.05),
            tcp_offset: Vector3::new(0.0, 0.0, 0.09),
            torque_bias: Vector3::zeros(),
        };
        let frame = UnitQuaternion::from_euler_angles(2.8, 0.3, -0.7);
        let weight = comp.tool_mass * comp.gravity;
        let f_env = frame * Vector3::new(0.4, -0.2, -5.0);
        let r = frame * Vector3::new(-0.012, 0.02, 0.0);
        let contact_point = frame * comp.tcp_offset + r;
        let com = frame * comp.tool_com;
        // Static balance about the sensor: the flange's force and moment on the tool.
        let f_flange = -(weight + f_env);
        let t_flange = -(com.cross(&weight) + contact_point.cross(&f_env));
        // The sensor reports what the flange exerts, as `-SENSOR_SIGN` times it in the world.
        let force_reading = frame.inverse() * (-SENSOR_SIGN * f_flange);
        let torque_reading = frame.inverse() * (-SENSOR_SIGN * t_flange);
        assert_relative_eq!(
            comp.external_force(&force_reading, &frame),
            f_env,
            epsilon = 1e-12
        );
        let m = comp.external_torque_at_tcp(&force_reading, &torque_reading, &frame);
        assert_relative_eq!(m, r.cross(&f_env), epsilon = 1e-12);
    }

    #[test]
    fn a_press_off_the_pad_centre_reads_its_moment_about_the_tcp() {
        // The tool hanging weightless (no gravity), pressed by 5 N along its axis at a
        // point r off the face centre: the torque about the tcp is r x F (closed form).
        let comp = WristCompensation {
            tool_mass: 0.3,
            gravity: Vector3::zeros(),
            bias: Vector3::zeros(),
            tool_com: Vector3::new(0.0, 0.0, 0.05),
            tcp_offset: Vector3::new(0.0, 0.0, 0.09),
            torque_bias: Vector3::zeros(),
        };
        let frame = UnitQuaternion::from_euler_angles(0.4, -0.2, 1.0);
        let f_env = frame * Vector3::new(0.0, 0.0, -5.0);
        let r = frame * Vector3::new(0.02, -0.01, 0.0);
        let point = frame * comp.tcp_offset + r;
        // The readings: what the flange exerts balances the environment (SENSOR_SIGN).
        let force_reading = frame.inverse() * (SENSOR_SIGN * f_env);
        let torque_reading = frame.inverse() * (SENSOR_SIGN * point.cross(&f_env));
        let m = comp.external_torque_at_tcp(&force_reading, &torque_reading, &frame);
        assert_relative_eq!(m, r.cross(&f_env), epsilon = 1e-12);
    }
}
