//! The episode harness: one scenario, loaded by the crate `scenario`, run on the simulated
//! robot (`control-loop`) by any `controllers::Controller`, recorded, measured and written.
//!
//! - [`episode`]: the episode driver, generic over the controller: observe, tick, apply,
//!   record with the ground truth, stop checks ([`episode::StopReason`]), advance; its
//!   pipelined loop and the [`episode::Probe`] that the speed study and [`frames`] watch
//!   through.
//! - [`ready`]: the public door: a scenario (file or name, with overrides) made ready
//!   ([`Ready`]: simulation, robot facts, plan) and any controller run through it with the
//!   standard records and metrics.
//! - [`runner`]: one scenario end to end with its own method, through [`Ready`].
//! - [`record`]: the per-tick record and its sinks; [`metrics`]: the summary, periods and
//!   executions, from MuJoCo's ground-truth contact force.
//! - [`plot`]: every run's `plot.svg`; [`figure`]: what every figure shares.
//! - [`output`]: atomic, locked results folders and their CSV files; [`results`]: a
//!   scenario's results folder end to end ([`run_and_write`]); [`provenance`]: the build a
//!   result was computed by; [`frames`]: the render frames.
//! - [`error`]: [`Error`], each with the file it is about.
//!
//! Owns: running one episode and writing what it measured. May import `scenario`,
//! `control-loop`, `controllers`, `cc-dmp`; never the studies above it (`studies`,
//! `bench`): Cargo refuses the arrow.

pub mod episode;
pub mod error;
pub mod figure;
pub mod frames;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod progress;
pub mod provenance;
pub mod ready;
pub mod record;
pub mod results;
pub mod runner;

pub use error::{Error, Result};
pub use ready::{Finished, Ready};
pub use results::{
    run_and_write, run_controller_and_write_to, run_loaded_and_write, run_loaded_and_write_to,
    run_record, Destination,
};
