//! The public door: a scenario (a file or a shipped name, with `--set`-style overrides)
//! made ready to run, and any [`Controller`] run through it with the standard records and
//! metrics. The runner's own methods go through it, and so does a controller of your own
//! (`crates/harness/tests/user_controller.rs`):
//!
//! ```no_run
//! # fn demo(my_controller: &mut (dyn controllers::Controller + Send)) -> harness::Result<()> {
//! let mut ready = harness::Ready::load("wipe_flat", &[])?;
//! ready.task.executions = 1; // the scenario's plan, changed where a study needs it
//! let run = ready.run(my_controller, &mut ())?;
//! println!("converged force RMSE {:.3} N", run.summary.converged_rmse);
//! # Ok(()) }
//! ```
//!
//! What a controller gets is the scenario's [`controllers::RobotInfo`] ([`Ready::robot`])
//! at construction and, per tick, the measured `Observation` through the scenario's sensor
//! models; it is judged by MuJoCo's contact forces. It never sees the simulation.

use control_loop::{Rates, Simulation};
use controllers::{Controller, RobotInfo};
use indicatif::ProgressBar;
use nalgebra::Vector3;
use scenario::task::{Built, Common, TaskFiles, TaskPlan};
use scenario::{LoadedScenario, Override};

use crate::episode::{self, EpisodePlan, Pipelining};
use crate::error::{Error, Result};
use crate::metrics::{self, ExecutionRow, PeriodRow, Summary};
use crate::record::RecordSink;

/// A scenario ready to run: its simulation loaded at its rates with its world, the robot's
/// facts a controller is built with, and its task's plan.
pub struct Ready {
    /// The scenario, resolved (overrides, tuned values and the drawn world applied).
    pub scenario: LoadedScenario,
    /// The simulated arm and scene (for the metrics' pad radius and the driver).
    pub sim: Simulation,
    /// What a controller is built with: the control period, the tool's mass and geometry.
    pub robot: RobotInfo,
    /// The task's plan (executions, ticks per execution, target and limit, periods);
    /// change it where a study runs the task otherwise.
    pub task: TaskPlan,
    /// The driver's loop: sequential (the default), or pipelined beside the physics.
    pub pipelining: Pipelining,
    /// The `method` column of the summary: the scenario's method unless changed.
    pub method: String,
    /// The two-arm task: the leader's demonstrated DMP as the wiping arm holds it (in its
    /// frame, through the calibrated base transform), where `holder.leader_dmp` asks for it.
    pub leader: Option<cc_dmp::PoseDmp>,
}

/// A finished (or stopped) episode: its figures, and what the driver counted.
#[derive(Debug, Clone)]
pub struct Finished {
    /// Control ticks recorded.
    pub ticks: usize,
    /// Ticks the controller ticked beside the physics ([`episode::Pipelining`]).
    pub pipelined_ticks: usize,
    /// Why the driver stopped the run early (the force limit, a link's collision, the
    /// physics), or `None`: it ran to its end. The summary's `stopped` adds what the
    /// metrics find (a run that never touched the surface).
    pub stopped: Option<episode::StopReason>,
    /// The metrics.
    pub summary: Summary,
    /// Per-period figures (a periodic task; empty otherwise).
    pub periods: Vec<PeriodRow>,
    /// Per-execution touch-down figures (a periodic task; empty otherwise).
    pub executions: Vec<ExecutionRow>,
}

impl Ready {
    /// The scenario `arg` (a path, or a name under `scenarios/`) with `overrides`, ready.
    pub fn load(arg: &str, overrides: &[Override]) -> Result<Ready> {
        let ls = scenario::load_with_overrides(&scenario::resolve(arg), overrides)?;
        Ready::new(ls)
    }

    /// A loaded scenario, ready: its scene loaded at its rates with its drawn world.
    pub fn new(ls: LoadedScenario) -> Result<Ready> {
        let (mut sim, robot) = load_simulation(&ls)?;
        let sc = &ls.scenario;
        let task = sc.task.plan(
            sc.scene.approach_time_s,
            sc.press_duration_s(),
            robot.control_dt,
        );
        let method = sc.task.method_name().to_string();
        let leader = match &sc.holder {
            Some(h) if h.leader_dmp => {
                let plan = h.plan(ls.world.as_ref().map(|w| w.seed));
                let duration = task.ticks_per_execution as f64 * robot.control_dt;
                episode::follower_leader_dmp(&mut sim, &plan, duration)
            }
            _ => None,
        };
        Ok(Ready {
            leader,
            scenario: ls,
            sim,
            robot,
            task,
            pipelining: Pipelining::Sequential,
            method,
        })
    }

    /// The scenario's own controller (its task's method, learned from its demonstration).
    pub fn scenario_controller(&self) -> Result<Built> {
        scenario_controller_led(&self.scenario, self.robot, self.leader.clone())
    }

    /// The episode plan of [`Ready::task`] in this scenario's world.
    pub fn plan(&self) -> EpisodePlan<'_> {
        plan_of(&self.scenario, &self.task, self.pipelining)
    }

    /// The simulation and the episode plan of [`Ready::task`], borrowed together: what an
    /// [`episode::Stepper`] steps.
    pub fn parts(&mut self) -> (&mut Simulation, EpisodePlan<'_>) {
        let plan = plan_of(&self.scenario, &self.task, self.pipelining);
        (&mut self.sim, plan)
    }

    /// Runs `controller` through the driver, every tick's record to `sink` as well (`()`:
    /// none kept; a `Vec<TickRecord>` keeps them all), and computes the standard metrics.
    pub fn run<C, S>(&mut self, controller: &mut C, sink: &mut S) -> Result<Finished>
    where
        C: Controller + ?Sized + Send,
        S: RecordSink + Send,
    {
        self.run_probed(controller, None, &mut (), sink)
    }

    /// [`Ready::run`], `progress` advanced once per control tick and the driver watched by
    /// `probe` ([`episode::Probe`]).
    pub fn run_probed<C, P, S>(
        &mut self,
        controller: &mut C,
        progress: Option<&ProgressBar>,
        probe: &mut P,
        sink: &mut S,
    ) -> Result<Finished>
    where
        C: Controller + ?Sized + Send,
        P: episode::Probe,
        S: RecordSink + Send,
    {
        let Ready {
            scenario: ls,
            sim,
            task,
            pipelining,
            method,
            ..
        } = self;
        let sc = &ls.scenario;
        let plan = plan_of(ls, task, *pipelining);
        let mut acc = metrics::Accumulator::new(sc.settle_time_s, sim.pad_radius());
        if let Some(h) = sc.task.handover() {
            acc = acc.with_handover(metrics::handover::HandoverJudge {
                offset: h.offset().coords,
                reach_time_s: h.reach_time_s,
                meet_within_m: h.meet_within_m,
            });
        }
        let ep = episode::run_probed(
            sim,
            controller,
            &plan,
            progress,
            probe,
            &mut (&mut acc, &mut *sink),
        )
        .map_err(|source| Error::Controller {
            scenario: ls.file.clone(),
            source,
        })?;
        let figures = acc.finish(metrics::RunInfo {
            scenario: &ls.name,
            settle_time_s: sc.settle_time_s,
            steps: ep.steps,
            sim_time_s: ep.sim_time_s,
            wall_time_s: ep.wall_time_s,
            stopped: ep.stopped.clone(),
            pad_radius_m: sim.pad_radius(),
        });
        let mut summary = figures.summary;
        summary.method.clone_from(method);
        let (periods, executions) = if task.periodic {
            (figures.periods, figures.executions)
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Finished {
            ticks: ep.ticks,
            pipelined_ticks: ep.pipelined_ticks,
            stopped: ep.stopped,
            summary,
            periods,
            executions,
        })
    }
}

/// `task` in the world of `ls`, in the loop `pipelining`.
fn plan_of<'a>(ls: &'a LoadedScenario, task: &TaskPlan, pipelining: Pipelining) -> EpisodePlan<'a> {
    let sc = &ls.scenario;
    EpisodePlan {
        executions: task.executions,
        ticks_per_execution: task.ticks_per_execution,
        initial_q: sc.scene.initial_q,
        surface: sc.surface.plan(),
        force_target: task.force_target_n,
        force_limit: task.force_limit_n,
        sensing: &sc.sensing,
        world: ls.world.as_ref(),
        pipelining,
        holder: sc
            .holder
            .as_ref()
            .map(|h| h.plan(ls.world.as_ref().map(|w| w.seed))),
    }
}

/// The scenario's own controller for the arm `robot` (no simulation needed: a test of the
/// schema builds it with a stated arm).
pub fn scenario_controller(ls: &LoadedScenario, robot: RobotInfo) -> Result<Built> {
    scenario_controller_led(ls, robot, None)
}

/// [`scenario_controller`] with the leader's demonstrated DMP `leader` (the two-arm
/// task's, from [`Ready`]).
pub fn scenario_controller_led(
    ls: &LoadedScenario,
    robot: RobotInfo,
    leader: Option<cc_dmp::PoseDmp>,
) -> Result<Built> {
    let sc = &ls.scenario;
    let common = Common {
        impedance: sc.impedance.gains(),
        approach_time_s: sc.scene.approach_time_s,
        lowpass_hz: sc.wrist.lowpass_hz,
        robot,
        leader,
    };
    let files = TaskFiles {
        scenario: &ls.file,
        demonstration: ls.demonstration.as_ref(),
        coupling_model_in: ls.coupling_model_in.as_ref(),
    };
    Ok(sc.task.build(common, sc.press_duration_s(), files)?)
}

/// Loads the scenario's scene at its rates with its drawn world, and the robot facts a
/// controller is built with.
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
