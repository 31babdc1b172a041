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

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::thread::Thread;

use control_loop::{ContactTruth, Observation, Simulation};
use controllers::{Command, Controller, Telemetry};
use nalgebra::Point3;

use super::{EpisodePlan, Loop, Phase, Probe};
use crate::record::{RecordSink, TickRecord};

/// Spins before a waiting thread parks (about 20 µs: longer than the gap between two
/// ticks' hand-offs when both threads have a core, so on a quiet machine neither parks).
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
/// the worker answers by setting `done` to `n`; each wakes the other after its store.
struct Handoff {
    slot: Mutex<Slot>,
    posted: AtomicU64,
    done: AtomicU64,
    quit: AtomicBool,
}

/// On drop (the loop's end, or an unwinding thread): tells the worker to quit, or wakes
/// the driver, so no thread parks forever waiting for one that has gone.
struct WakeOnDrop<'a> {
    quit: Option<&'a AtomicBool>,
    thread: Thread,
}

impl Drop for WakeOnDrop<'_> {
    fn drop(&mut self) {
        if let Some(q) = self.quit {
            q.store(true, Ordering::Release);
        }
        self.thread.unpark();
    }
}

/// Waits until `ready`: a bounded spin, then parked until woken (`unpark`; a spurious
/// wake-up checks again).
fn wait_until(ready: impl Fn() -> bool) {
    for _ in 0..SPINS {
        if ready() {
            return;
        }
        std::hint::spin_loop();
    }
    while !ready() {
        std::thread::park();
    }
}

/// As [`super::run_ticks`], pipelined: the ticks `ticks` of an execution, or up to a stop.
pub(super) fn run_ticks<C, P, S>(
    sim: &mut Simulation,
    controller: &mut C,
    plan: &EpisodePlan<'_>,
    l: &mut Loop<'_, '_>,
    ticks: Range<usize>,
    (probe, sink): (&mut P, &mut S),
) where
    C: Controller + ?Sized + Send,
    P: Probe,
    S: RecordSink + Send,
{
    let handoff = Handoff {
        slot: Mutex::new(Slot {
            obs: l.obs.clone(),
            truth: sim.contact_truth(Point3::origin()),
            clipped: 0,
            // The controller's command buffer carries over, as in the sequential loop.
            command: *l.command,
            telemetry: Telemetry::default(),
        }),
        posted: AtomicU64::new(0),
        done: AtomicU64::new(0),
        quit: AtomicBool::new(false),
    };
    let (h, execution, force_target) = (&handoff, l.execution, plan.force_target);
    let driver = std::thread::current();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            let wake = WakeOnDrop {
                quit: None,
                thread: driver,
            };
            let mut seen = 0;
            loop {
                wait_until(|| {
                    h.posted.load(Ordering::Acquire) > seen || h.quit.load(Ordering::Acquire)
                });
                if h.posted.load(Ordering::Acquire) == seen {
                    return;
                }
                seen += 1;
                let record = {
                    let mut slot = h
                        .slot
                        .lock()
                        .expect("the driver never panics holding the slot");
                    let s = &mut *slot;
                    controller.tick(&s.obs, &mut s.command);
                    s.telemetry = *controller.telemetry();
                    TickRecord::new(
                        execution as u32,
                        &s.obs,
                        &s.truth,
                        &s.telemetry,
                        force_target,
                        s.clipped,
                    )
                };
                // The command is ready: the driver goes on while the record is written
                // (before this thread waits for the next tick, so none is lost at a stop).
                h.done.store(seen, Ordering::Release);
                wake.thread.unpark();
                sink.record(&record);
            }
        });
        let _quit = WakeOnDrop {
            quit: Some(&h.quit),
            thread: worker.thread().clone(),
        };
        drive(sim, plan, l, ticks, h, (&worker, probe));
    });
}

/// The driver's side of [`run_execution`].
fn drive(
    sim: &mut Simulation,
    plan: &EpisodePlan<'_>,
    l: &mut Loop<'_, '_>,
    ticks: Range<usize>,
    h: &Handoff,
    (worker, probe): (&std::thread::ScopedJoinHandle<'_, ()>, &mut impl Probe),
) {
    let dt = sim.control_dt();
    for (n, tick) in ticks.enumerate() {
        let n = n as u64 + 1;
        l.observe(sim, plan, tick as f64 * dt);
        probe.phase_ended(Phase::Observe);
        let truth = l.truth(sim);
        let applied =
            l.hw.bus
                .applied_next()
                .expect("the pipeline runs only with a fieldbus delay");
        let clipped = sim.apply_torques(&applied);
        {
            let mut slot = h
                .slot
                .lock()
                .expect("the worker never panics holding the slot");
            slot.obs.clone_from(l.obs);
            slot.truth = truth;
            slot.clipped = clipped;
        }
        h.posted.store(n, Ordering::Release);
        worker.thread().unpark();
        probe.controls_written(sim);
        let advanced = sim.advance();
        probe.phase_ended(Phase::Physics);
        wait_until(|| h.done.load(Ordering::Acquire) == n || worker.is_finished());
        if h.done.load(Ordering::Acquire) != n {
            // The worker panicked: the scope's end passes the panic on.
            return;
        }
        let telemetry = {
            let slot = h
                .slot
                .lock()
                .expect("the worker never panics holding the slot");
            *l.command = slot.command;
            slot.telemetry
        };
        l.hw.bus.send(&l.command.torques);
        // The tick's physics has stepped already: counted before the checks (a stopped
        // tick is one step longer than in the sequential loop).
        let checked = l.tick_ended(sim, plan, &truth, &telemetry);
        if !(l.stepped(sim, advanced) && checked) {
            return;
        }
    }
}
