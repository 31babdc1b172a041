//! A Python controller through the episode driver itself: the same world, sensing,
//! safety layer, records, metrics and results folder as a built-in method.

use std::path::PathBuf;

use controllers::{Command, Controller, ControllerError, JointVector, Observation, Telemetry};
use harness::output::{folder::Replace, Writers};
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::obs::{floats, PyObservation, PyRobotInfo, TaskInfo};
use crate::telemetry::{ClockTelemetry, PyTelemetry};

/// A Python object with the Rust trait's shape (`reset(execution, obs)`,
/// `tick(obs) -> torques`, optionally `end_execution()`, `learned_state() -> str`, and a
/// `telemetry` attribute holding a `Telemetry`) as a [`Controller`]. The driver runs it
/// sequentially on the thread that holds the interpreter. An exception stops the
/// controller: the arm is held by gravity compensation to the execution's end, and the
/// exception is raised from `evaluate`.
struct PyController {
    obj: Py<PyAny>,
    telemetry_obj: Option<Py<PyTelemetry>>,
    clock: ClockTelemetry,
    telemetry: Telemetry,
    failed: Option<PyErr>,
}

impl PyController {
    fn fail(&mut self, e: PyErr, hook: &str) -> ControllerError {
        let message = format!("the Python controller's {hook} raised: {e}");
        self.failed.get_or_insert(e);
        ControllerError::Config(message)
    }
}

impl Controller for PyController {
    fn reset(&mut self, execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        self.clock.reset();
        let r = Python::attach(|py| -> PyResult<()> {
            let o = Bound::new(py, PyObservation(obs.clone()))?;
            self.obj.bind(py).call_method1("reset", (execution, o))?;
            Ok(())
        });
        r.map_err(|e| self.fail(e, "reset"))
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        if self.failed.is_some() {
            command.torques = obs.bias;
            return;
        }
        let r = Python::attach(|py| -> PyResult<JointVector> {
            let o = Bound::new(py, PyObservation(obs.clone()))?;
            let tau = self.obj.bind(py).call_method1("tick", (o,))?;
            let tau = JointVector::from(floats::<7>(&tau, "tick() -> torques")?);
            match &self.telemetry_obj {
                Some(t) => self.telemetry = t.borrow(py).rust(),
                None => self.telemetry = *self.clock.tick(obs),
            }
            Ok(tau)
        });
        match r {
            Ok(tau) => command.torques = tau,
            Err(e) => {
                self.failed = Some(e);
                command.torques = obs.bias;
            }
        }
    }

    fn end_execution(&mut self) -> Result<(), ControllerError> {
        if let Some(e) = &self.failed {
            return Err(ControllerError::Config(format!(
                "the Python controller's tick raised: {e}"
            )));
        }
        let r = Python::attach(|py| -> PyResult<()> {
            let obj = self.obj.bind(py);
            if obj.hasattr("end_execution")? {
                obj.call_method0("end_execution")?;
            }
            Ok(())
        });
        r.map_err(|e| self.fail(e, "end_execution"))
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }

    fn learned_state(&self) -> Result<Option<String>, ControllerError> {
        Python::attach(|py| -> PyResult<Option<String>> {
            let obj = self.obj.bind(py);
            if !obj.hasattr("learned_state")? {
                return Ok(None);
            }
            let s = obj.call_method0("learned_state")?;
            if s.is_none() {
                return Ok(None);
            }
            Ok(Some(s.cast::<PyString>()?.to_str()?.to_string()))
        })
        .map_err(|e| {
            ControllerError::Config(format!("the Python controller's learned_state raised: {e}"))
        })
    }
}

/// Where a run's folder goes: `out`, replaced only when this project wrote it; its time
/// series only when asked (a report's cells keep none).
fn destination(out: Option<&std::path::Path>, timeseries: bool) -> harness::Destination<'_> {
    harness::Destination {
        path: out,
        replace: Replace::IfMarked,
        writers: Writers::Anyone,
        timeseries,
        figures: true,
        pipelining: harness::episode::Pipelining::Sequential,
        record_run: true,
    }
}

/// Runs the controller `factory(robot, task)` makes on `scenario` with `overrides`, called
/// `method` in the summary, and writes the run's folder `out`. Returns the folder and the
/// summary (JSON).
#[pyfunction]
#[pyo3(signature = (factory, scenario, overrides, method, out, timeseries = false))]
pub fn run_controller(
    factory: &Bound<'_, PyAny>,
    scenario: &str,
    overrides: Vec<String>,
    method: &str,
    out: PathBuf,
    timeseries: bool,
) -> PyResult<(String, String)> {
    let (ls, _) = crate::scenarios::load(scenario, &overrides)?;
    let ready = harness::Ready::new(ls.clone()).map_err(crate::scenarios::harness_error)?;
    let robot = PyRobotInfo::new(&ready.robot, ready.sim.ids().torque_limits);
    let task = TaskInfo::new(&ready);
    let clock = ClockTelemetry::new(&ready);
    drop(ready);
    let obj = factory.call1((robot, task))?;
    for hook in ["reset", "tick"] {
        if !obj.hasattr(hook)? {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "the controller made by {} has no `{hook}` method",
                factory.repr()?
            )));
        }
    }
    let telemetry_obj = match obj.getattr_opt("telemetry")? {
        Some(t) => Some(
            t.cast::<PyTelemetry>()
                .map_err(PyErr::from)?
                .clone()
                .unbind(),
        ),
        None => None,
    };
    let mut controller = PyController {
        obj: obj.unbind(),
        telemetry_obj,
        clock,
        telemetry: Telemetry::default(),
        failed: None,
    };
    let result = harness::run_controller_and_write_to(
        &ls,
        &destination(Some(&out), timeseries),
        (method, &mut controller),
        None,
    );
    if let Some(e) = controller.failed.take() {
        return Err(e);
    }
    let (dir, summary) = result.map_err(crate::scenarios::harness_error)?;
    Ok((
        dir.display().to_string(),
        serde_json::to_string(&summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
    ))
}

/// Runs a method of the workspace on `scenario` with `overrides` and writes the run's
/// folder `out`: `"scenario"` (the scenario's own method, with its tuned configuration
/// where the scenario names one) or `"circles"` (the Rust twin of the Python example
/// `circles.py`, `controllers::example::Circles`). Returns the folder and the summary
/// (JSON).
#[pyfunction]
#[pyo3(signature = (method, scenario, overrides, out, timeseries = false))]
pub fn run_method(
    method: &str,
    scenario: &str,
    overrides: Vec<String>,
    out: PathBuf,
    timeseries: bool,
) -> PyResult<(String, String)> {
    let (ls, _) = crate::scenarios::load(scenario, &overrides)?;
    let dest = destination(Some(&out), timeseries);
    let (dir, summary) = match method {
        "scenario" => harness::run_loaded_and_write_to(&ls, &dest, None),
        "circles" => {
            let ready = harness::Ready::new(ls.clone()).map_err(crate::scenarios::harness_error)?;
            let mut c = controllers::example::Circles::new(ready.robot, ready.task.force_target_n);
            drop(ready);
            harness::run_controller_and_write_to(&ls, &dest, ("circles", &mut c), None)
        }
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "method `{other}`: \"scenario\" or \"circles\""
            )))
        }
    }
    .map_err(crate::scenarios::harness_error)?;
    Ok((
        dir.display().to_string(),
        serde_json::to_string(&summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
    ))
}
