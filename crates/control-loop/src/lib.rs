//! The only crate that touches MuJoCo (through `mujoco-rs`).
//!
//! - [`scene`]: loads an MJCF scene, resolves every name the controller and the
//!   metrics need once at load time ([`scene::SceneError::MissingName`] before any
//!   run starts), and owns the MuJoCo model and data.
//! - [`sim`]: the robot as a controller sees it: [`sim::Simulation::observe`] fills an
//!   [`sim::Observation`] (joint state, tool-centre-point pose and Jacobian, mass
//!   matrix, bias forces, wrist force/torque reading, *perceived* surface pose from the
//!   scene's frame sensors), [`sim::Simulation::apply_torques`] writes motor torques
//!   (clipped to the limits), and [`sim::Simulation::advance`] steps the physics for one
//!   control period (physics and control rates are separate). Ground truth
//!   ([`sim::ContactTruth`], from MuJoCo's own contact forces) is read separately,
//!   for the metrics only.
//! - [`wrist`]: wrist force processing: tool-weight compensation, low-pass filter,
//!   normal force in the surface frame.
//! - [`impedance`]: Cartesian impedance controller with gravity/Coriolis compensation
//!   and null-space posture control.
//! - [`ffi`]: the one small module with `unsafe`.

#![warn(missing_docs)]

pub mod ffi;
pub mod impedance;
pub mod scene;
pub mod sim;
pub mod wrist;

/// Number of arm joints.
pub const ARM_DOF: usize = 7;

/// Joint-space vector of the arm (rad, rad/s or N m depending on use).
pub type JointVector = nalgebra::SVector<f64, ARM_DOF>;
/// Tool-centre-point Jacobian: rows 0-2 linear, rows 3-5 angular, one column per arm joint.
pub type Jacobian = nalgebra::SMatrix<f64, 6, ARM_DOF>;
/// Joint-space mass matrix of the arm (kg m^2).
pub type MassMatrix = nalgebra::SMatrix<f64, ARM_DOF, ARM_DOF>;

pub use impedance::{CartesianImpedance, ImpedanceGains, PoseTarget};
pub use scene::{Scene, SceneError, SceneNames};
pub use sim::{ContactTruth, Observation, Rates, SimError, Simulation, SurfaceEstimate};
pub use wrist::{LowPass, WristCompensation};
