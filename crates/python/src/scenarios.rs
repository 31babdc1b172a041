//! Scenarios from Python: the shipped ones, and one loaded with `--set`-style overrides,
//! its errors as Python exceptions that name the file, the field or the override.

use pyo3::prelude::*;

/// The shipped scenarios (`scenarios/*.toml`), sorted by name: `(name, path)`.
#[pyfunction]
pub fn shipped_scenarios() -> PyResult<Vec<(String, String)>> {
    let dir = scenario::project_root().join("scenarios");
    let mut v: Vec<(String, String)> = std::fs::read_dir(&dir)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| {
            Some((
                p.file_stem()?.to_str()?.to_string(),
                p.to_str()?.to_string(),
            ))
        })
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
            scenario::parse_set(s).map_err(|e| {
                pyo3::exceptions::PyValueError::new_err(format!("override `{s}`: {e}"))
            })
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
