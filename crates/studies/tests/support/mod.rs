//! What the world tests share: a scenario in one world of the standard preset, made ready
//! through the public door, and the hold that keeps the arm where each execution starts.

use controllers::{JointVector, Observation};
use scenario::task::TaskPlan;

/// `file` in world `seed` of the standard preset (its sensing seed too), `sets` applied,
/// ready to run `executions` of `ticks` control ticks each with no force limit.
pub fn in_world(
    file: &std::path::Path,
    seed: u64,
    sets: &[&str],
    executions: usize,
    ticks: impl FnOnce(f64) -> usize,
) -> harness::Ready {
    let mut overrides = vec![
        scenario::parse_set("randomize.preset=\"standard\"").unwrap(),
        scenario::parse_set(&format!("sensing.seed={seed}")).unwrap(),
    ];
    overrides.extend(sets.iter().map(|s| scenario::parse_set(s).unwrap()));
    let ls = scenario::load_with_overrides(file, &overrides).unwrap();
    let mut ready = harness::Ready::new(ls).unwrap();
    ready.task = TaskPlan {
        executions,
        ticks_per_execution: ticks(ready.robot.control_dt),
        force_target_n: 5.0,
        force_limit_n: None,
        periodic: false,
    };
    ready
}

/// The torques that hold the arm at `at` (gravity and Coriolis terms plus a stiff joint
/// PD), as the lead-in does while it tares.
pub fn hold_torques(obs: &Observation, at: &JointVector) -> JointVector {
    obs.bias + (at - obs.q) * 200.0 - obs.dq * 20.0
}
