//! The lead-in every wiping controller runs before its own law, written once: each
//! execution is reset from its first observation, the wrist sensor is tared in free air
//! while the arm holds its start pose ([`Tare`]), the normal force is low-passed
//! ([`LowPass`]), and the arm approaches from its start pose to above the pattern's first
//! point ([`approach_pose`]). The impedance law that drives every target of the execution
//! is started with it.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use super::WipingSetup;
use crate::approach::{approach_fraction, approach_pose};
use crate::{
    CartesianImpedance, Command, LowPass, Observation, PoseTarget, Tare, WristCompensation,
};

/// What the wrist said in one control tick, and which tick it was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WristForce {
    /// The execution's control tick (0-based) this reading belongs to.
    pub tick: usize,
    /// Whether that tick is part of the approach.
    pub approaching: bool,
    /// Normal force from the tared, gravity-compensated wrist sensor, unfiltered (N).
    pub force: f64,
    /// The same, low-passed (N).
    pub filtered: f64,
}

/// One execution's lead-in: reset, tare, filter, approach, and the impedance law.
#[derive(Debug, Clone)]
pub(crate) struct LeadIn {
    /// Control ticks of the approach.
    approach_ticks: usize,
    /// The wrist sensor's tare, over the first ticks of the approach.
    tare: Tare,
    /// The low-pass on the normal force (the setup's `lowpass_hz`).
    filter: LowPass,
    /// The tool-centre point's pose at the execution's start (world).
    start_pose: Isometry3<f64>,
    /// Where the approach ends, in the surface frame: above the pattern's first point (m).
    start_local: Vector3<f64>,
    /// The impedance law, its null space pulled toward the posture at the start.
    impedance: CartesianImpedance,
    /// Control ticks of this execution so far.
    tick: usize,
}

impl LeadIn {
    /// The reset: the lead-in of a new execution of `setup`, from its first observation.
    pub(crate) fn start(setup: &WipingSetup, obs: &Observation) -> LeadIn {
        LeadIn {
            approach_ticks: setup.approach_ticks(),
            tare: Tare::default(),
            filter: LowPass::new(setup.lowpass_hz, setup.robot.control_dt),
            start_pose: obs.tcp,
            start_local: setup.approach_end(),
            impedance: CartesianImpedance::new(setup.impedance, obs.q),
            tick: 0,
        }
    }

    /// Whether the coming tick is part of the approach.
    pub(crate) fn in_approach(&self) -> bool {
        self.tick < self.approach_ticks
    }

    /// The tare: feeds this tick's wrist readings to it (which sets `compensation`'s bias
    /// once its window is over), then the external force on the tool from the compensated
    /// reading (world, N).
    pub(crate) fn external_force(
        &mut self,
        compensation: &mut WristCompensation,
        obs: &Observation,
    ) -> Vector3<f64> {
        self.tare
            .track(compensation, (self.tick, self.approach_ticks), obs);
        compensation.external_force(&obs.wrist_force, &obs.wrist_frame)
    }

    /// The filter: low-passes this tick's normal force `force` (N) and ends the tick's
    /// sensing (the tick is counted).
    pub(crate) fn filter(&mut self, force: f64) -> WristForce {
        let filtered = self.filter.update(force);
        let tick = self.tick;
        self.tick += 1;
        WristForce {
            tick,
            approaching: tick < self.approach_ticks,
            force,
            filtered,
        }
    }

    /// [`LeadIn::external_force`] along `normal` (the pressing axis, world), then
    /// [`LeadIn::filter`].
    pub(crate) fn sense_along(
        &mut self,
        compensation: &mut WristCompensation,
        obs: &Observation,
        normal: &Vector3<f64>,
    ) -> WristForce {
        let force = self.external_force(compensation, obs).dot(normal);
        self.filter(force)
    }

    /// The approach's target at tick `tick`, at rest: the minimum-jerk way from the start
    /// pose to above the pattern's first point in the surface frame `frame`, turning to
    /// `rotation`. The arm holds its start pose while the wrist is tared.
    pub(crate) fn approach_target(
        &self,
        tick: usize,
        frame: &Isometry3<f64>,
        rotation: &UnitQuaternion<f64>,
    ) -> PoseTarget {
        let above = frame * Point3::from(self.start_local);
        PoseTarget::at_rest(approach_pose(
            &self.start_pose,
            &above,
            rotation,
            approach_fraction(tick, self.approach_ticks),
        ))
    }

    /// Where the approach ends, in the surface frame (m).
    pub(crate) fn start_local(&self) -> Vector3<f64> {
        self.start_local
    }

    /// The joint torques that drive the arm toward `target` (the impedance law).
    pub(crate) fn torques_into(
        &self,
        obs: &Observation,
        target: &PoseTarget,
        command: &mut Command,
    ) {
        self.impedance
            .torques_into(obs, target, &mut command.torques);
    }
}
