//! The Python door of the benchmark: the native module `ccdmp_bench._native`, built by
//! maturin from this crate (see `crates/python/pyproject.toml` and the package's
//! `python/ccdmp_bench/`).
//!
//! It holds no physics and no metric of its own: a Gymnasium environment steps the
//! episode driver's own loop ([`harness::episode::Stepper`]), `evaluate` runs a Python
//! controller through the driver itself ([`harness::run_controller_and_write_to`]), and
//! the building blocks a Python controller may use (the wrist compensation, the low-pass
//! filter, the Cartesian impedance, the approach) are the Rust ones, so a Python
//! controller written with them computes what its Rust twin computes, to the bit.

// Python's arguments arrive extracted as owned values (a `Vec<String>` from a list, a
// `PathBuf` from a str): taking them by value is PyO3's shape, not a needless copy.
#![allow(clippy::needless_pass_by_value)]

use pyo3::prelude::*;

mod blocks;
mod env;
mod evaluate;
mod obs;
mod scenarios;
mod telemetry;

/// The native module (`ccdmp_bench._native`).
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MUJOCO_VERSION", control_loop::mujoco_version())?;
    m.add_class::<obs::Pose>()?;
    m.add_class::<obs::PyObservation>()?;
    m.add_class::<obs::PyRobotInfo>()?;
    m.add_class::<obs::TaskInfo>()?;
    m.add_class::<telemetry::PyTelemetry>()?;
    m.add_class::<blocks::PyWristCompensation>()?;
    m.add_class::<blocks::PyLowPass>()?;
    m.add_class::<blocks::PyTare>()?;
    m.add_class::<blocks::PyCartesianImpedance>()?;
    m.add_function(wrap_pyfunction!(blocks::approach_pose, m)?)?;
    m.add_function(wrap_pyfunction!(blocks::aligned_orientation, m)?)?;
    m.add_class::<env::Env>()?;
    m.add_class::<env::VecEnv>()?;
    m.add_function(wrap_pyfunction!(evaluate::run_controller, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::run_method, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::shipped_scenarios, m)?)?;
    Ok(())
}
