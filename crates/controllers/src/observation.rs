//! What a robot controller knows at one control tick, and what it commands.
//!
//! These are the robot-side quantities a real torque-controlled arm provides (a Franka's
//! `libfranka` state, for example): joint state, the model terms of its dynamics, the wrist
//! wrench, and the surface pose as a perception system reports it. Ground truth (contact
//! forces, the true surface) has no field here, so a controller cannot read it.

use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};

use crate::{Jacobian, JointVector, MassMatrix};

/// The surface pose and velocity as perception reports them (the controller's view of the
/// leader: `R_G^L` of eq. 3 comes from `pose`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceEstimate {
    /// Surface frame in the world: origin on the surface, z = outward normal.
    pub pose: Isometry3<f64>,
    /// Linear velocity of the frame origin, world (m/s).
    pub linvel: Vector3<f64>,
    /// Angular velocity, world (rad/s).
    pub angvel: Vector3<f64>,
    /// When this estimate was taken (s, robot clock). Equal to the observation's time for
    /// a live tracker; older when perception is frozen (an unperceived surface keeps the
    /// pose seen while the motion was trained).
    pub stamp: f64,
}

impl SurfaceEstimate {
    /// A surface at rest at `pose`, perceived at `stamp` (s).
    pub fn at_rest(pose: Isometry3<f64>, stamp: f64) -> SurfaceEstimate {
        SurfaceEstimate {
            pose,
            linvel: Vector3::zeros(),
            angvel: Vector3::zeros(),
            stamp,
        }
    }

    /// The outward normal in the world.
    pub fn normal(&self) -> Vector3<f64> {
        self.pose.rotation * Vector3::z()
    }
}

/// What the controller knows at one control tick.
#[derive(Debug, Clone)]
pub struct Observation {
    /// Robot clock (s).
    pub time: f64,
    /// Joint positions (rad).
    pub q: JointVector,
    /// Joint velocities (rad/s).
    pub dq: JointVector,
    /// Tool-centre-point pose in the world (forward kinematics).
    pub tcp: Isometry3<f64>,
    /// Tool-centre-point twist in the world: linear (m/s) then angular (rad/s).
    pub tcp_twist: Vector6<f64>,
    /// Tool-centre-point Jacobian (world frame).
    pub jacobian: Jacobian,
    /// Joint-space mass matrix (kg m^2).
    pub mass: MassMatrix,
    /// Gravity, Coriolis and centrifugal joint torques (N m).
    pub bias: JointVector,
    /// Wrist force reading in the sensor frame (N), raw (includes the tool's weight).
    pub wrist_force: Vector3<f64>,
    /// Wrist torque reading in the sensor frame (N m), raw.
    pub wrist_torque: Vector3<f64>,
    /// Orientation of the wrist sensor frame in the world (from the arm's kinematics).
    pub wrist_frame: UnitQuaternion<f64>,
    /// The perceived surface.
    pub surface: SurfaceEstimate,
}

impl Default for Observation {
    fn default() -> Self {
        Observation {
            time: 0.0,
            q: JointVector::zeros(),
            dq: JointVector::zeros(),
            tcp: Isometry3::identity(),
            tcp_twist: Vector6::zeros(),
            jacobian: Jacobian::zeros(),
            mass: MassMatrix::identity(),
            bias: JointVector::zeros(),
            wrist_force: Vector3::zeros(),
            wrist_torque: Vector3::zeros(),
            wrist_frame: UnitQuaternion::identity(),
            surface: SurfaceEstimate::at_rest(Isometry3::identity(), 0.0),
        }
    }
}

/// What the controller sends to the robot each tick: joint torques (N m), held until the
/// next tick. The robot clips them to its limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Motor torques (N m), gravity and Coriolis compensation included.
    pub torques: JointVector,
}
