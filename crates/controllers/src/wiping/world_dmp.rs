//! `world_dmp_force`: what a user gets without the CC-DMP. The same periodic pattern and
//! setting-point motion as ordinary DMPs in the world frame, placed once on the surface as
//! perceived at the start of each execution (no leader updates while it moves), with a
//! PI force loop along that initial normal (the foundation's press loop, [`PiDepth`]). Its
//! whole commanded depth moves no faster than the touch-down speed during the touch-down
//! period, so the pad meets the surface as gently as the CC-DMP's does, and its integral
//! no faster than its own limit (`wiping.world_rate_limit_m_s`) after it. The depth is not
//! saturated: the surface may move any distance along the initial normal.
//!
//! Parameters (`wiping.world_kp_m_per_n`, `wiping.world_ki_m_per_ns`,
//! `wiping.world_rate_limit_m_s`): tuned by `cargo xtask tune world_dmp_force` on the tuning
//! set, like every method's (`scenarios/tuned/world_dmp_force.toml`).

use cc_dmp::{PeriodicDmp, TwoLayerCcDmp};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use super::lead_in::LeadIn;
use super::pi_depth::PiDepth;
use super::WipingSetup;
use crate::align::PadAlignment;
use crate::approach::aligned_orientation;
use crate::{
    Command, Controller, ControllerError, Observation, PoseTarget, Telemetry, WristCompensation,
};

/// One execution's state.
#[derive(Debug, Clone)]
struct Execution {
    /// The surface frame as perceived at the start, fixed for the execution.
    frame: Isometry3<f64>,
    /// Reset, tare, filter and approach.
    lead_in: LeadIn,
    rotation: UnitQuaternion<f64>,
    motion: TwoLayerCcDmp<PeriodicDmp>,
    /// The PI loop: the depth below the initial surface (m; negative above it).
    pi: PiDepth,
    period: u32,
    last_phase: f64,
    /// The pad's orientation following the surface (wrist torque).
    align: PadAlignment,
}

/// The world-frame DMP with a PI force loop (`world_dmp_force`).
#[derive(Debug, Clone)]
pub struct WorldDmpForce {
    setup: WipingSetup,
    compensation: WristCompensation,
    exec: Option<Execution>,
    telemetry: Telemetry,
}

impl WorldDmpForce {
    /// The controller.
    pub fn new(setup: WipingSetup) -> WorldDmpForce {
        WorldDmpForce {
            compensation: WristCompensation::from_robot(&setup.robot),
            setup,
            exec: None,
            telemetry: Telemetry::default(),
        }
    }

    fn start_execution(&self, obs: &Observation) -> Execution {
        let w = &self.setup.config;
        let frame = obs.surface.pose;
        let rotation = aligned_orientation(&obs.tcp.rotation, &(frame.rotation * Vector3::z()));
        // The pattern on the surface; the PI loop's depth starts at the hover height.
        let motion = self.setup.motion(0.0);
        let last_phase = motion.pattern().phase();
        Execution {
            frame,
            lead_in: LeadIn::start(&self.setup, obs),
            rotation,
            motion,
            pi: PiDepth::at(-w.hover_m),
            period: 0,
            last_phase,
            align: PadAlignment::new(w.alignment()),
        }
    }
}

impl Controller for WorldDmpForce {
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
        // Along the pad's commanded axis: the initial normal turned by the alignment.
        let normal = ex.frame.rotation * ex.align.correction() * Vector3::z();
        let sensed = ex.lead_in.sense_along(&mut self.compensation, obs, &normal);
        let filtered = sensed.filtered;
        let tick_period = ex.period;
        let (target, desired, depth) = if sensed.approaching {
            let target = ex
                .lead_in
                .approach_target(sensed.tick, &ex.frame, &ex.rotation);
            (target, ex.lead_in.start_local(), -w.hover_m)
        } else {
            // PI force loop along the initial normal: the whole depth presses no faster
            // than the touch-down speed while touching down, the integral at its own
            // limit after it.
            let error = w.force_target_n - filtered;
            let depth = ex.pi.step(
                error,
                (w.world_kp_m_per_n, w.world_ki_m_per_ns),
                w.depth_rate_limits(tick_period, w.world_rate_limit_m_s),
                (f64::INFINITY, f64::INFINITY),
                dt,
            );
            let local = ex.motion.step(dt, &Vector3::zeros());
            let phase = ex.motion.pattern().phase();
            if phase < ex.last_phase - std::f64::consts::PI {
                ex.period += 1;
            }
            ex.last_phase = phase;
            let r = ex.frame.rotation;
            let position = ex.frame * Point3::from(local.position - Vector3::z() * depth);
            ex.align.track(
                &self.compensation,
                obs,
                &r,
                (filtered, w.force_target_n),
                dt,
            );
            let rotation = r * ex.align.correction() * r.inverse() * ex.rotation;
            let target = PoseTarget::moving(
                &position.coords,
                rotation,
                (&(r * local.velocity), &Vector3::zeros()),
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
            surface_frame: Some(ex.frame),
            ..Telemetry::default()
        };
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}
