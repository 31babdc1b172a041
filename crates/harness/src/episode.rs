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

use std::time::Instant;

use control_loop::{CommandDelay, Observation, SensingConfig, Sensors, Simulation};
use controllers::{Command, Controller, ControllerError, Telemetry};
use indicatif::ProgressBar;
use nalgebra::Point3;

use crate::record::{RecordSink, TickRecord};

mod contention;
mod holder;
mod pipeline;
mod stepper;
pub(crate) mod stop;

pub use stepper::{Stepped, Stepper};

pub use scenario::rig::{MotionPhase, SurfaceMotion, SurfacePlan, SurfaceState};
pub use stop::StopReason;

/// How the driver runs the controller's tick against the physics step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pipelining {
    /// One thread: observe, tick the controller, step the physics.
    Sequential,
    /// The controller may tick on a second thread while the physics steps (`episode::pipeline`:
    /// the records are the same). Needs a fieldbus delay of at least one tick; without one
    /// the driver runs sequentially. The driver times both loops as it goes and runs the
    /// faster (`Chooser`): where the second thread gets no core of its own (a machine
    /// busy with other work), that is the sequential one.
    Pipelined,
    /// Stretches pipelined and sequential in turn, whatever their speed (the pipelined
    /// first): the hand-overs between the two loops, every one, for the tests that check
    /// the two record the same. Needs the fieldbus delay as `Pipelined` does.
    Alternating,
}

impl Pipelining {
    /// The mode for one run on this process: pipelined where the fieldbus delays each
    /// command by at least one tick (the realistic sensing) and the process may use at
    /// least two cores (`available_parallelism`, which honours the affinity mask and cgroup
    /// quotas), else sequential. Sweeps run their cells [`Pipelining::Sequential`]: the
    /// cells already fill the cores.
    pub fn for_one_run(sensing: &SensingConfig) -> Pipelining {
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        if sensing.command_delay_ticks >= 1 && cores >= 2 {
            Pipelining::Pipelined
        } else {
            Pipelining::Sequential
        }
    }
}

/// The leader's demonstrated DMP of `sim`'s two-arm task as the wiping arm holds it: the
/// holding arm's plan for the board over executions of `duration_s`, in the wiping arm's
/// frame through the calibrated base transform (with its error). `None` where the scene
/// has no holding arm.
pub fn follower_leader_dmp(
    sim: &mut Simulation,
    plan: &scenario::holder::HolderPlan,
    duration_s: f64,
) -> Option<cc_dmp::PoseDmp> {
    holder::HolderDriver::follower_copy(sim, plan, duration_s)
}

/// What the driver runs: how many executions of how many ticks, from which posture, on
/// which surface, under which safety limit, on how many threads.
#[derive(Debug, Clone)]
pub struct EpisodePlan<'a> {
    /// Executions (each starts from the same initial state).
    pub executions: usize,
    /// Control ticks per execution.
    pub ticks_per_execution: usize,
    /// Start posture of the arm (rad); the model's `home` keyframe when `None`.
    pub initial_q: Option<[f64; 7]>,
    /// The surface rig's placement and motion, and whether the controller perceives it.
    pub surface: SurfacePlan,
    /// Target normal force (N), written into every record.
    pub force_target: f64,
    /// The safety layer: stop when the controller's filtered wrist force exceeds this (N).
    pub force_limit: Option<f64>,
    /// The sensor models and the fieldbus delay.
    pub sensing: &'a SensingConfig,
    /// The randomised world's start posture, motion phases and believed pose
    /// ([`scenario::randomize`]); `None`: the scenario's exact world.
    pub world: Option<&'a scenario::randomize::World>,
    /// Whether the controller may tick beside the physics ([`Pipelining::for_one_run`]).
    pub pipelining: Pipelining,
    /// The two-arm task's holding arm and what the wiping arm knows of the board
    /// ([`scenario::holder`]); `None` for every one-arm scenario.
    pub holder: Option<scenario::holder::HolderPlan>,
}

/// The simulated robot's hardware between the physics and the controller.
struct Hardware {
    sensors: Sensors,
    bus: CommandDelay,
    /// Where this execution meets the surface's motion.
    motion_phase: MotionPhase,
    /// The two-arm task's holding arm (made at the first execution's start).
    holder: Option<holder::HolderDriver>,
}

/// What an episode measured besides its records (which went to the [`RecordSink`]).
#[derive(Debug, Clone)]
pub struct Episode {
    /// Control ticks recorded over all executions.
    pub ticks: usize,
    /// Ticks the controller ticked beside the physics ([`Pipelining`]).
    pub pipelined_ticks: usize,
    /// Physics steps taken.
    pub steps: usize,
    /// Simulated time over all executions (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the loop (s).
    pub wall_time_s: f64,
    /// Why the episode stopped early; `None` when it ran to its end.
    pub stopped: Option<StopReason>,
}

impl Episode {
    /// An episode before its first tick.
    fn none_yet() -> Episode {
        Episode {
            ticks: 0,
            pipelined_ticks: 0,
            steps: 0,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            stopped: None,
        }
    }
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

/// A probe that may be absent (a run that keeps no frames).
impl<P: Probe> Probe for Option<P> {
    fn execution_started(&mut self, sim: &Simulation) {
        if let Some(p) = self {
            p.execution_started(sim);
        }
    }
    fn phase_ended(&mut self, phase: Phase) {
        if let Some(p) = self {
            p.phase_ended(phase);
        }
    }
    fn controls_written(&mut self, sim: &Simulation) {
        if let Some(p) = self {
            p.controls_written(sim);
        }
    }
    fn execution_ended(&mut self, sim: &Simulation, ran: bool) {
        if let Some(p) = self {
            p.execution_ended(sim, ran);
        }
    }
}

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
    let mut chooser = Chooser::new(if plan.sensing.command_delay_ticks >= 1 {
        plan.pipelining
    } else {
        Pipelining::Sequential
    });
    let mut episode = Episode::none_yet();
    let wall = Instant::now();
    let mut obs = Observation::default();
    let mut command = Command::default();
    let mut hw = Hardware {
        sensors: Sensors::new(*plan.sensing, sim.control_dt()),
        bus: CommandDelay::new(plan.sensing.command_delay_ticks),
        motion_phase: MotionPhase::default(),
        holder: None,
    };
    for execution in 0..plan.executions {
        hw.motion_phase = plan
            .world
            .map_or(MotionPhase::default(), |w| w.motion_phase(execution));
        let trained = start_execution(sim, plan, &mut hw, &mut obs);
        let perceive = stepper::perceiver(trained);
        perceive(&mut obs);
        controller.reset(execution, &obs)?;
        probe.execution_started(sim);
        let mut loop_state = Loop {
            execution,
            hw: &mut hw,
            obs: &mut obs,
            command: &mut command,
            perceive: &perceive,
            episode: &mut episode,
            progress,
            last_point: Point3::origin(),
        };
        let mut tick = 0;
        while tick < plan.ticks_per_execution && loop_state.episode.stopped.is_none() {
            let (mode, length) = chooser.next();
            let ticks = tick..plan.ticks_per_execution.min(tick.saturating_add(length));
            let started = Instant::now();
            let waited = contention::waited();
            let parts = (&mut *probe, &mut *sink);
            match mode {
                Pipelining::Pipelined | Pipelining::Alternating => {
                    loop_state.episode.pipelined_ticks += ticks.len();
                    pipeline::run_ticks(
                        sim,
                        controller,
                        plan,
                        &mut loop_state,
                        ticks.clone(),
                        parts,
                    );
                }
                Pipelining::Sequential => {
                    run_ticks(sim, controller, plan, &mut loop_state, ticks.clone(), parts);
                }
            }
            let waited = contention::waited()
                .zip(waited)
                .map(|(now, then)| now.saturating_sub(then));
            chooser.timed(mode, ticks.len(), started.elapsed(), waited);
            tick = ticks.end;
        }
        let ran = episode.stopped.is_none();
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

/// Ticks of a stretch in the loop that is faster at present.
const RUN_TICKS: usize = 1000;
/// Ticks of a stretch that times the other loop again (and of the first, pipelined one).
const TRIAL_TICKS: usize = 300;
/// Stretches in the faster loop before the first trial of the other: that trial costs at
/// most 300 / 8300 = 3.6 % of the ticks in the slower loop.
const RUNS_PER_TRIAL: usize = 8;
/// The most stretches between two trials. Each trial that confirms the faster loop
/// doubles the gap up to this (300 / 64 300 = 0.5 % of the ticks in the slower loop,
/// which on a loaded machine may be several times slower); a change of choice sets it
/// back to [`RUNS_PER_TRIAL`].
const MAX_RUNS_PER_TRIAL: usize = 64;

/// The pipelined loop is chosen only where it takes less than this share of the
/// sequential loop's time per tick.
const PIPELINED_MARGIN: f64 = 0.9;

/// Picks the loop for each stretch of ticks where the driver may pipeline: the one whose
/// last stretch took less wall time per tick (by [`PIPELINED_MARGIN`] for the pipelined),
/// the other timed again after [`RUNS_PER_TRIAL`] stretches, a gap that doubles up to
/// [`MAX_RUNS_PER_TRIAL`] while the trials confirm the choice and starts again where the
/// choice changes (the load on a machine changes, but a trial of a loop that loses costs
/// time). The two loops record the same
/// ticks, so the choice changes only the speed.
struct Chooser {
    /// What the plan allows.
    plan: Pipelining,
    /// Stretches chosen so far (for [`Pipelining::Alternating`]).
    stretches: usize,
    /// Wall time per tick of the last timed stretch (ns): sequential, pipelined.
    ns_per_tick: [Option<f64>; 2],
    since_trial: usize,
    /// Stretches in the faster loop between two trials of the other.
    runs_per_trial: usize,
    /// Whether the stretch now running is a trial of the slower loop.
    in_trial: bool,
    /// The faster loop at the last stretch chosen.
    last_faster: Option<Pipelining>,
    /// Whether the driver's thread waited for a core in the last timed stretch
    /// ([`contention::CONTENDED_WAIT_SHARE`]).
    contended: bool,
}

impl Chooser {
    fn new(plan: Pipelining) -> Chooser {
        Chooser {
            plan,
            stretches: 0,
            ns_per_tick: [None, None],
            since_trial: 0,
            runs_per_trial: RUNS_PER_TRIAL,
            in_trial: false,
            last_faster: None,
            contended: false,
        }
    }

    /// The faster loop by the last timings, once both are timed.
    fn faster(&self) -> Option<Pipelining> {
        match self.ns_per_tick {
            // Pipelining takes a second core: on a near tie the sequential loop leaves it
            // to other work.
            [Some(seq), Some(pipe)] if pipe < PIPELINED_MARGIN * seq => Some(Pipelining::Pipelined),
            [Some(_), Some(_)] => Some(Pipelining::Sequential),
            _ => None,
        }
    }

    /// The loop for the next stretch, and its length in ticks.
    fn next(&mut self) -> (Pipelining, usize) {
        use Pipelining::{Alternating, Pipelined, Sequential};
        match self.plan {
            Sequential => return (Sequential, usize::MAX),
            Alternating => {
                self.stretches += 1;
                let mode = if self.stretches % 2 == 1 {
                    Pipelined
                } else {
                    Sequential
                };
                return (mode, RUN_TICKS);
            }
            Pipelined => {}
        }
        if self.contended {
            // No core to spare: a second thread would only wait for one. The sequential
            // stretches go on measuring the wait, and the choice comes back when it ends.
            self.last_faster = Some(Sequential);
            self.in_trial = false;
            return (Sequential, RUN_TICKS);
        }
        let faster = self.faster();
        if faster != self.last_faster {
            // The load came or went: the other loop is timed again soon.
            self.runs_per_trial = RUNS_PER_TRIAL;
            self.since_trial = 0;
        } else if self.in_trial {
            // A trial confirmed the choice: the next one waits longer.
            self.runs_per_trial = (self.runs_per_trial * 2).min(MAX_RUNS_PER_TRIAL);
        }
        self.last_faster = faster;
        self.in_trial = false;
        match (self.ns_per_tick, faster) {
            // The sequential loop first: it measures whether a core is free at all.
            ([None, _], _) => (Sequential, TRIAL_TICKS),
            ([_, None], _) | (_, None) => (Pipelined, TRIAL_TICKS),
            (_, Some(faster)) => {
                if self.since_trial >= self.runs_per_trial {
                    self.since_trial = 0;
                    self.in_trial = true;
                    let slower = if faster == Pipelined {
                        Sequential
                    } else {
                        Pipelined
                    };
                    (slower, TRIAL_TICKS)
                } else {
                    self.since_trial += 1;
                    (faster, RUN_TICKS)
                }
            }
        }
    }

    /// A stretch of `ticks` in `mode` took `wall`, the driver's thread `waited` of it for
    /// a core (where the kernel tells); an execution's short last stretch is not timed.
    fn timed(
        &mut self,
        mode: Pipelining,
        ticks: usize,
        wall: std::time::Duration,
        waited: Option<std::time::Duration>,
    ) {
        if ticks >= TRIAL_TICKS / 2 {
            let i = usize::from(mode != Pipelining::Sequential);
            self.ns_per_tick[i] = Some(wall.as_nanos() as f64 / ticks as f64);
            self.contended = waited.is_some_and(|w| {
                w.as_secs_f64() >= contention::CONTENDED_WAIT_SHARE * wall.as_secs_f64()
            });
        }
    }
}

/// One execution's loop state, shared by the two drivers.
struct Loop<'a, 'p> {
    execution: usize,
    hw: &'a mut Hardware,
    obs: &'a mut Observation,
    command: &'a mut Command,
    perceive: &'a dyn Fn(&mut Observation),
    episode: &'a mut Episode,
    progress: Option<&'p ProgressBar>,
    /// The contact point of the last tick's ground truth (where the next one looks first).
    last_point: Point3<f64>,
}

impl Loop<'_, '_> {
    /// The start of a tick at `t` s into the execution: the rig's servo targets, the
    /// observation through the sensor models and the perception model.
    fn observe(&mut self, sim: &mut Simulation, plan: &EpisodePlan<'_>, t: f64) {
        // The state first (its reading does not depend on the servo targets), then the
        // targets, the relief's height under the pad's centre included.
        sim.observe(self.obs);
        let motion = &plan.surface.motion;
        let rig = motion.at(t, self.hw.motion_phase);
        sim.set_surface_servo(
            rig.tilt_rad,
            rig.shift_m + relief_under_pad(motion, self.obs),
        );
        if let Some(h) = &mut self.hw.holder {
            h.tick(sim, self.obs.time, t == 0.0, sim.control_dt());
        }
        self.hw.sensors.measure(self.obs);
        known_board(self.hw, self.obs);
        (self.perceive)(self.obs);
    }

    /// The tick's ground truth (for the records and the metrics), the holding arm's
    /// deviation from its plan included.
    fn truth(&mut self, sim: &Simulation) -> control_loop::ContactTruth {
        let mut truth = sim.contact_truth(self.last_point);
        self.last_point = truth.point;
        truth.board_deviation = self
            .hw
            .holder
            .as_ref()
            .and_then(holder::HolderDriver::deviation);
        truth
    }

    /// The end of a tick, the same in both drivers: the tick counted, the progress bar,
    /// and the safety checks. Returns whether the run goes on.
    fn tick_ended(
        &mut self,
        sim: &Simulation,
        plan: &EpisodePlan<'_>,
        truth: &control_loop::ContactTruth,
        telemetry: &Telemetry,
    ) -> bool {
        self.episode.ticks += 1;
        if let Some(pb) = self.progress {
            pb.inc(1);
        }
        let stop = stop_reason(sim, plan, self.execution, self.obs.time, truth, telemetry);
        self.stop(stop)
    }

    /// The physics stepped (`advanced`: what MuJoCo said): the steps counted. Returns
    /// whether the run goes on.
    fn stepped(&mut self, sim: &Simulation, advanced: Result<(), control_loop::SimError>) -> bool {
        self.episode.steps += sim.substeps();
        let execution = self.execution;
        self.stop(
            advanced
                .err()
                .map(|error| StopReason::Physics { error, execution }),
        )
    }

    fn stop(&mut self, reason: Option<StopReason>) -> bool {
        let go_on = reason.is_none();
        self.episode.stopped = self.episode.stopped.take().or(reason);
        go_on
    }
}

/// The two-arm task with the board known from the holding arm's encoders: the
/// observation's surface is that, not the tracker's.
fn known_board(hw: &Hardware, obs: &mut Observation) {
    if let Some(h) = &hw.holder {
        if h.source() == scenario::holder::BoardPoseSource::Encoders {
            obs.surface = *h.known();
        }
    }
}

/// The height (m) of the motion's relief at the pad's centre, from the true tool and
/// surface poses in `obs` (before any sensor model has seen them).
fn relief_under_pad(motion: &scenario::rig::SurfaceMotion, obs: &Observation) -> f64 {
    if motion.relief == scenario::rig::Relief::None {
        return 0.0;
    }
    let tcp = nalgebra::Point3::from(obs.tcp.translation.vector);
    let p = obs.surface.pose.inverse_transform_point(&tcp);
    motion.relief.height(p.x, p.y)
}

/// Resets the world for an execution and observes it. Returns the surface pose seen during
/// training when the controller does not perceive the surface.
fn start_execution(
    sim: &mut Simulation,
    plan: &EpisodePlan<'_>,
    hw: &mut Hardware,
    obs: &mut Observation,
) -> Option<nalgebra::Isometry3<f64>> {
    let s = &plan.surface;
    sim.reset();
    if let Some(h) = &plan.holder {
        if hw.holder.is_none() {
            let duration = plan.ticks_per_execution as f64 * sim.control_dt();
            let resolution = plan.sensing.encoders.resolution_rad;
            hw.holder = holder::HolderDriver::new(sim, h, duration, resolution);
        }
    }
    if let Some(h) = &mut hw.holder {
        h.start_execution(sim);
    }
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
    sim.place_surface(s.trained_tilt_rad, 0.0);
    sim.observe(obs);
    let trained_pose = match plan.world {
        Some(w) if w.believed_pose_from_tracker => hw.sensors.glance(&obs.surface.pose),
        _ => obs.surface.pose,
    };
    let rig = s.motion.at(0.0, hw.motion_phase);
    sim.place_surface(rig.tilt_rad, rig.shift_m);
    sim.observe(obs);
    if s.motion.relief != scenario::rig::Relief::None {
        sim.place_surface(rig.tilt_rad, rig.shift_m + relief_under_pad(&s.motion, obs));
        sim.observe(obs);
    }
    // The motors hold the arm against gravity until the first command arrives.
    hw.bus.start_execution(&obs.bias);
    hw.sensors.start_execution(obs);
    hw.sensors.measure(obs);
    known_board(hw, obs);
    (!s.perceived).then_some(trained_pose)
}

/// The sequential control loop over the ticks `ticks` of an execution, or up to a stop
/// (recorded in `l.episode.stopped`).
fn run_ticks<C: Controller + ?Sized + Send, P: Probe, S: RecordSink + Send>(
    sim: &mut Simulation,
    controller: &mut C,
    plan: &EpisodePlan<'_>,
    l: &mut Loop<'_, '_>,
    ticks: std::ops::Range<usize>,
    (probe, sink): (&mut P, &mut S),
) {
    let dt = sim.control_dt();
    for tick in ticks {
        l.observe(sim, plan, tick as f64 * dt);
        probe.phase_ended(Phase::Observe);
        let truth = l.truth(sim);
        probe.phase_ended(Phase::Record);
        controller.tick(l.obs, l.command);
        probe.phase_ended(Phase::Controller);
        let clipped = sim.apply_torques(&l.hw.bus.send(&l.command.torques));
        probe.phase_ended(Phase::Torques);
        let telemetry = controller.telemetry();
        sink.record(&TickRecord::new(
            l.execution as u32,
            l.obs,
            &truth,
            telemetry,
            plan.force_target,
            clipped,
        ));
        if !l.tick_ended(sim, plan, &truth, telemetry) {
            return;
        }
        probe.phase_ended(Phase::Record);
        // Only the controls that are stepped: a tick stopped above never reaches here.
        probe.controls_written(sim);
        let advanced = sim.advance();
        probe.phase_ended(Phase::Physics);
        if !l.stepped(sim, advanced) {
            return;
        }
    }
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
) -> Option<StopReason> {
    if let Some((toucher, surface)) = truth.collision {
        return Some(StopReason::Collision {
            toucher: sim.geom_name(toucher),
            surface: sim.geom_name(surface),
            time_s: time,
            execution,
        });
    }
    let force = telemetry.normal_force_filtered;
    plan.force_limit
        .filter(|&l| force > l)
        .map(|limit_n| StopReason::ForceLimit {
            limit_n,
            force_n: force,
            time_s: time,
            execution,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;
    use Pipelining::{Alternating, Pipelined, Sequential};

    /// Times stretch after stretch at `seq_ns` and `pipe_ns` per tick, and returns the
    /// modes chosen.
    fn choices(allowed: bool, seq_ns: u64, pipe_ns: u64, stretches: usize) -> Vec<Pipelining> {
        let mut c = Chooser::new(if allowed { Pipelined } else { Sequential });
        (0..stretches)
            .map(|_| {
                let (mode, ticks) = c.next();
                let ns = if mode == Pipelined { pipe_ns } else { seq_ns };
                let ticks = ticks.min(RUN_TICKS);
                c.timed(mode, ticks, Duration::from_nanos(ns * ticks as u64), None);
                mode
            })
            .collect()
    }

    /// Not allowed: sequential throughout. Allowed: a pipelined stretch and a sequential
    /// trial, then the faster, with a trial of the slower after `RUNS_PER_TRIAL`
    /// stretches, the gap doubling while the trials confirm the choice; the pipelined loop
    /// must beat the sequential by the margin.
    #[test]
    fn the_chooser_runs_the_faster_loop_and_times_the_other_now_and_then() {
        assert!(choices(false, 10, 1, 5).iter().all(|&m| m == Sequential));
        let n = 2 + 8 + 1 + 16 + 1 + 32 + 1 + 64 + 1 + 64 + 1;
        let fast_pipe = choices(true, 36_000, 25_000, n);
        assert_eq!(&fast_pipe[..2], &[Sequential, Pipelined]);
        let trials: Vec<usize> = (2..n).filter(|&i| fast_pipe[i] == Sequential).collect();
        let r = RUNS_PER_TRIAL;
        let gaps = [r, 2 * r, 4 * r, MAX_RUNS_PER_TRIAL, MAX_RUNS_PER_TRIAL];
        let expected: Vec<usize> = gaps
            .iter()
            .scan(1, |at, gap| {
                *at += gap + 1;
                Some(*at)
            })
            .collect();
        assert_eq!(trials, expected);
        let loaded = choices(true, 36_000, 35_000, 20);
        let pipelined = loaded[2..].iter().filter(|&&m| m == Pipelined).count();
        assert_eq!(pipelined, 1, "only the trials: {loaded:?}");
    }

    /// A thread that waits for a core runs sequentially, with no trials, until the wait
    /// ends; then the timings choose again.
    #[test]
    fn a_contended_machine_runs_sequentially_until_the_wait_ends() {
        let mut c = Chooser::new(Pipelined);
        let mut modes = Vec::new();
        for i in 0..40 {
            let (mode, ticks) = c.next();
            let ticks = ticks.min(RUN_TICKS);
            let ns = if mode == Pipelined { 20_000 } else { 36_000 };
            let wall = Duration::from_nanos(ns * ticks as u64);
            // A third of the time waiting for a core in stretches 5..25.
            let waited = if (5..25).contains(&i) {
                wall / 3
            } else {
                wall / 100
            };
            c.timed(mode, ticks, wall, Some(waited));
            modes.push(mode);
        }
        assert!(modes[6..=25].iter().all(|&m| m == Sequential), "{modes:?}");
        assert_eq!(modes[26], Pipelined, "{modes:?}");
    }

    /// Alternating: pipelined and sequential in turn from the first stretch, whatever the
    /// timings say.
    #[test]
    fn alternating_takes_turns_whatever_the_timings() {
        let mut c = Chooser::new(Alternating);
        let modes: Vec<Pipelining> = (0..6)
            .map(|_| {
                let (mode, ticks) = c.next();
                assert_eq!(ticks, RUN_TICKS);
                c.timed(
                    mode,
                    ticks,
                    Duration::from_secs(if mode == Pipelined { 9 } else { 1 }),
                    None,
                );
                mode
            })
            .collect();
        assert_eq!(modes, [Pipelined, Sequential].repeat(3));
    }

    /// A change of choice sets the gap back: the load came or went.
    #[test]
    fn a_change_of_choice_sets_the_gap_back() {
        let mut c = Chooser::new(Pipelined);
        let mut modes = Vec::new();
        for i in 0..60 {
            let (mode, ticks) = c.next();
            // The pipelined loop is fast for the first 30 stretches, then slow (load).
            let ns = match (mode, i < 30) {
                (Pipelined, true) => 20_000,
                (Pipelined, false) => 80_000,
                (Sequential | Alternating, _) => 36_000,
            };
            let ticks = ticks.min(RUN_TICKS);
            c.timed(mode, ticks, Duration::from_nanos(ns * ticks as u64), None);
            modes.push(mode);
        }
        // Load arrives in a run stretch: the next stretch is sequential at once, and the
        // pipelined loop is tried again after RUNS_PER_TRIAL stretches, then twice that.
        assert_eq!(&modes[30..32], &[Pipelined, Sequential], "{modes:?}");
        let trials: Vec<usize> = (31..60).filter(|&i| modes[i] == Pipelined).collect();
        let first = 31 + RUNS_PER_TRIAL;
        assert_eq!(
            trials,
            vec![first, first + 2 * RUNS_PER_TRIAL + 1],
            "{modes:?}"
        );
    }
}
