//! The scenario's method's commands, recorded and replayed, so that `cargo xtask bench`
//! measures the harness's own parts alone (`perf::measure`): the method runs once with every
//! tick's command and telemetry kept, then the driver runs again with a controller that only
//! hands those back, tick by tick. Everything else is the harness's:
//! the sensor models and the rig, the fieldbus, the safety checks, the ground truth, the
//! records streamed to `timeseries.csv` and the metrics. The world, its seeds and the
//! commands are the same, so the run follows the same trajectory and writes the same time
//! series byte for byte (checked); its speed against bare `mj_step` is what the harness
//! costs without a method's computation in the tick.

use controllers::{Command, Controller, ControllerError, JointVector, Observation, Telemetry};
use harness::episode::Pipelining;
use harness::error::Result;
use harness::record::RecordSink;
use harness::{Finished, Ready};
use scenario::LoadedScenario;

/// A method's commands and telemetry, tick by tick, one list per execution.
type Ticks = Vec<Vec<(JointVector, Telemetry)>>;

/// The scenario's method, every tick's command and telemetry kept.
struct Recording<'a> {
    inner: &'a mut (dyn Controller + Send),
    ticks: Ticks,
}

impl Controller for Recording<'_> {
    fn reset(
        &mut self,
        execution: usize,
        obs: &Observation,
    ) -> std::result::Result<(), ControllerError> {
        self.ticks.resize_with(execution + 1, Vec::new);
        self.inner.reset(execution, obs)
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        self.inner.tick(obs, command);
        if let Some(execution) = self.ticks.last_mut() {
            execution.push((command.torques, *self.inner.telemetry()));
        }
    }

    fn end_execution(&mut self) -> std::result::Result<(), ControllerError> {
        self.inner.end_execution()
    }

    fn telemetry(&self) -> &Telemetry {
        self.inner.telemetry()
    }
}

/// Hands back a [`Recording`]'s commands and telemetry, tick by tick: no computation of its
/// own.
struct Replayed<'a> {
    ticks: &'a Ticks,
    execution: usize,
    next: usize,
    telemetry: Telemetry,
}

impl Controller for Replayed<'_> {
    fn reset(
        &mut self,
        execution: usize,
        _: &Observation,
    ) -> std::result::Result<(), ControllerError> {
        if execution >= self.ticks.len() {
            return Err(ControllerError::Config(format!(
                "the recording has {} executions, not {}",
                self.ticks.len(),
                execution + 1
            )));
        }
        (self.execution, self.next) = (execution, 0);
        Ok(())
    }

    fn tick(&mut self, _: &Observation, command: &mut Command) {
        // A run longer than the recording holds the last command (it cannot be: the same
        // world and commands stop at the same tick).
        let ticks = &self.ticks[self.execution];
        if let Some((torques, telemetry)) = ticks.get(self.next).or(ticks.last()) {
            command.torques = *torques;
            self.telemetry = *telemetry;
        }
        self.next += 1;
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}

/// The scenario's method's commands and telemetry, recorded once, to replay.
pub struct Replay {
    ticks: Ticks,
    plan: scenario::task::TaskPlan,
}

impl Replay {
    /// Runs the scenario's method once (untimed), keeping its commands.
    pub fn record(ls: &LoadedScenario) -> Result<Replay> {
        let mut ready = Ready::new(ls.clone())?;
        let mut built = ready.scenario_controller()?;
        ready.task = built.plan;
        let mut recording = Recording {
            inner: built.controller.as_mut(),
            ticks: Vec::new(),
        };
        ready.run(&mut recording, &mut ())?;
        Ok(Replay {
            ticks: recording.ticks,
            plan: built.plan,
        })
    }

    /// Executions recorded.
    pub fn executions(&self) -> usize {
        self.ticks.len()
    }

    /// The driver with the commands replayed, sequentially, every tick's record to `sink`.
    pub fn run<S: RecordSink + Send>(&self, ls: &LoadedScenario, sink: &mut S) -> Result<Finished> {
        let mut replayed = Replayed {
            ticks: &self.ticks,
            execution: 0,
            next: 0,
            telemetry: Telemetry::default(),
        };
        let mut ready = Ready::new(ls.clone())?;
        ready.task = self.plan;
        ready.pipelining = Pipelining::Sequential;
        ready.run(&mut replayed, sink)
    }
}
