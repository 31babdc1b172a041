//! Runs one scenario with its own method: made ready through the public door
//! ([`crate::ready::Ready`]), its controller built from its task
//! ([`Ready::scenario_controller`]), run by the episode driver ([`crate::episode`]) with
//! the metrics computed from the records as they come (`metrics::Accumulator`): a run
//! keeps no tick in memory unless its caller's [`RecordSink`] does.

use indicatif::ProgressBar;

use crate::episode::{self, Pipelining};
use crate::error::{Error, Result};
use crate::metrics::{self, Summary};
use crate::ready::Ready;
use crate::record::RecordSink;
use controllers::Controller;
use scenario::task::DemoPeriod;
use scenario::LoadedScenario;

/// A finished (or stopped) run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Control ticks recorded.
    pub ticks: usize,
    /// Ticks the controller ticked beside the physics ([`episode::Pipelining`]).
    pub pipelined_ticks: usize,
    /// The metrics.
    pub summary: Summary,
    /// Per-period figures (wiping; empty for press).
    pub periods: Vec<metrics::PeriodRow>,
    /// Per-execution touch-down figures (wiping; empty for press).
    pub executions: Vec<metrics::ExecutionRow>,
    /// What the controller learned (JSON: the LWPR coupling model of `ccdmp_lwpr`, ...).
    pub coupling_model: Option<String>,
    /// The periods found in the demonstration (wiping; empty for press).
    pub demonstration: Vec<DemoPeriod>,
}

/// Runs the scenario (press or wiping). `progress`, when given, advances once per
/// control tick.
/// Sequential ([`Pipelining::Sequential`]).
pub fn run(ls: &LoadedScenario, progress: Option<&ProgressBar>) -> Result<RunOutput> {
    run_probed(ls, Pipelining::Sequential, progress, &mut (), &mut ())
}

/// [`run`], handing every tick's record to `sink` as well (a `Vec<TickRecord>` keeps
/// them all; [`crate::run_loaded_and_write`] streams them to disk).
pub fn run_recording<S: RecordSink + Send>(
    ls: &LoadedScenario,
    progress: Option<&ProgressBar>,
    sink: &mut S,
) -> Result<RunOutput> {
    run_probed(ls, Pipelining::Sequential, progress, &mut (), sink)
}

/// [`run_recording`] in the mode `pipelining`, with the episode driver watched by `probe`
/// (see [`episode::Probe`]).
pub fn run_probed<P: episode::Probe, S: RecordSink + Send>(
    ls: &LoadedScenario,
    pipelining: Pipelining,
    progress: Option<&ProgressBar>,
    probe: &mut P,
    sink: &mut S,
) -> Result<RunOutput> {
    let mut ready = Ready::new(ls.clone())?;
    ready.pipelining = pipelining;
    let mut built = ready.scenario_controller()?;
    ready.task = built.plan;
    let run = ready.run_probed(&mut built.controller, progress, probe, sink)?;
    output(ls, run, &built.controller, built.demonstration)
}

/// A finished run's output, with what `controller` learned.
fn output<C: Controller + ?Sized>(
    ls: &LoadedScenario,
    run: crate::ready::Finished,
    controller: &C,
    demonstration: Vec<DemoPeriod>,
) -> Result<RunOutput> {
    let coupling_model = controller
        .learned_state()
        .map_err(|source| Error::Controller {
            scenario: ls.file.clone(),
            source,
        })?;
    Ok(RunOutput {
        ticks: run.ticks,
        pipelined_ticks: run.pipelined_ticks,
        summary: run.summary,
        periods: run.periods,
        executions: run.executions,
        coupling_model,
        demonstration,
    })
}

/// A controller of your own (called `method` in the summary) on the scenario of `ls`, as
/// [`run_probed`] runs the scenario's method: the same driver (sequential), world, records
/// and metrics; what it learned comes back as its `learned_state`.
pub fn run_controller<C: Controller + ?Sized + Send, P: episode::Probe, S: RecordSink + Send>(
    ls: &LoadedScenario,
    (method, controller): (&str, &mut C),
    progress: Option<&ProgressBar>,
    probe: &mut P,
    sink: &mut S,
) -> Result<RunOutput> {
    let mut ready = Ready::new(ls.clone())?;
    ready.method = method.to_string();
    let run = ready.run_probed(controller, progress, probe, sink)?;
    output(ls, run, controller, Vec::new())
}

/// Number of control ticks the scenario runs (for a progress bar).
pub fn total_ticks(ls: &LoadedScenario) -> u64 {
    let sc = &ls.scenario;
    sc.task.run_ticks(
        sc.scene.approach_time_s,
        sc.press_duration_s(),
        1.0 / sc.scene.control_hz,
    ) as u64
}
