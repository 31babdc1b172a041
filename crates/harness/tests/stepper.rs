//! The stepper (`harness::episode::Stepper`, the loop a Gymnasium environment owns) is the
//! driver's sequential loop turned inside out: a controller ticked through it makes the
//! driver's records, bit for bit, over every execution of a randomised run with the
//! realistic sensing (noise, latency, the fieldbus delay, the tracker's occlusions).

use controllers::Controller;
use harness::episode::{Stepped, Stepper};
use harness::record::TickRecord;

fn ready(name: &str) -> harness::Ready {
    let sets = [
        "sensing.seed=4",
        "randomize.preset=\"standard\"",
        "wiping.executions=2",
        "wiping.periods=3",
    ];
    let overrides: Vec<_> = sets
        .iter()
        .map(|s| scenario::parse_set(s).unwrap())
        .collect();
    harness::Ready::load(name, &overrides).unwrap()
}

/// Every execution through the stepper, the controller's hooks where the driver calls them.
fn stepped(ready: &mut harness::Ready, controller: &mut dyn Controller) -> Vec<TickRecord> {
    let mut records = Vec::new();
    let executions = ready.task.executions;
    let (sim, plan) = ready.parts();
    let mut stepper = Stepper::new(sim, &plan);
    let mut command = controllers::Command::default();
    for execution in 0..executions {
        let obs = stepper.start_execution(sim, &plan, execution).clone();
        controller.reset(execution, &obs).unwrap();
        loop {
            let obs = stepper.observe(sim, &plan).clone();
            controller.tick(&obs, &mut command);
            match stepper.apply(sim, &plan, &command, controller.telemetry(), &mut records) {
                Stepped::Running => {}
                Stepped::Ended => break,
                Stepped::Stopped(why) => panic!("stopped: {why:?}"),
            }
        }
        controller.end_execution().unwrap();
    }
    records
}

#[test]
fn a_controller_stepped_from_outside_makes_the_drivers_records_bit_for_bit() {
    // A learning method (its learning hook between executions matters) on a surface the
    // tracker follows (its occlusions and latency matter).
    for name in ["wipe_rotating", "wipe_incline_10deg_unknown"] {
        let mut a = ready(name);
        let mut built = a.scenario_controller().unwrap();
        a.task = built.plan;
        let mut driven: Vec<TickRecord> = Vec::new();
        a.run(&mut built.controller, &mut driven).unwrap();

        let mut b = ready(name);
        let mut built = b.scenario_controller().unwrap();
        b.task = built.plan;
        let from_outside = stepped(&mut b, &mut built.controller);
        assert_eq!(driven.len(), from_outside.len(), "{name}");
        assert!(driven.len() > 1000, "{name}: {} ticks", driven.len());
        // Debug prints every float exactly (the shortest text that reads back to the same
        // bits), and NaN equal to NaN, which `==` does not.
        let first_difference = driven
            .iter()
            .zip(&from_outside)
            .position(|(x, y)| format!("{x:?}") != format!("{y:?}"));
        assert_eq!(first_difference, None, "{name}");
    }
}
