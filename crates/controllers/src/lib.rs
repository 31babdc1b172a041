//! Everything that would run on a real robot, and nothing that would not.
//!
//! A controller sees an [`Observation`] (joint state, the model terms of the arm's dynamics,
//! the raw wrist wrench, the perceived surface pose with its time stamp) and answers with a
//! [`Command`] (joint torques). This crate depends on `cc-dmp` and nalgebra, never on
//! MuJoCo or `control-loop`, so a controller cannot read the simulator's ground truth by
//! construction (checked by the test `tests/no_mujoco.rs`).
//!
//! - [`Controller`]: the interface the benchmark's episode driver runs: reset for an
//!   execution, one tick, a hook between executions (learning), telemetry.
//! - [`impedance`]: the Cartesian impedance law every method drives the arm with.
//! - [`wrist`]: tool-weight compensation and the low-pass filter of the wrist force.
//! - [`align`]: the pad's orientation following the surface, from the wrist torque.
//! - [`press`]: the foundation's press task (PI force loop).
//! - [`wiping`]: the wiping methods: the paper's CC-DMP with LWPR, and the baselines.

#![warn(missing_docs)]

pub mod align;
pub mod approach;
pub mod controller;
pub mod error;
pub mod example;
pub mod field;
pub mod handover;
pub mod impedance;
pub mod observation;
pub mod press;
pub mod wiping;
pub mod wrist;

/// Number of arm joints.
pub const ARM_DOF: usize = 7;

/// Joint-space vector of the arm (rad, rad/s or N m depending on use).
pub type JointVector = nalgebra::SVector<f64, ARM_DOF>;
/// Tool-centre-point Jacobian: rows 0-2 linear, rows 3-5 angular, one column per arm joint.
pub type Jacobian = nalgebra::SMatrix<f64, 6, ARM_DOF>;
/// Joint-space mass matrix of the arm (kg m^2).
pub type MassMatrix = nalgebra::SMatrix<f64, ARM_DOF, ARM_DOF>;

pub use controller::{Controller, RobotInfo, Telemetry};
pub use error::{ControllerError, ModelError};
pub use impedance::{CartesianImpedance, ImpedanceGains, PoseTarget};
pub use observation::{Command, Observation, SurfaceEstimate};
pub use press::{PressConfig, PressController};
pub use wrist::{LowPass, Tare, WristCompensation};
