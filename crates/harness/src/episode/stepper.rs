//! The driver's sequential loop turned inside out, for a caller that owns the loop (a
//! Gymnasium environment, a policy that is not a [`Controller`](controllers::Controller)):
//! [`Stepper::start_execution`] resets the world as the driver does, then each tick
//! [`Stepper::observe`] and [`Stepper::apply`] do what the driver does before and after
//! its `controller.tick`, in the same order, on the same sensor models, fieldbus and
//! safety checks. A controller ticked through it makes the records the driver makes,
//! bit for bit (`harness/tests/stepper.rs`).

use control_loop::{CommandDelay, ContactTruth, Observation, Sensors, Simulation};
use controllers::{Command, Telemetry};
use nalgebra::{Isometry3, Point3};

use super::{start_execution, Episode, EpisodePlan, Hardware, Loop, MotionPhase, StopReason};
use crate::record::{RecordSink, TickRecord};

/// Where a [`Stepper`] stands after [`Stepper::apply`].
#[derive(Debug, Clone, PartialEq)]
pub enum Stepped {
    /// The execution goes on: [`Stepper::observe`] gives the next tick.
    Running,
    /// The execution ran its ticks to the end.
    Ended,
    /// The safety layer or the physics stopped it ([`StopReason`]).
    Stopped(StopReason),
}

/// One episode's hardware and loop state between the caller's ticks (see the module).
pub struct Stepper {
    hw: Hardware,
    obs: Observation,
    execution: usize,
    tick: usize,
    ticks_per_execution: usize,
    /// The pose seen while the motion was trained, for an unperceived surface.
    trained: Option<Isometry3<f64>>,
    /// The present tick's ground truth (for the record and the metrics, never the
    /// controller).
    truth: Option<ContactTruth>,
    last_point: Point3<f64>,
    episode: Episode,
}

impl Stepper {
    /// The hardware of `plan` on `sim` (sensors seeded as the driver seeds them), before
    /// any execution.
    pub fn new(sim: &Simulation, plan: &EpisodePlan<'_>) -> Stepper {
        Stepper {
            hw: Hardware {
                sensors: Sensors::new(*plan.sensing, sim.control_dt()),
                bus: CommandDelay::new(plan.sensing.command_delay_ticks),
                motion_phase: MotionPhase::default(),
                holder: None,
            },
            obs: Observation::default(),
            execution: 0,
            tick: 0,
            ticks_per_execution: plan.ticks_per_execution,
            trained: None,
            truth: None,
            last_point: Point3::origin(),
            episode: Episode::none_yet(),
        }
    }

    /// Resets the world for execution `execution` as the driver does and returns the
    /// observation a controller's `reset` gets. Executions follow each other as in the
    /// driver (the sensors' streams go on from the last one).
    pub fn start_execution(
        &mut self,
        sim: &mut Simulation,
        plan: &EpisodePlan<'_>,
        execution: usize,
    ) -> &Observation {
        self.hw.motion_phase = plan
            .world
            .map_or(MotionPhase::default(), |w| w.motion_phase(execution));
        self.trained = start_execution(sim, plan, &mut self.hw, &mut self.obs);
        perceiver(self.trained)(&mut self.obs);
        self.execution = execution;
        self.tick = 0;
        self.truth = None;
        self.last_point = Point3::origin();
        self.episode.stopped = None;
        &self.obs
    }

    /// `f` on the driver's loop state over this stepper's parts.
    fn with_loop<R>(&mut self, f: impl FnOnce(&mut Loop<'_, '_>) -> R) -> R {
        let perceive = perceiver(self.trained);
        let mut unused = Command::default();
        let mut l = Loop {
            execution: self.execution,
            hw: &mut self.hw,
            obs: &mut self.obs,
            command: &mut unused,
            perceive: &perceive,
            episode: &mut self.episode,
            progress: None,
            last_point: self.last_point,
        };
        f(&mut l)
    }

    /// The start of the present tick: the rig moved, the robot observed through the sensor
    /// models and the perception model, and the ground truth taken. Returns what the
    /// controller sees this tick.
    pub fn observe(&mut self, sim: &mut Simulation, plan: &EpisodePlan<'_>) -> &Observation {
        let t = self.tick as f64 * sim.control_dt();
        let truth = self.with_loop(|l| {
            l.observe(sim, plan, t);
            let truth = l.truth(sim);
            (truth, l.last_point)
        });
        self.last_point = truth.1;
        self.truth = Some(truth.0);
        &self.obs
    }

    /// The present tick's ground truth ([`Stepper::observe`] took it): for rewards and
    /// metrics, never for a policy.
    pub fn truth(&self) -> Option<&ContactTruth> {
        self.truth.as_ref()
    }

    /// The observation of the present tick.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// The execution now running (0-based) and its control tick.
    pub fn position(&self) -> (usize, usize) {
        (self.execution, self.tick)
    }

    /// The end of the present tick: `command` sent over the fieldbus and applied, the tick
    /// recorded to `sink` with `telemetry` (the controller's, or the caller's for a policy
    /// without one: the safety layer reads its filtered force), the safety checks, and the
    /// physics advanced. Panics when the tick was not observed first.
    pub fn apply<S: RecordSink>(
        &mut self,
        sim: &mut Simulation,
        plan: &EpisodePlan<'_>,
        command: &Command,
        telemetry: &Telemetry,
        sink: &mut S,
    ) -> Stepped {
        let truth = self
            .truth
            .take()
            .expect("Stepper::apply follows Stepper::observe");
        let clipped = sim.apply_torques(&self.hw.bus.send(&command.torques));
        sink.record(&TickRecord::new(
            self.execution as u32,
            &self.obs,
            &truth,
            telemetry,
            plan.force_target,
            clipped,
        ));
        let go_on = self.with_loop(|l| {
            l.tick_ended(sim, plan, &truth, telemetry) && {
                let advanced = sim.advance();
                l.stepped(sim, advanced)
            }
        });
        self.tick += 1;
        if !go_on {
            let reason = self.episode.stopped.clone().expect("a stop has a reason");
            return Stepped::Stopped(reason);
        }
        if self.tick >= self.ticks_per_execution {
            Stepped::Ended
        } else {
            Stepped::Running
        }
    }
}

/// The driver's perception model: an unperceived surface stays at the pose `trained` seen
/// while the motion was trained.
pub(super) fn perceiver(trained: Option<Isometry3<f64>>) -> impl Fn(&mut Observation) {
    move |obs: &mut Observation| {
        if let Some(pose) = trained {
            obs.surface = controllers::SurfaceEstimate::at_rest(pose, 0.0);
        }
    }
}
