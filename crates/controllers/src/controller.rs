//! The interface between a controller and whatever robot runs it (the simulated arm of
//! `control-loop`, or hardware): reset for an execution, one tick from an observation to a
//! command, a hook between executions (where learning happens), and the telemetry the
//! benchmark records.

use nalgebra::{Isometry3, Vector3};

use crate::{Command, ControllerError, Observation};

/// What the robot tells a controller once, before the first execution: the fixed facts a
/// real robot's configuration holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotInfo {
    /// Control period (s): `tick` is called this often. Typical 0.001-0.002.
    pub control_dt: f64,
    /// Mass below the wrist sensor (kg): the tool and the pad. Typically 0.2-1 kg.
    pub tool_mass: f64,
    /// Gravity in the world (m/s^2), usually (0, 0, -9.81).
    pub gravity: Vector3<f64>,
    /// Centre of mass of everything below the wrist sensor, in the sensor frame (m).
    pub tool_com: Vector3<f64>,
    /// The tool-centre point (the pad's face centre) in the wrist sensor's frame (m).
    pub tcp_offset: Vector3<f64>,
}

/// What a controller exposes about its last tick, for the records and the safety layer.
/// Fields a controller has no use for stay NaN (or `None`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// The period of the periodic pattern this tick started in: 0 during the approach and
    /// the touch-down period, then 1, 2, ... (always 0 for a task without periods).
    pub period: u32,
    /// Phase of the periodic pattern (rad, 0..2 pi; NaN without one).
    pub phase: f64,
    /// Normal force from the gravity-compensated wrist sensor, unfiltered (N).
    pub normal_force: f64,
    /// The same, filtered: what the force loop uses, and what the safety layer checks (N).
    pub normal_force_filtered: f64,
    /// Coupling term C of eq. 4 along the normal, pressing positive (K·m), or the
    /// method's own normal correction expressed the same way.
    pub coupling: f64,
    /// The learned part of `coupling` (K·m).
    pub coupling_predicted: f64,
    /// Desired position of the pattern in the controller's surface frame (m).
    pub desired: Vector3<f64>,
    /// Depth of the impedance target below the believed surface set by a force loop (m).
    pub target_depth: f64,
    /// The surface frame the controller believes in this tick (its leader), if any.
    pub surface_frame: Option<Isometry3<f64>>,
}

impl Default for Telemetry {
    fn default() -> Self {
        Telemetry {
            period: 0,
            phase: f64::NAN,
            normal_force: f64::NAN,
            normal_force_filtered: f64::NAN,
            coupling: f64::NAN,
            coupling_predicted: f64::NAN,
            desired: Vector3::repeat(f64::NAN),
            target_depth: f64::NAN,
            surface_frame: None,
        }
    }
}

/// A controller for the benchmark's tasks. The driver calls, for each execution,
/// [`reset`](Controller::reset) with the first observation, then [`tick`](Controller::tick)
/// once per control period, then [`end_execution`](Controller::end_execution). `tick` runs
/// in the control loop and must not allocate.
pub trait Controller {
    /// Prepares execution `execution` (0-based) from the robot's state at its start.
    fn reset(&mut self, execution: usize, obs: &Observation) -> Result<(), ControllerError>;

    /// One control tick: writes the joint torques for `obs` into `command`.
    fn tick(&mut self, obs: &Observation, command: &mut Command);

    /// Called after every execution that ran to its end: where learning across executions
    /// happens. The default does nothing.
    fn end_execution(&mut self) -> Result<(), ControllerError> {
        Ok(())
    }

    /// What the last tick did.
    fn telemetry(&self) -> &Telemetry;

    /// What the controller learned, serialised (JSON), to save with the results and start
    /// a later run from; `None` when it learns nothing.
    fn learned_state(&self) -> Result<Option<String>, ControllerError> {
        Ok(None)
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn reset(&mut self, execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        (**self).reset(execution, obs)
    }
    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        (**self).tick(obs, command);
    }
    fn end_execution(&mut self) -> Result<(), ControllerError> {
        (**self).end_execution()
    }
    fn telemetry(&self) -> &Telemetry {
        (**self).telemetry()
    }
    fn learned_state(&self) -> Result<Option<String>, ControllerError> {
        (**self).learned_state()
    }
}
