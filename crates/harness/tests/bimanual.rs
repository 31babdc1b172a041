//! The two-arm task (`scenarios/wipe_bimanual*.toml`, `models/bimanual_scene.xml`): the
//! second arm is the same robot file, the board sits in its grip, yields under the pad by
//! the force over the holding arm's stiffness, and is known to the wiping arm from the
//! holding arm's encoders off by the stated calibration error alone.

use control_loop::{HolderState, Rates, Simulation};
use harness::episode::{Stepped, Stepper};
use harness::record::TickRecord;

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Two executions of three periods: the first execution and one that starts again.
const SHORT: &[&str] = &["wiping.executions=2", "wiping.periods=3"];

fn ready(name: &str, sets: &[&str]) -> harness::Ready {
    let overrides: Vec<_> = sets
        .iter()
        .map(|s| scenario::parse_set(s).unwrap())
        .collect();
    harness::Ready::load(name, &overrides).unwrap()
}

#[test]
fn the_second_arm_is_the_same_robot_file_and_the_board_starts_in_its_grip() {
    let rates = Rates {
        physics_hz: 1000.0,
        control_hz: 1000.0,
    };
    let mut two = Simulation::load(&root().join("models/bimanual_scene.xml"), rates).unwrap();
    let one = Simulation::load(&root().join("models/wiping_scene.xml"), rates).unwrap();
    assert!(one.ids().holder.is_none() && one.ids().rig.is_some());
    let h = two
        .ids()
        .holder
        .expect("the two-arm scene has a holding arm");
    assert!(two.ids().rig.is_none());
    // The same arm: the wiping arm's and the holding arm's joints have the same ranges.
    let model = two.scene().model();
    for i in 0..7 {
        let (a, b) = (two.ids().arm_qpos[i], h.arm_qpos[i]);
        let joint = |adr: usize| {
            (0..model.jnt_qposadr().len())
                .find(|&j| model.jnt_qposadr()[j] as usize == adr)
                .unwrap()
        };
        assert_eq!(model.jnt_range()[joint(a)], model.jnt_range()[joint(b)]);
    }
    // At home the board is where the grip holds it, at the wiping scenes' P.
    let mut s = HolderState::default();
    assert!(two.observe_holder(&mut s));
    let grip = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(h.grip[0], h.grip[1], h.grip[2]),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            h.grip[3], h.grip[4], h.grip[5], h.grip[6],
        )),
    );
    let truth = two.contact_truth(nalgebra::Point3::origin());
    let p = truth.surface_pose.translation.vector;
    assert!(
        (p - nalgebra::Vector3::new(0.55, 0.0, 0.55)).norm() < 1e-4,
        "{p}"
    );
    let tool_frame = s.tcp; // the holder's tcp; the grip is from its tool body
    assert!((tool_frame.translation.vector - p).norm() < 0.03);
    assert!(grip.translation.vector.z > 0.1);
}

/// Every execution of the scenario's method on `name`, stepped from outside (the driver's
/// loop), with the known board pose (the observation's), the true one (the stepper's
/// ground truth) and the record of every tick.
type Tick = (
    nalgebra::Isometry3<f64>,
    nalgebra::Isometry3<f64>,
    TickRecord,
);

fn run(name: &str, sets: &[&str]) -> (harness::Ready, Vec<Tick>) {
    let mut ready = ready(name, sets);
    let mut built = ready.scenario_controller().unwrap();
    ready.task = built.plan;
    let executions = ready.task.executions;
    let (sim, plan) = ready.parts();
    let mut stepper = Stepper::new(sim, &plan);
    let mut command = controllers::Command::default();
    let c = &mut built.controller;
    let mut out = Vec::new();
    for execution in 0..executions {
        let obs = stepper.start_execution(sim, &plan, execution).clone();
        c.reset(execution, &obs).unwrap();
        loop {
            let obs = stepper.observe(sim, &plan).clone();
            let truth = stepper.truth().unwrap().surface_pose;
            c.tick(&obs, &mut command);
            let mut one: Vec<TickRecord> = Vec::new();
            let go = stepper.apply(sim, &plan, &command, c.telemetry(), &mut one);
            out.push((obs.surface.pose, truth, one[0]));
            match go {
                Stepped::Running => {}
                Stepped::Ended => break,
                Stepped::Stopped(why) => panic!("stopped: {why:?}"),
            }
        }
        c.end_execution().unwrap();
    }
    (ready, out)
}

#[test]
fn the_held_board_yields_by_the_force_over_the_holding_arms_stiffness() {
    let (ready, ticks) = run("wipe_bimanual", SHORT);
    let h = ready.scenario.scenario.holder.as_ref().unwrap();
    let k = h.stiffness_n_per_m;
    // Before the pad touches, the holding arm follows its plan within its impedance's lag:
    // the plan starts at the sway's full rate (2 pi f A: the tool-centre point, 11.5 cm
    // from the board's frame, at about 1 cm/s) from rest, and a spring-damper follows a
    // ramp v at D/K v behind; 1.5 times that for the start's overshoot.
    let v = 2.0
        * std::f64::consts::PI
        * h.sway_frequency_hz
        * h.sway_amplitude_deg.to_radians()
        * 0.115;
    let lag_mm = 1.5 * h.damping_n_s_per_m / k * v * 1e3;
    // Every execution: the plan starts again at each (its DMP reset at the start).
    let free: Vec<f64> = ticks
        .iter()
        .filter(|(_, _, r)| r.t < 1.0)
        .map(|(_, _, r)| r.holder_deviation_mm)
        .collect();
    assert!(free.len() >= 2 * 999, "{} free ticks", free.len());
    let worst = free.iter().cloned().fold(0.0, f64::max);
    assert!(
        worst < lag_mm,
        "{worst} mm off the plan before contact (lag bound {lag_mm} mm)"
    );
    // Wiping, the board is pushed back along its normal by F/K (Hooke's law of the
    // holding arm's Cartesian stiffness), within 10 %: the rest is the arm's dynamic lag
    // and the pad's friction turning the board.
    let pressed: Vec<_> = ticks.iter().filter(|(_, _, r)| r.period >= 1).collect();
    assert!(pressed.len() > 2 * 5000);
    let mean = |f: &dyn Fn(&TickRecord) -> f64| {
        pressed.iter().map(|(_, _, r)| f(r)).sum::<f64>() / pressed.len() as f64
    };
    let yielded = mean(&|r| r.holder_normal_deviation_mm);
    let hooke = -mean(&|r| r.force_contact) / k * 1e3;
    assert!(hooke < -2.0, "{hooke} mm");
    assert!(
        (yielded - hooke).abs() < 0.1 * hooke.abs(),
        "yielded {yielded:.3} mm, F/K {hooke:.3} mm"
    );
}

#[test]
fn the_board_known_from_the_encoders_is_off_by_the_calibration_error_alone() {
    for seed in [1u64, 7] {
        let seed_set = format!("sensing.seed={seed}");
        let (ready, ticks) = run(
            "wipe_bimanual",
            &[
                "randomize.preset=\"standard\"",
                &seed_set,
                SHORT[0],
                SHORT[1],
            ],
        );
        let h = ready.scenario.scenario.holder.as_ref().unwrap();
        let world = ready.scenario.world.as_ref().map(|w| w.seed);
        let error = h.plan(world).calibration_error;
        // The error as stated: its translation's length and its rotation's angle.
        let mm = error.translation.vector.norm() * 1e3;
        assert!((mm - h.base_calibration_error_mm).abs() < 1e-9, "{mm} mm");
        let deg = error.rotation.angle().to_degrees();
        assert!(
            (deg - h.base_calibration_error_deg).abs() < 1e-9,
            "{deg} deg"
        );
        // Known = error x the true board, to the encoders' quantisation: at most half a
        // step at each of 7 joints through at most 1 m of arm, and the grip's compliance
        // (the weld, about 0.02 mm at 5 N), which the forward kinematics cannot see.
        let r = ready.scenario.scenario.sensing.encoders.resolution_rad;
        let bound = 7.0 * 0.5 * r * 1.0 + 5e-5;
        let mut worst: f64 = 0.0;
        for (known, true_pose, _) in &ticks {
            let expected = error * true_pose;
            worst = worst.max((known.translation.vector - expected.translation.vector).norm());
        }
        assert!(
            worst < bound,
            "seed {seed}: off by {worst} m beyond the calibration ({bound})"
        );
        assert!(worst > 0.0);
    }
}
