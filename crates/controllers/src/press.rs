//! The foundation's task: press the pad on one point of the perceived surface at a target
//! force, with a rate-limited PI loop along the normal that moves the impedance target
//! into the surface.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::approach::{aligned_orientation, approach_fraction, approach_pose};
use crate::{
    CartesianImpedance, Command, Controller, ControllerError, ImpedanceGains, LowPass, Observation,
    PoseTarget, RobotInfo, Tare, Telemetry, WristCompensation,
};

/// The `[press]` table of a scenario.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PressConfig {
    /// Target normal force F_g (N). Typical 2-30. Range (0, 50] N.
    pub force_target_n: f64,
    /// Contact point in the surface frame (m), x and y. Range [-0.15, 0.15] m each.
    #[serde(default)]
    pub contact_point_m: [f64; 2],
    /// Height above the surface where the approach ends and the force loop starts (m).
    /// Range [0, 0.2] m.
    #[serde(default = "default_start_height")]
    pub start_height_m: f64,
    /// Proportional gain of the force loop (m/N). Range [0, 1] m/N.
    #[serde(default = "default_kp")]
    pub kp: f64,
    /// Integral gain of the force loop (m/(N s)). Range [0, 100] m/(N s).
    #[serde(default = "default_ki")]
    pub ki: f64,
    /// Fastest the loop may move the target along the normal (m/s). Range (0, 1] m/s.
    #[serde(default = "default_max_speed")]
    pub max_speed_m_s: f64,
}

fn default_start_height() -> f64 {
    0.02
}
fn default_kp() -> f64 {
    2.0e-4
}
fn default_ki() -> f64 {
    5.0e-3
}
fn default_max_speed() -> f64 {
    0.03
}

/// The press controller: approach above the contact point (minimum jerk), then the PI
/// force loop.
#[derive(Debug, Clone)]
pub struct PressController {
    config: PressConfig,
    impedance_gains: ImpedanceGains,
    approach_time_s: f64,
    lowpass_hz: f64,
    robot: RobotInfo,
    compensation: WristCompensation,
    impedance: CartesianImpedance,
    filter: LowPass,
    tare: Tare,
    start_pose: Isometry3<f64>,
    rel_rotation: UnitQuaternion<f64>,
    integral_depth: f64,
    telemetry: Telemetry,
}

impl PressController {
    /// A press controller; `approach_time_s` is the time from the start pose to above the
    /// contact point, `lowpass_hz` the wrist force filter's cutoff (0 = none).
    pub fn new(
        config: PressConfig,
        impedance_gains: ImpedanceGains,
        approach_time_s: f64,
        lowpass_hz: f64,
        robot: RobotInfo,
    ) -> PressController {
        PressController {
            compensation: WristCompensation::from_robot(&robot),
            impedance: CartesianImpedance::new(impedance_gains, Default::default()),
            filter: LowPass::new(lowpass_hz, robot.control_dt),
            tare: Tare::default(),
            integral_depth: -config.start_height_m,
            config,
            impedance_gains,
            approach_time_s,
            lowpass_hz,
            robot,
            start_pose: Isometry3::identity(),
            rel_rotation: UnitQuaternion::identity(),
            telemetry: Telemetry::default(),
        }
    }
}

impl Controller for PressController {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        // Orientation relationship to the surface: the pad's axis against the normal.
        self.start_pose = obs.tcp;
        self.rel_rotation = obs.surface.pose.rotation.inverse()
            * aligned_orientation(&obs.tcp.rotation, &obs.surface.normal());
        self.impedance = CartesianImpedance::new(self.impedance_gains, obs.q);
        self.filter = LowPass::new(self.lowpass_hz, self.robot.control_dt);
        self.integral_depth = -self.config.start_height_m;
        self.telemetry = Telemetry::default();
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        let p = &self.config;
        let dt = self.robot.control_dt;
        let normal = obs.surface.normal();
        let dt_ticks = |t: f64| (t / dt).round() as usize;
        let force = self.tare.normal_force(
            &mut self.compensation,
            (dt_ticks(obs.time), dt_ticks(self.approach_time_s)),
            obs,
            &normal,
        );
        let filtered = self.filter.update(force);
        let (cx, cy) = (p.contact_point_m[0], p.contact_point_m[1]);
        let t = obs.time;
        let target_rotation = obs.surface.pose.rotation * self.rel_rotation;
        let depth;
        let target = if t < self.approach_time_s {
            let above = obs.surface.pose * Point3::new(cx, cy, p.start_height_m);
            depth = -p.start_height_m;
            approach_pose(
                &self.start_pose,
                &above,
                &target_rotation,
                approach_fraction(dt_ticks(t), dt_ticks(self.approach_time_s)),
            )
        } else {
            // PI force loop along the normal (rate-limited), moving the target into the
            // surface.
            let error = p.force_target_n - filtered;
            let rate = (p.ki * error).clamp(-p.max_speed_m_s, p.max_speed_m_s);
            self.integral_depth += rate * dt;
            depth = self.integral_depth + p.kp * error;
            let point = obs.surface.pose * Point3::new(cx, cy, -depth);
            Isometry3::from_parts(Translation3::from(point.coords), target_rotation)
        };
        self.impedance
            .torques_into(obs, &PoseTarget::at_rest(target), &mut command.torques);
        self.telemetry = Telemetry {
            normal_force: force,
            normal_force_filtered: filtered,
            target_depth: depth,
            ..Telemetry::default()
        };
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}
