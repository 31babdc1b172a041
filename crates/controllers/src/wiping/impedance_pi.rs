//! `impedance_pi`: what a practitioner builds for force-controlled wiping without CC-DMP
//! (after Villani and De Schutter, "Force control", Springer Handbook of Robotics, 2nd ed.,
//! 2016, Sec. 9.4-9.5: impedance control with an outer force loop, and the estimate of the
//! contact normal from the force's direction).
//!
//! - **The surface frame** is the tracker's pose through a constant-velocity Kalman filter
//!   ([`PoseFilter`]), updated when a new tracker sample arrives and predicted in between.
//!   The pattern and the setting-point motion (the same DMPs every method learns from the
//!   demonstration) are re-expressed in that live frame every tick: no leader DMP, no
//!   coupling term.
//! - **The pressing normal** blends the filtered tracker normal with the direction of the
//!   wrist force, low-passed over several pattern circles so that friction, whose direction
//!   turns with the pattern, averages out: `n = normalize((1 - b) n_tracker + b n_force)`
//!   while in contact (`impedance_pi_normal_blend` = b). The pad is turned onto `n`.
//! - **The force loop** is a PI on the normal force giving a depth along `n`
//!   ([`PiDepth`]), saturated at the hover height above the surface and the pad's travel
//!   below it, its integral clamped to the same range (anti-windup). In the touch-down
//!   period the whole depth comes toward the surface no faster than the touch-down speed;
//!   after it the integral moves no faster than `impedance_pi_rate_limit_m_s`.
//!
//! Parameters (`wiping.impedance_pi_*`): tuned by `cargo xtask tune impedance_pi` on the
//! tuning set, like every method's (`scenarios/tuned/impedance_pi.toml`).

use cc_dmp::{PeriodicDmp, TwoLayerCcDmp};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::lead_in::LeadIn;
use super::pi_depth::PiDepth;
use super::WipingSetup;
use crate::approach::aligned_orientation;
use crate::{
    Command, Controller, ControllerError, LowPass, Observation, PoseTarget, Telemetry,
    WristCompensation,
};

/// The tracker's noise the filter assumes (m, one standard deviation per axis): the
/// realistic preset's tracker specification (0.3 mm).
pub const TRACKER_NOISE_M: f64 = 3e-4;
/// The same for its orientation (rad): 0.2 degrees.
pub const TRACKER_NOISE_RAD: f64 = 0.2 * std::f64::consts::PI / 180.0;
/// The deepest the force loop presses below the tracked surface (m): beyond the pad's
/// compliant travel a deeper target only winds the integral up.
pub const MAX_DEPTH_M: f64 = 0.03;
/// Cutoff of the low-pass on the wrist force's direction (Hz): 0.1 Hz attenuates the
/// friction that turns with a 2 s pattern circle to a fifth.
pub const FORCE_DIRECTION_CUTOFF_HZ: f64 = 0.1;

/// A constant-velocity Kalman filter on one coordinate: state (value, rate), process noise
/// a white acceleration of standard deviation `accel`, measurement noise `noise`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CvFilter {
    /// Value and rate (the coordinate's unit, m or rad, and that unit per second).
    pub x: [f64; 2],
    /// Covariance of `x` (the squares and product of its units).
    pub p: [[f64; 2]; 2],
    accel: f64,
    noise: f64,
}

impl CvFilter {
    /// At `value`, at rest, with the measurement's variance and a rate variance of
    /// (0.1 units/s)².
    pub fn new(value: f64, accel: f64, noise: f64) -> CvFilter {
        CvFilter {
            x: [value, 0.0],
            p: [[noise * noise, 0.0], [0.0, 0.01]],
            accel,
            noise,
        }
    }

    /// Predicts `dt` ahead.
    pub fn predict(&mut self, dt: f64) {
        let [x, v] = self.x;
        self.x = [x + v * dt, v];
        let p = self.p;
        let q = self.accel * self.accel;
        let (dt2, dt3, dt4) = (dt * dt, dt * dt * dt, dt * dt * dt * dt);
        self.p = [
            [
                p[0][0] + dt * (p[0][1] + p[1][0]) + dt2 * p[1][1] + q * dt4 / 4.0,
                p[0][1] + dt * p[1][1] + q * dt3 / 2.0,
            ],
            [p[1][0] + dt * p[1][1] + q * dt3 / 2.0, p[1][1] + q * dt2],
        ];
    }

    /// Corrects with a measurement `z` of the value.
    pub fn update(&mut self, z: f64) {
        let p = self.p;
        let s = p[0][0] + self.noise * self.noise;
        let k = [p[0][0] / s, p[1][0] / s];
        let r = z - self.x[0];
        self.x = [self.x[0] + k[0] * r, self.x[1] + k[1] * r];
        self.p = [
            [(1.0 - k[0]) * p[0][0], (1.0 - k[0]) * p[0][1]],
            [p[1][0] - k[1] * p[0][0], p[1][1] - k[1] * p[0][1]],
        ];
    }
}

/// The tracked surface pose through constant-velocity Kalman filters: one per position
/// axis, and one per axis of the rotation vector from the first pose (small rotations).
#[derive(Debug, Clone)]
pub struct PoseFilter {
    reference: UnitQuaternion<f64>,
    position: [CvFilter; 3],
    rotation: [CvFilter; 3],
    last_stamp: f64,
}

impl PoseFilter {
    /// At the tracker's pose `pose` taken at `stamp`; `accel` the expected acceleration
    /// (m/s²; the angular one is `accel` per 0.1 m).
    pub fn new(pose: &Isometry3<f64>, stamp: f64, accel: f64) -> PoseFilter {
        let p = pose.translation.vector;
        PoseFilter {
            reference: pose.rotation,
            position: [0, 1, 2].map(|i| CvFilter::new(p[i], accel, TRACKER_NOISE_M)),
            rotation: [0; 3].map(|_| CvFilter::new(0.0, accel / 0.1, TRACKER_NOISE_RAD)),
            last_stamp: stamp,
        }
    }

    /// One control tick of `dt`: predicts, and corrects when the tracker's sample is new.
    pub fn step(&mut self, dt: f64, pose: &Isometry3<f64>, stamp: f64) {
        for f in self.position.iter_mut().chain(self.rotation.iter_mut()) {
            f.predict(dt);
        }
        if stamp > self.last_stamp {
            self.last_stamp = stamp;
            let rv = (self.reference.inverse() * pose.rotation).scaled_axis();
            for i in 0..3 {
                self.position[i].update(pose.translation.vector[i]);
                self.rotation[i].update(rv[i]);
            }
        }
    }

    /// The filtered pose.
    pub fn pose(&self) -> Isometry3<f64> {
        let p = Vector3::new(
            self.position[0].x[0],
            self.position[1].x[0],
            self.position[2].x[0],
        );
        let rv = Vector3::new(
            self.rotation[0].x[0],
            self.rotation[1].x[0],
            self.rotation[2].x[0],
        );
        Isometry3::from_parts(
            Translation3::from(p),
            self.reference * UnitQuaternion::from_scaled_axis(rv),
        )
    }

    /// The filtered linear (m/s) and angular (rad/s, world; small-rotation approximation)
    /// velocities.
    pub fn velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        let v = Vector3::new(
            self.position[0].x[1],
            self.position[1].x[1],
            self.position[2].x[1],
        );
        let w = Vector3::new(
            self.rotation[0].x[1],
            self.rotation[1].x[1],
            self.rotation[2].x[1],
        );
        (v, self.reference * w)
    }
}

/// One execution's state.
#[derive(Debug, Clone)]
struct Execution {
    filter: PoseFilter,
    /// Reset, tare, filter and approach.
    lead_in: LeadIn,
    /// The pad's orientation relative to the surface frame (pad against the surface).
    relative: UnitQuaternion<f64>,
    motion: TwoLayerCcDmp<PeriodicDmp>,
    /// The wrist force's direction, low-passed (world, N).
    force_direction: [LowPass; 3],
    /// The PI loop.
    pi: PiDepth,
    period: u32,
    last_phase: f64,
}

/// The practitioner's baseline (`impedance_pi`).
#[derive(Debug, Clone)]
pub struct ImpedancePi {
    setup: WipingSetup,
    compensation: WristCompensation,
    exec: Option<Execution>,
    telemetry: Telemetry,
}

impl ImpedancePi {
    /// The controller.
    pub fn new(setup: WipingSetup) -> ImpedancePi {
        ImpedancePi {
            compensation: WristCompensation::from_robot(&setup.robot),
            setup,
            exec: None,
            telemetry: Telemetry::default(),
        }
    }

    fn start_execution(&self, obs: &Observation) -> Execution {
        let w = &self.setup.config;
        let dt = self.setup.robot.control_dt;
        let frame = obs.surface.pose;
        let relative = frame.rotation.inverse()
            * aligned_orientation(&obs.tcp.rotation, &(frame.rotation * Vector3::z()));
        let motion = self.setup.motion(0.0);
        let last_phase = motion.pattern().phase();
        Execution {
            filter: PoseFilter::new(&frame, obs.surface.stamp, w.impedance_pi_filter_accel_m_s2),
            lead_in: LeadIn::start(&self.setup, obs),
            relative,
            motion,
            force_direction: [0; 3].map(|_| LowPass::new(FORCE_DIRECTION_CUTOFF_HZ, dt)),
            pi: PiDepth::at(-w.hover_m),
            period: 0,
            last_phase,
        }
    }
}

impl Execution {
    /// The pressing normal: the tracked one blended with the wrist force's low-passed
    /// direction while the force presses (`blend` b, 0-1), and the force direction's filter
    /// fed with this tick's external force `external` (world, N).
    fn normal(
        &mut self,
        tracked: &Vector3<f64>,
        external: &Vector3<f64>,
        blend: f64,
        force_target: f64,
    ) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for i in 0..3 {
            f[i] = self.force_direction[i].update(external[i]);
        }
        let pressing = f.dot(tracked) > 0.5 * force_target;
        if pressing && blend > 0.0 {
            ((1.0 - blend) * tracked + blend * f.normalize())
                .try_normalize(1e-9)
                .unwrap_or(*tracked)
        } else {
            *tracked
        }
    }
}

impl Controller for ImpedancePi {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        self.exec = Some(self.start_execution(obs));
        self.telemetry = Telemetry::default();
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        let Some(ex) = self.exec.as_mut() else {
            return;
        };
        let w = &self.setup.config;
        let dt = self.setup.robot.control_dt;
        ex.filter.step(dt, &obs.surface.pose, obs.surface.stamp);
        let frame = ex.filter.pose();
        let (frame_velocity, frame_angular) = ex.filter.velocity();
        let tracked_normal = frame.rotation * Vector3::z();
        let external = ex.lead_in.external_force(&mut self.compensation, obs);
        let normal = if ex.lead_in.in_approach() {
            tracked_normal
        } else {
            ex.normal(
                &tracked_normal,
                &external,
                w.impedance_pi_normal_blend,
                w.force_target_n,
            )
        };
        let sensed = ex.lead_in.filter(external.dot(&normal));
        let filtered = sensed.filtered;
        let tick_period = ex.period;
        // The pad against the pressing normal.
        let turn = UnitQuaternion::rotation_between(&tracked_normal, &normal)
            .unwrap_or_else(UnitQuaternion::identity);
        let rotation = turn * frame.rotation * ex.relative;
        let (target, desired, depth) = if sensed.approaching {
            let target = ex.lead_in.approach_target(sensed.tick, &frame, &rotation);
            (target, ex.lead_in.start_local(), -w.hover_m)
        } else {
            let error = w.force_target_n - filtered;
            let limits = w.depth_rate_limits(tick_period, w.impedance_pi_rate_limit_m_s);
            let depth = ex.pi.step(
                error,
                (w.impedance_pi_kp_m_per_n, w.impedance_pi_ki_m_per_ns),
                limits,
                (w.hover_m, MAX_DEPTH_M),
                dt,
            );
            let local = ex.motion.step(dt, &Vector3::zeros());
            let phase = ex.motion.pattern().phase();
            if phase < ex.last_phase - std::f64::consts::PI {
                ex.period += 1;
            }
            ex.last_phase = phase;
            let r = frame.rotation;
            let on_surface = frame * Point3::from(local.position);
            let position = on_surface - normal * depth;
            // The pattern's velocity in the live frame: its own, plus the frame's motion.
            let lever = r * local.position;
            let target = PoseTarget::moving(
                &position.coords,
                rotation,
                (
                    &(r * local.velocity + frame_velocity + frame_angular.cross(&lever)),
                    &frame_angular,
                ),
                &(r * local.acceleration),
            );
            (target, local.position - Vector3::z() * depth, depth)
        };
        ex.lead_in.torques_into(obs, &target, command);
        self.telemetry = Telemetry {
            period: tick_period,
            phase: ex.last_phase,
            normal_force: sensed.force,
            normal_force_filtered: filtered,
            desired,
            target_depth: depth,
            surface_frame: Some(frame),
            ..Telemetry::default()
        };
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A constant-velocity filter fed exact samples of a ramp converges to its value and
    /// rate (the model holds exactly: no bias is left).
    #[test]
    fn the_filter_follows_a_ramp_without_bias() {
        let mut f = CvFilter::new(0.0, 1.0, 1e-4);
        let dt = 0.001;
        for k in 1..=3000 {
            f.predict(dt);
            f.update(0.05 * k as f64 * dt);
        }
        assert_relative_eq!(f.x[0], 0.15, epsilon = 1e-6);
        assert_relative_eq!(f.x[1], 0.05, epsilon = 1e-3);
    }

    /// Between tracker samples the filter predicts: a stale sample does not correct it.
    #[test]
    fn a_stale_sample_is_not_fused_again() {
        let pose = Isometry3::translation(0.1, 0.0, 0.0);
        let mut f = PoseFilter::new(&Isometry3::identity(), 0.0, 2.0);
        f.step(0.001, &pose, 0.001);
        let once = f.pose().translation.vector.x;
        f.step(0.001, &pose, 0.001);
        assert_relative_eq!(
            f.pose().translation.vector.x,
            once + 0.001 * f.velocity().0.x,
            epsilon = 1e-12
        );
    }
}
