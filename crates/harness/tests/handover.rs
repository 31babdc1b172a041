//! The hand-over (`scenarios/handover_*.toml`, `controllers::handover`): on a still hand
//! the CC-DMP's reach in the hand's frame and the world-frame DMP are the same movement
//! (a DMP is equivariant under a rigid change of frame, eq. 3 with a leader at rest), and
//! every method meets the hand.

use harness::record::TickRecord;

fn ready(name: &str, sets: &[&str]) -> harness::Ready {
    let overrides: Vec<_> = sets
        .iter()
        .map(|s| scenario::parse_set(s).unwrap())
        .collect();
    harness::Ready::load(name, &overrides).unwrap()
}

/// One execution of `method` on `handover_moving` with `sets`: the records and the summary.
fn reach(method: &str, sets: &[&str]) -> (Vec<TickRecord>, harness::metrics::Summary) {
    let method_set = format!("handover.method=\"{method}\"");
    let mut all = vec!["handover.executions=1", method_set.as_str()];
    all.extend_from_slice(sets);
    let mut ready = ready("handover_moving", &all);
    let mut built = ready.scenario_controller().unwrap();
    ready.task = built.plan;
    let mut records: Vec<TickRecord> = Vec::new();
    let run = ready.run(&mut built.controller, &mut records).unwrap();
    assert!(run.stopped.is_none(), "{method}: {:?}", run.stopped);
    (records, run.summary)
}

const STILL: &[&str] = &[
    "holder.sway_amplitude_deg=0.0",
    "holder.shift_m=0.0",
    "sensing.preset=\"ideal\"",
];

#[test]
fn on_a_still_hand_the_reach_in_the_hands_frame_is_the_world_frames() {
    let (a, sa) = reach("ccdmp", STILL);
    let (b, sb) = reach("dmp_goal_switching", STILL);
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            let dx = x.tool_world_x - y.tool_world_x;
            let dy = x.tool_world_y - y.tool_world_y;
            let dz = x.tool_world_z - y.tool_world_z;
            (dx * dx + dy * dy + dz * dz).sqrt()
        })
        .fold(0.0, f64::max);
    // The hand is held by an impedance, so it is still to the holding arm's lag alone
    // (micrometres): the two reaches part by no more than 0.1 mm.
    assert!(worst < 1e-4, "the two reaches part by {worst} m");
    for s in [&sa, &sb] {
        assert_eq!(s.handover_met_fraction, 1.0);
        assert!(
            s.handover_position_error_mm < 5.0,
            "{}",
            s.handover_position_error_mm
        );
        assert_eq!(s.force_max, 0.0, "the reach touches nothing");
    }
}

#[test]
fn every_method_meets_the_moving_hand_to_the_trackers_calibration_error() {
    for seed in [1, 3] {
        let seed_set = format!("sensing.seed={seed}");
        let sets = ["randomize.preset=\"standard\"", seed_set.as_str()];
        let world = ready("handover_moving", &sets).scenario.world.unwrap();
        let (mm, deg) = (world.tracker.0.unwrap(), world.tracker.1.unwrap());
        // The tracker sees the hand off by its calibration error (a translation of `mm`
        // and a rotation of `deg` about the world's origin, the hand about 0.8 m from it);
        // each reach meets the hand it sees to within its lag behind the moving hand: at
        // the hand's peak speed (the 6 cm minimum-jerk shift in 2.5 s: 1.875 x 2.4 cm/s),
        // the servo's v / k (5 1/s: 9 mm) is the largest, the DMPs' goal filter's τ_g v is
        // half that; 3 mm more for the arm's impedance.
        let v = 1.875 * 0.06 / 2.5;
        let bound = mm + 0.8 * deg.to_radians() * 1e3 + (v / 5.0 + 0.003) * 1e3;
        for method in ["ccdmp", "dmp_goal_switching", "cartesian_tracker"] {
            let (_, s) = reach(method, &sets);
            let e = s.handover_position_error_mm;
            assert!(
                e < bound,
                "{method}, seed {seed}: {e} mm (bound {bound} mm)"
            );
            assert_eq!(s.force_max, 0.0, "{method}: the reach touches nothing");
        }
    }
}
