//! What a Python controller reports about its tick (the Rust `controllers::Telemetry`),
//! and the harness's own report for a policy that gives none.

use controllers::{LowPass, Observation, Telemetry, WristCompensation};
use nalgebra::Vector3;
use pyo3::prelude::*;

use crate::obs::{floats, Pose};

/// What the controller's last tick did, for the records and the safety layer (the Rust
/// `controllers::Telemetry`; NaN where unused). A controller that keeps one as its
/// `telemetry` attribute has it read after every tick; the safety layer stops the run when
/// `normal_force_filtered` exceeds the scenario's limit, and the per-period figures count
/// `period`.
#[pyclass(name = "Telemetry", module = "ccdmp_bench")]
#[derive(Clone)]
pub struct PyTelemetry {
    /// The period of the pattern this tick is in: 0 for the approach and touch-down, then
    /// 1, 2, ...
    #[pyo3(get, set)]
    pub period: u32,
    /// Phase of the pattern (rad).
    #[pyo3(get, set)]
    pub phase: f64,
    /// Normal force from the compensated wrist reading, unfiltered (N).
    #[pyo3(get, set)]
    pub normal_force: f64,
    /// The same, filtered: what the safety layer checks (N).
    #[pyo3(get, set)]
    pub normal_force_filtered: f64,
    /// The normal correction, as the coupling term C of eq. 4 (pressing positive).
    #[pyo3(get, set)]
    pub coupling: f64,
    /// Its learned part.
    #[pyo3(get, set)]
    pub coupling_predicted: f64,
    /// Depth of the target below the believed surface (m).
    #[pyo3(get, set)]
    pub target_depth: f64,
    desired: [f64; 3],
    surface_frame: Option<Pose>,
}

#[pymethods]
impl PyTelemetry {
    /// Everything unset (NaN, period 0, no surface frame).
    #[new]
    fn new() -> PyTelemetry {
        PyTelemetry::from_rust(&Telemetry::default())
    }

    /// Desired position of the pattern in the controller's surface frame (m).
    #[getter]
    fn desired(&self) -> [f64; 3] {
        self.desired
    }
    #[setter]
    fn set_desired(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.desired = floats::<3>(v, "telemetry.desired")?;
        Ok(())
    }

    /// The surface frame the controller believes in this tick, if any.
    #[getter]
    fn surface_frame(&self) -> Option<Pose> {
        self.surface_frame
    }
    #[setter]
    fn set_surface_frame(&mut self, v: Option<Pose>) {
        self.surface_frame = v;
    }
}

impl PyTelemetry {
    pub(crate) fn from_rust(t: &Telemetry) -> PyTelemetry {
        PyTelemetry {
            period: t.period,
            phase: t.phase,
            normal_force: t.normal_force,
            normal_force_filtered: t.normal_force_filtered,
            coupling: t.coupling,
            coupling_predicted: t.coupling_predicted,
            target_depth: t.target_depth,
            desired: t.desired.into(),
            surface_frame: t.surface_frame.map(Pose),
        }
    }

    pub(crate) fn rust(&self) -> Telemetry {
        Telemetry {
            period: self.period,
            phase: self.phase,
            normal_force: self.normal_force,
            normal_force_filtered: self.normal_force_filtered,
            coupling: self.coupling,
            coupling_predicted: self.coupling_predicted,
            desired: Vector3::from(self.desired),
            target_depth: self.target_depth,
            surface_frame: self.surface_frame.map(|p| p.0),
        }
    }
}

/// The harness's report for a policy that gives none (a Gymnasium agent, a controller
/// without a `telemetry`): the normal force from the wrist reading compensated for the
/// tool (along the perceived normal) and filtered at the scenario's cut-off, as every
/// shipped method measures it, so the same safety limit applies; the period from the
/// scenario's clock (the approach, the touch-down period, then the counted periods).
pub(crate) struct ClockTelemetry {
    compensation: WristCompensation,
    cutoff_hz: f64,
    dt: f64,
    filter: LowPass,
    approach_ticks: usize,
    period_ticks: Option<f64>,
    tick: usize,
    telemetry: Telemetry,
}

impl ClockTelemetry {
    pub(crate) fn new(ready: &harness::Ready) -> ClockTelemetry {
        let sc = &ready.scenario.scenario;
        let dt = ready.robot.control_dt;
        let (approach_ticks, period_ticks) = match sc.wiping() {
            Some(w) => (
                controllers::wiping::run_ticks(w, sc.scene.approach_time_s, dt).0,
                Some(w.period_s / dt),
            ),
            None => ((sc.scene.approach_time_s / dt).round() as usize, None),
        };
        ClockTelemetry {
            compensation: WristCompensation::from_robot(&ready.robot),
            cutoff_hz: sc.wrist.lowpass_hz,
            dt,
            filter: LowPass::new(sc.wrist.lowpass_hz, dt),
            approach_ticks,
            period_ticks,
            tick: 0,
            telemetry: Telemetry::default(),
        }
    }

    /// A new execution: the filter and the clock start again.
    pub(crate) fn reset(&mut self) {
        self.filter = LowPass::new(self.cutoff_hz, self.dt);
        self.tick = 0;
    }

    /// The report of the tick observed as `obs`.
    pub(crate) fn tick(&mut self, obs: &Observation) -> &Telemetry {
        let force = self.compensation.normal_force(
            &obs.wrist_force,
            &obs.wrist_frame,
            &obs.surface.normal(),
        );
        let period = match self.period_ticks {
            Some(p) if self.tick >= self.approach_ticks => {
                ((self.tick - self.approach_ticks) as f64 / p) as u32
            }
            _ => 0,
        };
        self.tick += 1;
        self.telemetry = Telemetry {
            period,
            normal_force: force,
            normal_force_filtered: self.filter.update(force),
            surface_frame: Some(obs.surface.pose),
            ..Telemetry::default()
        };
        &self.telemetry
    }

    /// The last tick's report.
    pub(crate) fn last(&self) -> &Telemetry {
        &self.telemetry
    }
}
