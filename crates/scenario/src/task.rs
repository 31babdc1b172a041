//! The tasks a scenario runs, one module each ([`press`], [`wiping`]). A task module owns
//! everything about its table: the ranges of its fields (declared once, with the unit and
//! the reason), its validation with typed field errors, its run length, its part of the
//! episode plan and its controller factory. Adding a method touches `controllers` and one
//! line of `wiping::controller` (called by [`wiping::build`]); adding a field touches its task module and the README's
//! example.

use std::path::{Path, PathBuf};

use controllers::field::FieldError;
use controllers::{Controller, ImpedanceGains, RobotInfo};

pub use controllers::wiping::{ForceRate, Method, WipingConfig};
pub use controllers::PressConfig;

use crate::error::Result;

pub mod handover;
pub mod press;
pub mod wiping;

/// One period of the demonstration, as written to `demonstration.csv`: what
/// `controllers::wiping::pattern::extract` found (the amplitude profile of the human motion).
#[derive(Debug, Clone, Copy, serde::Serialize, PartialEq)]
pub struct DemoPeriod {
    /// Period number (1-based).
    pub period: u32,
    /// Start (s, demonstration time).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// RMS radius of the pattern in this period (m).
    pub amplitude_m: f64,
}

/// The task a scenario runs: its `[press]` or its `[wiping]` table (exactly one).
// One per scenario, read once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// Press on one point with a PI force loop (the foundation's task).
    Press(PressConfig),
    /// The force-adaptive wiping task (the paper's section V).
    Wiping(WipingConfig),
    /// The hand-over reach to a moving hand (`[handover]`, with `[holder]`).
    Handover(controllers::handover::HandoverConfig),
}

/// What every task's controller is built with besides its own table: the scenario's
/// shared tables, in plain units.
#[derive(Debug, Clone)]
pub struct Common {
    /// The arm's Cartesian impedance.
    pub impedance: ImpedanceGains,
    /// Seconds from the start posture to above the contact point (s).
    pub approach_time_s: f64,
    /// Low-pass cutoff of the wrist force the controller uses (Hz; 0 = none).
    pub lowpass_hz: f64,
    /// The simulated arm's facts.
    pub robot: RobotInfo,
    /// The leader's demonstrated DMP in this arm's frame (the two-arm task with
    /// `holder.leader_dmp`); `None` otherwise.
    pub leader: Option<cc_dmp::PoseDmp>,
}

/// The files a task reads, resolved, with the scenario file they are named in (for errors).
#[derive(Debug, Clone, Copy)]
pub struct TaskFiles<'a> {
    /// The scenario file.
    pub scenario: &'a Path,
    /// The demonstration (wiping).
    pub demonstration: Option<&'a PathBuf>,
    /// A learned state to start from (wiping's `coupling_model_in`).
    pub coupling_model_in: Option<&'a PathBuf>,
}

/// A task's part of the episode plan: how long it runs, at which force, and what its
/// records report. Any controller doing the task runs to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskPlan {
    /// Executions (each from the same start).
    pub executions: usize,
    /// Control ticks per execution.
    pub ticks_per_execution: usize,
    /// Target normal force (N).
    pub force_target_n: f64,
    /// The safety layer's limit on the filtered wrist force (N).
    pub force_limit_n: Option<f64>,
    /// Whether the run has periods and executions to report (`periods.csv`,
    /// `executions.csv`): wiping does, press does not.
    pub periodic: bool,
}

/// A task's controller, with its part of the episode plan.
pub struct Built {
    /// The controller.
    pub controller: Box<dyn Controller + Send>,
    /// How long it runs, at which force.
    pub plan: TaskPlan,
    /// The periods found in the demonstration (wiping; empty for press).
    pub demonstration: Vec<DemoPeriod>,
}

impl Task {
    /// Checks the task's table, and `duration_s` (the press task's length; a wiping run's
    /// length follows from its table).
    pub fn validate(&self, duration_s: Option<f64>) -> std::result::Result<(), FieldError> {
        match self {
            Task::Press(p) => press::validate(p, duration_s),
            Task::Wiping(w) => wiping::validate(w, duration_s),
            Task::Handover(h) => handover::validate(h),
        }
    }

    /// The run's simulated length (s), all executions, and what it is made of (for a
    /// message); `duration_s` is the press task's.
    pub fn run_seconds(&self, approach_time_s: f64, duration_s: f64) -> (f64, &'static str) {
        match self {
            Task::Press(_) => (duration_s, "duration_s"),
            Task::Wiping(w) => (
                w.executions as f64 * wiping::seconds_per_execution(w, approach_time_s),
                wiping::RUN_LENGTH,
            ),
            Task::Handover(h) => (
                h.executions as f64 * (h.reach_time_s + h.hold_time_s),
                handover::RUN_LENGTH,
            ),
        }
    }

    /// Control ticks of the whole run at `control_dt` s per tick.
    pub fn run_ticks(&self, approach_time_s: f64, duration_s: f64, control_dt: f64) -> usize {
        match self {
            Task::Press(_) => press::ticks(duration_s, control_dt),
            Task::Wiping(w) => {
                w.executions * wiping::ticks_per_execution(w, approach_time_s, control_dt)
            }
            Task::Handover(h) => h.executions * handover::ticks_per_execution(h, control_dt),
        }
    }

    /// The task's part of the episode plan at `control_dt` s per tick, without building
    /// its controller; `duration_s` is the press task's length.
    pub fn plan(&self, approach_time_s: f64, duration_s: f64, control_dt: f64) -> TaskPlan {
        match self {
            Task::Press(p) => press::plan(p, duration_s, control_dt),
            Task::Wiping(w) => wiping::plan(w, approach_time_s, control_dt),
            Task::Handover(h) => handover::plan(h, control_dt),
        }
    }

    /// The task's controller and its part of the episode plan.
    pub fn build(&self, common: Common, duration_s: f64, files: TaskFiles<'_>) -> Result<Built> {
        match self {
            Task::Press(p) => Ok(press::build(p, &common, duration_s)),
            Task::Wiping(w) => wiping::build(w, common, files),
            Task::Handover(h) => Ok(handover::build(h, &common)),
        }
    }

    /// Who performs the task: the wiping method's name, or `press` (the PI press loop).
    pub fn method_name(&self) -> &'static str {
        match self {
            Task::Wiping(w) => w.method.name(),
            Task::Press(_) => "press",
            Task::Handover(h) => h.method.name(),
        }
    }

    /// The wiping table, for a wiping scenario.
    pub fn wiping(&self) -> Option<&WipingConfig> {
        match self {
            Task::Wiping(w) => Some(w),
            Task::Press(_) | Task::Handover(_) => None,
        }
    }

    /// The hand-over table, for a hand-over scenario.
    pub fn handover(&self) -> Option<&controllers::handover::HandoverConfig> {
        match self {
            Task::Handover(h) => Some(h),
            _ => None,
        }
    }
}
