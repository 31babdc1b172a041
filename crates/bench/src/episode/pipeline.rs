//! The control loop of one execution with the controller's tick beside the physics step,
//! on two threads, as a robot's controller computes while the arm moves.
//!
//! With a fieldbus delay of at least one tick ([`CommandDelay`](control_loop::CommandDelay)),
//! the torques applied at tick `k` were computed at tick `k - d`, so the physics of tick
//! `k` does not wait for the controller's tick `k`: the driver hands the observation to a
//! worker thread (which ticks the controller, hands back the command, then records the
//! tick into the sink while the driver goes on), steps the physics with the torques
//! already on the bus, then takes the new command. Every operation
//! is the sequential loop's, on the same data in the same order per thread, so the records
//! are bit for bit the same (tested). One difference: a tick the safety checks stop has
//! had its physics stepped already (the stop comes one tick late, as on a robot), and the
//! run's `steps` count it.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use control_loop::{ContactTruth, Observation, Simulation};
use controllers::{Command, Controller, Telemetry};
use indicatif::ProgressBar;
use nalgebra::Point3;

use super::Episode;
use super::{observe_tick, stop_reason, EpisodePlan, Hardware, Phase, Probe};
use crate::record::{RecordSink, TickRecord};

/// Spins before a waiting thread yields the core (about 20 µs).
const SPINS: u32 = 4000;

/// What passes between the driver and the worker each tick.
struct Slot {
    obs: Observation,
    truth: ContactTruth,
    clipped: usize,
    command: Command,
    telemetry: Telemetry,
}

/// The slot and the tick counters: the driver posts tick `n` by setting `posted` to `n`,
/// the worker answers by setting `done` to `n`.
struct Handoff {
    slot: Mutex<Slot>,
    posted: AtomicU64,
    done: AtomicU64,
    quit: AtomicBool,
}

/// Tells the worker to quit when dropped: at the loop's end, and also if the driver
/// unwinds (else the scope would wait for a worker that waits for the driver).
struct QuitOnDrop<'a>(&'a AtomicBool);

impl Drop for QuitOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

fn wait_until(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < SPINS {
            std::hint::spin_loop();
            spins += 1;
        } else {
            std::thread::yield_now();
        }
    }
}

/// As [`super::run_execution`], pipelined. Returns false when it stopped early.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_execution<C, P, S>(
    sim: &mut Simulation,
    controller: &mut C,
    plan: &EpisodePlan<'_>,
    execution: usize,
    (hw, obs, command): (&mut Hardware, &mut Observation, &mut Command),
    perceive: &dyn Fn(&mut Observation),
    episode: &mut Episode,
    (progress, probe, sink): (Option<&ProgressBar>, &mut P, &mut S),
) -> bool
where
    C: Controller + ?Sized + Send,
    P: Probe,
    S: RecordSink + Send,
{
    let handoff = Handoff {
        slot: Mutex::new(Slot {
            obs: obs.clone(),
            truth: sim.contact_truth(Point3::origin()),
            clipped: 0,
            // The controller's command buffer carries over, as in the sequential loop.
            command: *command,
            telemetry: Telemetry::default(),
        }),
        posted: AtomicU64::new(0),
        done: AtomicU64::new(0),
        quit: AtomicBool::new(false),
    };
    let h = &handoff;
    let force_target = plan.force_target;
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            let mut seen = 0;
            loop {
                wait_until(|| {
                    h.posted.load(Ordering::Acquire) > seen || h.quit.load(Ordering::Acquire)
                });
                if h.posted.load(Ordering::Acquire) == seen {
                    return;
                }
                seen += 1;
                let mut slot = h
                    .slot
                    .lock()
                    .expect("the driver never panics holding the slot");
                let s = &mut *slot;
                controller.tick(&s.obs, &mut s.command);
                s.telemetry = *controller.telemetry();
                let record = TickRecord::new(
                    execution as u32,
                    &s.obs,
                    &s.truth,
                    &s.telemetry,
                    force_target,
                    s.clipped,
                );
                drop(slot);
                // The command is ready: the driver goes on while the record is written
                // (before this thread waits for the next tick, so none is lost at a stop).
                h.done.store(seen, Ordering::Release);
                sink.record(&record);
            }
        });
        let _quit = QuitOnDrop(&h.quit);
        let dt = sim.control_dt();
        let mut last_point = Point3::origin();
        let mut ran = true;
        for tick in 0..plan.ticks_per_execution {
            let n = tick as u64 + 1;
            observe_tick(sim, plan, (&mut *hw, &mut *obs), perceive, tick as f64 * dt);
            probe.phase_ended(Phase::Observe);
            let truth = sim.contact_truth(last_point);
            last_point = truth.point;
            let applied = hw
                .bus
                .applied_next()
                .expect("the pipeline runs only with a fieldbus delay");
            let clipped = sim.apply_torques(&applied);
            {
                let mut slot = h
                    .slot
                    .lock()
                    .expect("the worker never panics holding the slot");
                slot.obs.clone_from(obs);
                slot.truth = truth;
                slot.clipped = clipped;
            }
            h.posted.store(n, Ordering::Release);
            probe.controls_written(sim);
            let advanced = sim.advance();
            probe.phase_ended(Phase::Physics);
            wait_until(|| h.done.load(Ordering::Acquire) == n || worker.is_finished());
            if h.done.load(Ordering::Acquire) != n {
                // The worker panicked: the scope's end passes the panic on.
                ran = false;
                break;
            }
            let telemetry = {
                let slot = h
                    .slot
                    .lock()
                    .expect("the worker never panics holding the slot");
                *command = slot.command;
                slot.telemetry
            };
            hw.bus.send(&command.torques);
            episode.ticks += 1;
            if let Some(pb) = progress {
                pb.inc(1);
            }
            if let Some(reason) = stop_reason(sim, plan, execution, obs.time, &truth, &telemetry) {
                episode.stopped_reason = reason;
                episode.steps += (tick + 1) * sim.substeps();
                ran = false;
                break;
            }
            if let Err(e) = advanced {
                episode.stopped_reason = format!("{e} (execution {execution})");
                episode.steps += (tick + 1) * sim.substeps();
                ran = false;
                break;
            }
        }
        if ran {
            episode.steps += plan.ticks_per_execution * sim.substeps();
        }
        ran
    })
}
