//! The harness's own parts alone, measured (`cargo xtask bench`): the scenario's method runs
//! once with every tick's command and telemetry kept, then the driver runs again with a
//! controller that only hands those back, tick by tick. Everything else is the harness's:
//! the sensor models and the rig, the fieldbus, the safety checks, the ground truth, the
//! records streamed to `timeseries.csv` and the metrics. The world, its seeds and the
//! commands are the same, so the run follows the same trajectory and writes the same time
//! series byte for byte (checked); its speed against bare `mj_step` is what the harness
//! costs without a method's computation in the tick.

use controllers::{Command, Controller, ControllerError, JointVector, Observation, Telemetry};
use harness::episode::Pipelining;
use harness::error::Result;
use harness::Ready;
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

/// The harness with the method's commands replayed, sequentially.
#[derive(Debug, Clone, Copy)]
pub struct OwnParts {
    /// Wall time of the driver's loop (s).
    pub wall_s: f64,
    /// Whether its `timeseries.csv` is byte for byte the method's sequential run's.
    pub same_records: bool,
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

    /// The driver with the commands replayed, sequentially, into `dir/own.csv` (timed),
    /// compared with `dir/sequential.csv`.
    pub fn run(&self, ls: &LoadedScenario, dir: &std::path::Path) -> Result<OwnParts> {
        let mut replayed = Replayed {
            ticks: &self.ticks,
            execution: 0,
            next: 0,
            telemetry: Telemetry::default(),
        };
        let mut ready = Ready::new(ls.clone())?;
        ready.task = self.plan;
        ready.pipelining = Pipelining::Sequential;
        let file = dir.join("own.csv");
        let mut csv = harness::output::TickCsv::create(&file)?;
        let mut plotted = harness::plot::PlotTicks::default();
        let run = ready.run(&mut replayed, &mut (&mut csv, &mut plotted));
        let written = csv.finish();
        let run = run?;
        written?;
        let read =
            |f: &std::path::Path| std::fs::read(f).map_err(|e| harness::error::Error::output(f, e));
        Ok(OwnParts {
            wall_s: run.summary.wall_time_s,
            same_records: read(&dir.join("sequential.csv"))? == read(&file)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The replay is the method's run without the method's computation: on a randomised
    /// world under the realistic sensing, two executions (learning between them), the
    /// driver fed the recorded commands writes the method's time series byte for byte.
    #[test]
    fn the_replayed_commands_write_the_methods_time_series() {
        let method = controllers::wiping::Method::CcdmpLwpr;
        let (file, mut overrides) =
            crate::report::cell_inputs(method, "wipe_rotating", 1, None).unwrap();
        overrides.push(("wiping.executions".into(), toml::Value::Integer(2)));
        overrides.push(("wiping.periods".into(), toml::Value::Integer(3)));
        let ls = scenario::load_with_overrides(&file, &overrides).unwrap();
        let dir = std::env::temp_dir().join(format!("perf-own-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut csv = harness::output::TickCsv::create(&dir.join("sequential.csv")).unwrap();
        let run = harness::runner::run_probed(&ls, Pipelining::Sequential, None, &mut (), &mut csv)
            .unwrap();
        csv.finish().unwrap();
        assert!(run.summary.stopped.is_none(), "{:?}", run.summary.stopped);
        let replay = Replay::record(&ls).unwrap();
        assert_eq!(replay.ticks.len(), 2, "two executions recorded");
        let own = replay.run(&ls, &dir).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(own.same_records, "the replay wrote another time series");
    }
}
