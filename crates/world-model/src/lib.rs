//! The simulated world as data, without MuJoCo: what `control-loop` is told, and what the
//! scenario schema (crate `scenario`) states and checks without loading a scene.
//!
//! - [`sensors`]: what the robot's sensors and fieldbus do to the truth before the
//!   controller sees it (wrist force/torque, the surface tracker, the joint encoders, the
//!   command's delay), seeded; [`SensingConfig`] is the `[sensing]` table.
//! - [`model`]: how the simulated physics differs from the MJCF as written
//!   ([`ModelOverrides`], [`ModelMismatch`]) and the rates it runs at ([`Rates`]).
//!
//! May import: `controllers` (the observation types), nalgebra, rand, serde. Never MuJoCo,
//! `control-loop` or anything above it (`controllers/tests/no_mujoco.rs` reads the graph).

pub mod model;
pub mod sensors;

pub use model::{ModelMismatch, ModelOverrides, Rates, RatesError};
pub use sensors::{CommandDelay, SensingConfig, Sensors};
