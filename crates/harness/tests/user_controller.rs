//! How to benchmark your own controller: one file, the [`controllers::Controller`] trait,
//! the episode driver. The controller, `controllers::example::Circles`
//! (`crates/controllers/src/example.rs`), is deliberately simple: circles of 2 cm radius
//! on the perceived surface with a PI force loop along its normal (no DMP, no learning).
//! It runs on the shipped `wipe_flat` scene and is judged by MuJoCo's contact force like
//! every method; its Python twin (`crates/python/examples/circles.py`) computes the same
//! summary to the bit.

use controllers::example::{Circles, APPROACH_S, PERIOD_S};
use harness::record::TickRecord;

#[test]
fn a_users_controller_runs_through_the_driver_and_is_judged_by_contact_force() {
    // The shipped scene and its world, one execution of the approach and six circles.
    let mut ready = harness::Ready::load("wipe_flat", &[]).unwrap();
    let robot = ready.robot;
    ready.task.executions = 1;
    ready.task.ticks_per_execution = ((APPROACH_S + 6.0 * PERIOD_S) / robot.control_dt) as usize;
    ready.task.force_limit_n = Some(20.0);
    ready.method = "circles".into();
    let mut controller = Circles::new(robot, ready.task.force_target_n);
    let mut records: Vec<TickRecord> = Vec::new();
    let run = ready.run(&mut controller, &mut records).unwrap();
    let s = &run.summary;
    assert!(s.stopped.is_none(), "{:?}", s.stopped);
    assert_eq!(run.ticks, records.len());
    assert_eq!(s.method, "circles");
    println!(
        "circles + PI on wipe_flat: converged {:.3} N, path {:.2} mm",
        s.converged_rmse, s.surface_path_rmse_mm
    );
    // The contact force (MuJoCo's) over the last three periods is near the target, and the
    // pad traced the circle on the surface to within the impedance's lag.
    assert!(s.converged_rmse < 0.5, "{s:?}");
    assert!(
        s.force_final_mean > 4.5 && s.force_final_mean < 5.5,
        "{s:?}"
    );
    assert!(s.surface_path_rmse_mm < 5.0, "{s:?}");
}
