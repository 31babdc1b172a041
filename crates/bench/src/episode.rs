//! The episode driver: one loop, generic over the controller, shared by every task and
//! method.
//!
//! For each execution: reset the simulated world (arm posture, surface placement), let the
//! controller [`reset`](Controller::reset) from the first observation, then per control
//! tick: move the surface rig, observe, pass the observation through the sensor models
//! ([`Sensors`]: wrist noise, bias, drift, latency; the tracker's noise, rate and latency;
//! encoder resolution), apply the perception model (an unperceived surface stays where it
//! was seen during training), [`tick`](Controller::tick) the controller, send its torques
//! over the fieldbus ([`CommandDelay`]), record the tick with the ground truth, check the
//! safety limit, and advance the physics. After an execution that ran to its end the controller's
//! [`end_execution`](Controller::end_execution) hook runs (learning).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use control_loop::{
    CommandDelay, Observation, SensingConfig, Sensors, Simulation, SurfaceEstimate,
};
use controllers::{Command, Controller, ControllerError, Telemetry};
use indicatif::ProgressBar;
use nalgebra::Point3;

use crate::record::{RecordSink, TickRecord};
use crate::scenario::SurfaceConfig;

mod pipeline;

/// Whether the driver may tick the controller on a second thread beside the physics.
static PIPELINE: AtomicBool = AtomicBool::new(false);

/// Lets the driver tick the controller on a second thread while the physics steps, where
/// the fieldbus has a delay (the realistic sensing's one tick) and the machine has a second
/// core ([`pipeline`]: the records are the same). The runner binary turns it on for a
/// single run (`bench run`, `bench perf`); library callers run sequentially unless they
/// turn it on, and sweeps always do: their cells already fill the cores, and a run on one
/// of rayon's threads never pipelines ([`pipelined`]).
pub fn set_pipelining(on: bool) {
    PIPELINE.store(on, Ordering::Relaxed);
}

/// Whether this plan's executions run pipelined.
pub fn pipelined(plan: &EpisodePlan<'_>) -> bool {
    PIPELINE.load(Ordering::Relaxed)
        && plan.sensing.command_delay_ticks >= 1
        && rayon::current_thread_index().is_none()
        && std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2)
}

/// What the driver runs: how many executions of how many ticks, from which posture, on
/// which surface, under which safety limit.
#[derive(Debug, Clone)]
pub struct EpisodePlan<'a> {
    /// Executions (each starts from the same initial state).
    pub executions: usize,
    /// Control ticks per execution.
    pub ticks_per_execution: usize,
    /// Start posture of the arm (rad); the model's `home` keyframe when `None`.
    pub initial_q: Option<[f64; 7]>,
    /// The surface rig's placement and motion, and whether the controller perceives it.
    pub surface: &'a SurfaceConfig,
    /// Target normal force (N), written into every record.
    pub force_target: f64,
    /// The safety layer: stop when the controller's filtered wrist force exceeds this (N).
    pub force_limit: Option<f64>,
    /// The sensor models and the fieldbus delay.
    pub sensing: &'a SensingConfig,
    /// The randomised world's start posture, motion phases and believed pose
    /// ([`crate::randomize`]); `None`: the scenario's exact world.
    pub world: Option<&'a crate::randomize::World>,
}

/// The simulated robot's hardware between the physics and the controller.
struct Hardware {
    sensors: Sensors,
    bus: CommandDelay,
    /// The phases at which this execution meets the surface's motion (rad: tilt, shift).
    motion_phase: (f64, f64),
}

/// What an episode measured besides its records (which went to the [`RecordSink`]).
#[derive(Debug, Clone)]
pub struct Episode {
    /// Control ticks recorded over all executions.
    pub ticks: usize,
    /// Whether the controller ticked beside the physics ([`set_pipelining`]).
    pub pipelined: bool,
    /// Physics steps taken.
    pub steps: usize,
    /// Simulated time over all executions (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the loop (s).
    pub wall_time_s: f64,
    /// Why the episode stopped early; empty when it ran to its end.
    pub stopped_reason: String,
}

/// The parts of one control tick, in order, as a [`Probe`] sees them end (`phase as
/// usize` is its place in [`Phase::ALL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// The rig's servo targets, `observe`, the sensor models, the perception model.
    Observe,
    /// The controller's `tick`.
    Controller,
    /// The fieldbus delay and the torques written (clipped) into the actuators.
    Torques,
    /// The ground truth (contacts), the record, the progress bar and the safety checks.
    Record,
    /// The physics steps of one control period.
    Physics,
}

impl Phase {
    /// Every phase, in tick order.
    pub const ALL: [Phase; 5] = [
        Phase::Observe,
        Phase::Controller,
        Phase::Torques,
        Phase::Record,
        Phase::Physics,
    ];
}

/// Watches the driver from outside without changing what it does (`cargo xtask bench`
/// times the phases and records the controls to replay them). Every method does nothing by
/// default, and `()` is the probe of a normal run, so a normal run pays nothing for it.
pub trait Probe {
    /// An execution's loop is about to start, from the simulation's present state.
    fn execution_started(&mut self, _sim: &Simulation) {}
    /// `phase` of the present tick has ended (the pipelined driver reports only
    /// [`Phase::Observe`] and [`Phase::Physics`]: the controller and the record run on its
    /// worker thread, beside the physics).
    fn phase_ended(&mut self, _phase: Phase) {}
    /// The tick's controls are written and the physics steps next (the sequential driver
    /// does not call it for a tick the safety checks stopped; the pipelined one steps that
    /// tick's physics before the checks, and calls it).
    fn controls_written(&mut self, _sim: &Simulation) {}
    /// The execution's loop has ended (`ran`: to its end, not stopped).
    fn execution_ended(&mut self, _sim: &Simulation, _ran: bool) {}
}

impl Probe for () {}

/// Runs `controller` on `sim` as `plan` says, handing each tick's record to `sink` as it
/// is made (a `Vec<TickRecord>` keeps them all).
pub fn run<C: Controller + ?Sized + Send, S: RecordSink + Send>(
    sim: &mut Simulation,
    controller: &mut C,
    plan: &EpisodePlan<'_>,
    progress: Option<&ProgressBar>,
    sink: &mut S,
) -> Result<Episode, ControllerError> {
    run_probed(sim, controller, plan, progress, &mut (), sink)
}

/// [`run`], watched by `probe`.
pub fn run_probed<C: Controller + ?Sized + Send, P: Probe, S: RecordSink + Send>(
    sim: &mut Simulation,
    controller: &mut C,
    plan: &EpisodePlan<'_>,
    progress: Option<&ProgressBar>,
    probe: &mut P,
    sink: &mut S,
) -> Result<Episode, ControllerError> {
    let mut episode = Episode {
        ticks: 0,
        pipelined: pipelined(plan),
        steps: 0,
        sim_time_s: 0.0,
        wall_time_s: 0.0,
        stopped_reason: String::new(),
    };
    let wall = Instant::now();
    let mut obs = Observation::default();
    let mut command = Command::default();
    let mut hw = Hardware {
        sensors: Sensors::new(*plan.sensing, sim.control_dt()),
        bus: CommandDelay::new(plan.sensing.command_delay_ticks),
        motion_phase: (0.0, 0.0),
    };
    for execution in 0..plan.executions {
        hw.motion_phase = plan.world.map_or((0.0, 0.0), |w| w.motion_phase(execution));
        let trained = start_execution(sim, plan, &mut hw, &mut obs);
        let perceive = |obs: &mut Observation| {
            if let Some(pose) = trained {
                obs.surface = SurfaceEstimate::at_rest(pose, 0.0);
            }
        };
        perceive(&mut obs);
        controller.reset(execution, &obs)?;
        probe.execution_started(sim);
        let run_one = if episode.pipelined {
            pipeline::run_execution
        } else {
            run_execution
        };
        let ran = run_one(
            sim,
            controller,
            plan,
            execution,
            (&mut hw, &mut obs, &mut command),
            &perceive,
            &mut episode,
            (progress, &mut *probe, &mut *sink),
        );
        probe.execution_ended(sim, ran);
        episode.sim_time_s += sim.time();
        if !ran {
            break;
        }
        controller.end_execution()?;
    }
    episode.wall_time_s = wall.elapsed().as_secs_f64();
    Ok(episode)
}

/// Resets the world for an execution and observes it. Returns the surface pose seen during
/// training when the controller does not perceive the surface.
fn start_execution(
    sim: &mut Simulation,
    plan: &EpisodePlan<'_>,
    hw: &mut Hardware,
    obs: &mut Observation,
) -> Option<nalgebra::Isometry3<f64>> {
    let s = plan.surface;
    sim.reset();
    if let Some(q) = plan.initial_q {
        sim.set_arm_posture(&q.into());
    }
    if let Some(w) = plan.world {
        if w.posture_offset_rad.iter().any(|&d| d != 0.0) {
            sim.observe(obs);
            let q = obs.q + control_loop::JointVector::from(w.posture_offset_rad);
            sim.set_arm_posture(&q);
        }
    }
    // What the controller saw of the surface while the motion was trained.
    sim.place_surface(s.trained_tilt_deg.to_radians(), 0.0);
    sim.observe(obs);
    let trained_pose = match plan.world {
        Some(w) if w.believed_pose_from_tracker => hw.sensors.glance(&obs.surface.pose),
        _ => obs.surface.pose,
    };
    let (tilt0, shift0, _, _) = s.motion_at_phase(0.0, hw.motion_phase);
    sim.place_surface(tilt0, shift0);
    sim.observe(obs);
    // The motors hold the arm against gravity until the first command arrives.
    hw.bus.start_execution(&obs.bias);
    hw.sensors.start_execution(obs);
    hw.sensors.measure(obs);
    (!s.perceived).then_some(trained_pose)
}

/// The start of a tick at `t` s into the execution: the rig's servo targets, the
/// observation through the sensor models and the perception model.
fn observe_tick(
    sim: &mut Simulation,
    plan: &EpisodePlan<'_>,
    (hw, obs): (&mut Hardware, &mut Observation),
    perceive: &dyn Fn(&mut Observation),
    t: f64,
) {
    let (tilt, shift, _, _) = plan.surface.motion_at_phase(t, hw.motion_phase);
    sim.set_surface_servo(tilt, shift);
    sim.observe(obs);
    hw.sensors.measure(obs);
    perceive(obs);
}

/// The control loop of one execution. Returns false when it stopped early (the reason is
/// in `episode.stopped_reason`).
#[allow(clippy::too_many_arguments)]
fn run_execution<C: Controller + ?Sized + Send, P: Probe, S: RecordSink + Send>(
    sim: &mut Simulation,
    controller: &mut C,
    plan: &EpisodePlan<'_>,
    execution: usize,
    (hw, obs, command): (&mut Hardware, &mut Observation, &mut Command),
    perceive: &dyn Fn(&mut Observation),
    episode: &mut Episode,
    (progress, probe, sink): (Option<&ProgressBar>, &mut P, &mut S),
) -> bool {
    let dt = sim.control_dt();
    let mut last_point = Point3::origin();
    for tick in 0..plan.ticks_per_execution {
        observe_tick(sim, plan, (hw, obs), perceive, tick as f64 * dt);
        probe.phase_ended(Phase::Observe);
        let truth = sim.contact_truth(last_point);
        last_point = truth.point;
        probe.phase_ended(Phase::Record);
        controller.tick(obs, command);
        probe.phase_ended(Phase::Controller);
        let clipped = sim.apply_torques(&hw.bus.send(&command.torques));
        probe.phase_ended(Phase::Torques);
        let telemetry = controller.telemetry();
        sink.record(&TickRecord::new(
            execution as u32,
            obs,
            &truth,
            telemetry,
            plan.force_target,
            clipped,
        ));
        episode.ticks += 1;
        if let Some(pb) = progress {
            pb.inc(1);
        }
        if let Some(reason) = stop_reason(sim, plan, execution, obs.time, &truth, telemetry) {
            episode.stopped_reason = reason;
            episode.steps += tick * sim.substeps();
            return false;
        }
        probe.phase_ended(Phase::Record);
        // Only the controls that are stepped: a tick stopped above never reaches here.
        probe.controls_written(sim);
        let advanced = sim.advance();
        probe.phase_ended(Phase::Physics);
        if let Err(e) = advanced {
            episode.stopped_reason = format!("{e} (execution {execution})");
            episode.steps += (tick + 1) * sim.substeps();
            return false;
        }
    }
    episode.steps += plan.ticks_per_execution * sim.substeps();
    true
}

/// The safety checks of a tick: a link or the holder touching the surface, or the filtered
/// wrist force over the limit. The reason to stop, if any.
fn stop_reason(
    sim: &Simulation,
    plan: &EpisodePlan<'_>,
    execution: usize,
    time: f64,
    truth: &control_loop::ContactTruth,
    telemetry: &Telemetry,
) -> Option<String> {
    if let Some((toucher, surface)) = truth.collision {
        return Some(format!(
            "collision: {} touched {} at t={time:.3} s of execution {execution} (only the pad may touch the surface)",
            sim.geom_name(toucher),
            sim.geom_name(surface),
        ));
    }
    let force = telemetry.normal_force_filtered;
    plan.force_limit.filter(|&l| force > l).map(|limit| {
        format!(
            "force limit {limit:.1} N exceeded (wrist sensor {force:.1} N) at t={time:.3} s of execution {execution}"
        )
    })
}
