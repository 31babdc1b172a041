//! Runs one scenario: loads the simulated arm, builds the scenario's controller
//! ([`crate::methods`]), hands both to the episode driver ([`crate::episode`]) and computes
//! the metrics from the records as they come ([`metrics::Accumulator`]): a run keeps no
//! tick in memory unless its caller's [`RecordSink`] does.

use control_loop::{Rates, Simulation};
use controllers::RobotInfo;
use indicatif::ProgressBar;
use nalgebra::Vector3;

use crate::episode::{self, EpisodePlan, Pipelining};
use crate::error::{Error, Result};
use crate::metrics::{self, Summary};
use crate::record::RecordSink;
use scenario::task::DemoPeriod;
use scenario::task::{Built, Common, TaskFiles};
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

/// Loads the scenario's scene at its rates, and the robot facts a controller is built with.
pub fn load_simulation(ls: &LoadedScenario) -> Result<(Simulation, RobotInfo)> {
    let rates = Rates {
        physics_hz: ls.scenario.scene.physics_hz,
        control_hz: ls.scenario.scene.control_hz,
    };
    let mut overrides = ls.scenario.scene.model_overrides();
    if let Some(w) = &ls.world {
        let m = &w.model;
        overrides.pad_stiffness_scale = m.pad_stiffness_scale.or(overrides.pad_stiffness_scale);
        overrides.rig_pivot_offset_m = m.rig_pivot_offset_m.or(overrides.rig_pivot_offset_m);
        overrides.mismatch = m.mismatch.or(overrides.mismatch);
        overrides.joint_frictionloss_nm =
            m.joint_frictionloss_nm.or(overrides.joint_frictionloss_nm);
        overrides.joint_damping_scale = m.joint_damping_scale.or(overrides.joint_damping_scale);
    }
    let sim = Simulation::load_with_overrides(&ls.model, rates, &overrides).map_err(|source| {
        Error::Simulation {
            scenario: ls.file.clone(),
            source,
        }
    })?;
    let (tool_com, tcp_offset) = sim.tool_geometry();
    let robot = RobotInfo {
        control_dt: sim.control_dt(),
        tool_mass: sim.ids().tool_mass,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        tool_com,
        tcp_offset,
    };
    Ok((sim, robot))
}

/// The scenario's task: its controller (for the arm `robot`) and its part of the plan.
pub fn build_task(ls: &LoadedScenario, robot: controllers::RobotInfo) -> Result<Built> {
    let sc = &ls.scenario;
    let common = Common {
        impedance: sc.impedance.gains(),
        approach_time_s: sc.scene.approach_time_s,
        lowpass_hz: sc.wrist.lowpass_hz,
        robot,
    };
    let files = TaskFiles {
        scenario: &ls.file,
        demonstration: ls.demonstration.as_ref(),
        coupling_model_in: ls.coupling_model_in.as_ref(),
    };
    Ok(sc.task.build(common, sc.press_duration_s(), files)?)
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
    let sc = &ls.scenario;
    let controller_error = |source| Error::Controller {
        scenario: ls.file.clone(),
        source,
    };
    let (mut sim, robot) = load_simulation(ls)?;
    let mut built = build_task(ls, robot)?;
    let plan = EpisodePlan {
        executions: built.executions,
        ticks_per_execution: built.ticks_per_execution,
        initial_q: sc.scene.initial_q,
        surface: sc.surface.plan(),
        force_target: built.force_target_n,
        force_limit: built.force_limit_n,
        sensing: &sc.sensing,
        world: ls.world.as_ref(),
        pipelining,
    };
    let mut acc = metrics::Accumulator::new(sc.settle_time_s, sim.pad_radius());
    let ep = episode::run_probed(
        &mut sim,
        &mut built.controller,
        &plan,
        progress,
        probe,
        &mut (&mut acc, &mut *sink),
    )
    .map_err(controller_error)?;
    let learned = built.controller.learned_state().map_err(controller_error)?;
    let figures = acc.finish(metrics::RunInfo {
        scenario: &ls.name,
        settle_time_s: sc.settle_time_s,
        steps: ep.steps,
        sim_time_s: ep.sim_time_s,
        wall_time_s: ep.wall_time_s,
        stopped: ep.stopped,
        pad_radius_m: sim.pad_radius(),
    });
    let mut summary = figures.summary;
    summary.method = sc.task.method_name().to_string();
    let (periods, executions) = if built.periodic {
        (figures.periods, figures.executions)
    } else {
        (Vec::new(), Vec::new())
    };
    Ok(RunOutput {
        ticks: ep.ticks,
        pipelined_ticks: ep.pipelined_ticks,
        summary,
        periods,
        executions,
        coupling_model: learned,
        demonstration: built.demonstration,
    })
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
