//! How to write a controller of your own: circles of 2 cm radius on the perceived surface
//! with a PI force loop along its normal (no DMP, no learning), deliberately simple. It is
//! the example of `crates/harness/tests/user_controller.rs` (run on the shipped
//! `wipe_flat` and judged by MuJoCo's contact force like every method) and the Rust twin
//! of the Python example `crates/python/examples/circles.py`, which computes the same
//! summary to the bit.
//!
//! What a controller gets: an [`Observation`] (joint state, model terms, the raw wrist
//! reading, the perceived surface). What it must not do: read the simulator; it cannot,
//! since this crate does not depend on it. What it reports: [`Telemetry`] (the period it is
//! in, its force reading, what it wanted), for the records.

use crate::approach::{aligned_orientation, approach_pose};
use crate::{
    CartesianImpedance, Command, Controller, ControllerError, ImpedanceGains, LowPass, Observation,
    PoseTarget, RobotInfo, Telemetry, WristCompensation,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// Circles with a PI force loop.
pub struct Circles {
    robot: RobotInfo,
    target_n: f64,
    compensation: WristCompensation,
    impedance: CartesianImpedance,
    filter: LowPass,
    start: Isometry3<f64>,
    rotation: UnitQuaternion<f64>,
    depth: f64,
    tick: usize,
    telemetry: Telemetry,
}

/// The approach to 1 cm above the circle's start (s).
pub const APPROACH_S: f64 = 1.5;
/// One circle (s).
pub const PERIOD_S: f64 = 2.0;
/// The circle's radius (m).
pub const RADIUS_M: f64 = 0.02;

impl Circles {
    /// The controller for the arm `robot`, pressing with `target_n` (N).
    pub fn new(robot: RobotInfo, target_n: f64) -> Circles {
        Circles {
            robot,
            target_n,
            compensation: WristCompensation::from_robot(&robot),
            impedance: CartesianImpedance::new(ImpedanceGains::default(), Default::default()),
            filter: LowPass::new(50.0, robot.control_dt),
            start: Isometry3::identity(),
            rotation: UnitQuaternion::identity(),
            depth: 0.0,
            tick: 0,
            telemetry: Telemetry::default(),
        }
    }
}

impl Controller for Circles {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        self.start = obs.tcp;
        self.rotation = aligned_orientation(&obs.tcp.rotation, &obs.surface.normal());
        self.impedance = CartesianImpedance::new(ImpedanceGains::default(), obs.q);
        self.filter = LowPass::new(50.0, self.robot.control_dt);
        self.depth = -0.01;
        self.tick = 0;
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        let dt = self.robot.control_dt;
        let t = self.tick as f64 * dt;
        self.tick += 1;
        let surface = obs.surface.pose;
        let force = self.compensation.normal_force(
            &obs.wrist_force,
            &obs.wrist_frame,
            &obs.surface.normal(),
        );
        let filtered = self.filter.update(force);
        let phase = std::f64::consts::TAU * ((t - APPROACH_S).max(0.0) / PERIOD_S);
        let local = Vector3::new(RADIUS_M * phase.cos(), RADIUS_M * phase.sin(), 0.0);
        let target = if t < APPROACH_S {
            let above = surface * Point3::new(RADIUS_M, 0.0, 0.01);
            let pose = approach_pose(&self.start, &above, &self.rotation, (t + dt) / APPROACH_S);
            PoseTarget::at_rest(pose)
        } else {
            // PI force loop along the normal, at most 2 cm/s.
            let error = self.target_n - filtered;
            self.depth += (0.04 * error).clamp(-0.02, 0.02) * dt;
            let p = surface * Point3::from(local - Vector3::z() * (self.depth + 2e-3 * error));
            let pose = Isometry3::from_parts(Translation3::from(p.coords), self.rotation);
            // The circle's velocity and acceleration, fed forward.
            let w = std::f64::consts::TAU / PERIOD_S;
            let v = Vector3::new(-phase.sin(), phase.cos(), 0.0) * (RADIUS_M * w);
            let a = -Vector3::new(phase.cos(), phase.sin(), 0.0) * (RADIUS_M * w * w);
            let mut target = PoseTarget::at_rest(pose);
            target
                .twist
                .fixed_rows_mut::<3>(0)
                .copy_from(&(surface.rotation * v));
            target
                .acceleration
                .fixed_rows_mut::<3>(0)
                .copy_from(&(surface.rotation * a));
            target
        };
        self.impedance
            .torques_into(obs, &target, &mut command.torques);
        self.telemetry = Telemetry {
            period: if t < APPROACH_S {
                0
            } else {
                ((t - APPROACH_S) / PERIOD_S) as u32
            },
            normal_force: force,
            normal_force_filtered: filtered,
            desired: local,
            surface_frame: Some(surface),
            ..Telemetry::default()
        };
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}
