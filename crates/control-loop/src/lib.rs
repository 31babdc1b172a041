//! The only crate that touches MuJoCo (through `mujoco-rs`).
//!
//! - [`scene`]: loads an MJCF scene, resolves every name the controller and the
//!   metrics need once at load time ([`scene::SceneError::MissingName`] before any
//!   run starts), and owns the MuJoCo model and data.
//! - [`sim`]: the robot as a controller sees it: [`sim::Simulation::observe`] fills an
//!   [`Observation`] (joint state, tool-centre-point pose and Jacobian, mass
//!   matrix, bias forces, wrist force/torque reading, *perceived* surface pose from the
//!   scene's frame sensors), [`sim::Simulation::apply_torques`] writes motor torques
//!   (clipped to the limits), and [`sim::Simulation::advance`] steps the physics for one
//!   control period (physics and control rates are separate). Ground truth
//!   ([`sim::ContactTruth`], from MuJoCo's own contact forces) is read separately,
//!   for the metrics only.
//!
//! The observation and command types, the impedance law and the wrist processing belong
//! to the robot side and live in the MuJoCo-free crate `controllers`.
//! - [`sensors`] (from the MuJoCo-free crate `world-model`, re-exported): what the robot's
//!   sensors and fieldbus do to the truth: wrist noise, bias, drift, resolution, rate and
//!   latency; the tracker's noise, rate and latency; encoder resolution; the command
//!   applied a tick late. Seeded; [`SensingConfig::ideal`] is the exact observation.
//!   [`ModelOverrides`] and [`Rates`] come from there too: the world as data, which the
//!   scenario schema states without MuJoCo.
//! - [`ffi`]: the one small module with `unsafe`.

#![warn(missing_docs)]

pub mod ffi;
pub mod scene;
pub mod sim;

pub use world_model::sensors;

pub use controllers::{JointVector, Observation, SurfaceEstimate, ARM_DOF};
pub use scene::{
    HolderIds, ModelMismatch, ModelOverrides, RigIds, Scene, SceneError, SceneNames, BOARD_GRIP,
    HOLDER_PREFIX,
};
pub use sensors::{CommandDelay, SensingConfig, Sensors};
pub use sim::{
    BoardDeviation, ContactTruth, HolderState, LoadError, Rates, RatesError, SimError, Simulation,
};

/// The version of the MuJoCo library loaded at run time (`mj_versionString`, "3.17.0").
pub fn mujoco_version() -> &'static str {
    mujoco_rs::mujoco_version()
}
