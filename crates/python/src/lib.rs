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

use pyo3::prelude::*;

mod blocks;
mod env;
mod evaluate;
mod obs;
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
    m.add_class::<blocks::PyCartesianImpedance>()?;
    m.add_function(wrap_pyfunction!(blocks::approach_pose, m)?)?;
    m.add_function(wrap_pyfunction!(blocks::aligned_orientation, m)?)?;
    m.add_class::<env::Env>()?;
    m.add_class::<env::VecEnv>()?;
    m.add_function(wrap_pyfunction!(evaluate::run_controller, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::run_method, m)?)?;
    m.add_function(wrap_pyfunction!(shipped_scenarios, m)?)?;
    Ok(())
}

/// The shipped scenarios (`scenarios/*.toml`), sorted by name: `(name, path)`.
#[pyfunction]
fn shipped_scenarios() -> PyResult<Vec<(String, String)>> {
    let dir = scenario::project_root().join("scenarios");
    let mut v: Vec<(String, String)> = std::fs::read_dir(&dir)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| Some((p.file_stem()?.to_str()?.to_string(), p.to_str()?.to_string())))
        .collect();
    v.sort();
    Ok(v)
}

/// A scenario (a shipped name or a file) with `--set`-style overrides (`path=value`,
/// TOML values), loaded; errors name the file, the field or the override.
pub(crate) fn load(
    scenario: &str,
    overrides: &[String],
) -> PyResult<(scenario::LoadedScenario, Vec<scenario::Override>)> {
    let parsed = overrides
        .iter()
        .map(|s| {
            scenario::parse_set(s)
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("override `{s}`: {e}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let ls = scenario::load_with_overrides(&scenario::resolve(scenario), &parsed)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok((ls, parsed))
}

/// A harness error as a Python exception.
pub(crate) fn harness_error(e: harness::Error) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(e.to_string())
}
