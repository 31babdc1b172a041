//! Issue 30: every piece of state has a stated lifetime (ARCHITECTURE.md, "State and its
//! lifetime"). What lives for an execution starts again with it; what lives for the run
//! (the drawn world, bias and drift, what a method learned) is meant to carry.
//!
//! - The world (MuJoCo's integration state: time, joints, velocities, actuators, the
//!   solver's warm start) is the same at the start of every execution of a randomised run.
//! - A method that learns nothing, in an ideal world that does not move, runs the same
//!   execution every time, to the bit, tick by tick: no state of the world, the sensors,
//!   the driver or the controller leaks from one execution into the next. A method that
//!   learns does not (the check can tell).

use control_loop::Simulation;
use harness::episode::{Pipelining, Probe};
use harness::runner;
use nalgebra::Point3;

/// Per execution: MuJoCo's integration state at its start, and the true normal force on
/// the pad at every tick.
#[derive(Default)]
struct Executions {
    start: Vec<Box<[f64]>>,
    force: Vec<Vec<f64>>,
}

impl Probe for Executions {
    fn execution_started(&mut self, sim: &Simulation) {
        self.start.push(sim.integration_state());
        self.force.push(Vec::new());
    }

    fn controls_written(&mut self, sim: &Simulation) {
        if let Some(e) = self.force.last_mut() {
            e.push(sim.contact_truth(Point3::origin()).normal_force);
        }
    }
}

fn run(name: &str, set: &[&str]) -> Executions {
    let overrides: Vec<_> = set
        .iter()
        .map(|s| scenario::parse_set(s).unwrap())
        .collect();
    let ls = scenario::load_with_overrides(&scenario::resolve(name), &overrides).unwrap();
    let mut probe = Executions::default();
    let out = runner::run_probed(&ls, Pipelining::Sequential, None, &mut probe, &mut ()).unwrap();
    assert!(
        out.summary.stopped.is_none(),
        "{name} {set:?}: {:?}",
        out.summary.stopped
    );
    probe
}

/// In randomised worlds (posture offset, masses, friction, joint friction drawn per run),
/// every execution starts from the integration state the first one started from.
#[test]
fn every_execution_starts_from_the_same_world() {
    for seed in [1, 2, 3] {
        let r = run(
            "wipe_incline_10deg_unknown",
            &[
                "randomize.preset=\"standard\"",
                &format!("sensing.seed={seed}"),
                "wiping.executions=3",
                "wiping.periods=3",
            ],
        );
        assert_eq!(r.start.len(), 3);
        for (e, s) in r.start.iter().enumerate().skip(1) {
            assert_eq!(
                s,
                &r.start[0],
                "seed {seed}: execution {} starts elsewhere",
                e + 1
            );
        }
    }
}

/// The methods that carry nothing from one execution to the next (see
/// `controllers::wiping::Method`) repeat their first execution exactly in an ideal, still
/// world; the paper's method, which learns, does not, nor `fixed_offset`, which starts
/// each execution with the pad tilted as the last one settled on.
#[test]
fn a_method_that_learns_nothing_repeats_its_execution_in_a_still_ideal_world() {
    let still = |method: &str| {
        run(
            "wipe_incline_10deg_unknown",
            &[
                &format!("wiping.method=\"{method}\""),
                "sensing.preset=\"ideal\"",
                "wiping.executions=3",
                "wiping.periods=3",
            ],
        )
    };
    for method in ["ccdmp", "impedance_pi", "world_dmp_force"] {
        let r = still(method);
        assert_eq!(r.force.len(), 3, "{method}");
        for (e, f) in r.force.iter().enumerate().skip(1) {
            let first = r.force[0].iter().zip(f).position(|(a, b)| a != b);
            assert!(
                first.is_none() && f.len() == r.force[0].len(),
                "{method}: execution {} parts from the first at tick {first:?}",
                e + 1
            );
        }
    }
    // What is meant to carry: the paper's coupling over the contact position (and the pad
    // alignment the last execution settled on), and `fixed_offset`'s alignment alone.
    for method in ["ccdmp_lwpr", "fixed_offset"] {
        let r = still(method);
        assert_ne!(r.force[1], r.force[0], "{method} carried nothing");
    }
}
