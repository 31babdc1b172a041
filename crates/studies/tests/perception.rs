//! The surface a tracker-following controller perceives stays near the truth in every
//! execution of a moving-surface run, in randomised worlds (occlusions, calibration error,
//! a phase per execution), and under the report's sensing stress.
//!
//! A controller that holds the arm still records what it perceives each tick; a probe
//! records MuJoCo's true surface pose at the same tick. The perceived pose is the truth
//! as it was at most one blackout ago, moved by the calibration error and one sample's
//! noise, so at every tick of every execution:
//!
//! - the angle between the perceived and the true normal is at most the drawn calibration
//!   angle, plus 5 standard deviations of the orientation noise on each of three axes, plus
//!   the largest turn of the true normal over the blackout window;
//! - the distance between the perceived and the true origin is at most the drawn
//!   calibration offset and the calibration angle's lever arm at the surface, plus 5
//!   standard deviations of the position noise on each axis, plus the true origin's largest
//!   move over the window.
//!
//! The window is the tracker's latency, one sample period and two occlusions of the
//! longest stated length, each with a control tick (a blackout is one occlusion, or two
//! when the first sample due after one draws the next: probability rate/100 Hz, at most
//! 0.2 %; three in a row about 4e-6, over the some 50 occlusions these seeds draw).

mod support;

use control_loop::Simulation;
use controllers::{Command, Controller, ControllerError, Observation, Telemetry};
use harness::episode::Probe;
use nalgebra::{Isometry3, Point3, Vector3};

/// Holds the arm where each execution starts and records the perceived surface pose each
/// tick.
#[derive(Default)]
struct Watcher {
    hold: controllers::JointVector,
    perceived: Vec<Vec<Isometry3<f64>>>,
    /// Ticks of a later execution (the second on) whose pose was more than 50 ms old: a
    /// blackout, which these runs must meet for the check to mean anything.
    later_blackout_ticks: usize,
    telemetry: Telemetry,
}

impl Controller for Watcher {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        self.hold = obs.q;
        self.perceived.push(Vec::new());
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        command.torques = support::hold_torques(obs, &self.hold);
        if self.perceived.len() >= 2 && obs.time - obs.surface.stamp > 0.05 {
            self.later_blackout_ticks += 1;
        }
        if let Some(e) = self.perceived.last_mut() {
            e.push(obs.surface.pose);
        }
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}

/// The true surface pose at each tick, per execution.
#[derive(Default)]
struct Truth {
    poses: Vec<Vec<Isometry3<f64>>>,
}

impl Probe for Truth {
    fn execution_started(&mut self, _sim: &Simulation) {
        self.poses.push(Vec::new());
    }

    fn controls_written(&mut self, sim: &Simulation) {
        if let Some(e) = self.poses.last_mut() {
            e.push(sim.contact_truth(Point3::origin()).surface_pose);
        }
    }
}

fn normal(p: &Isometry3<f64>) -> Vector3<f64> {
    p.rotation * Vector3::z()
}

/// Runs `name` in world `seed` with the overrides `stress` (4 executions of 8 s, the arm held still) and checks every
/// tick of every execution. Returns the executions checked and the blackout ticks of the
/// later executions.
fn check(name: &str, seed: u64, stress: &[&str]) -> (usize, usize) {
    let file = scenario::resolve(name);
    let mut ready = support::in_world(&file, seed, stress, 4, |dt| (8.0 / dt) as usize);
    let (robot, p) = (ready.robot, ready.scenario.scenario.sensing.perception);
    let (mut watcher, mut truth) = (Watcher::default(), Truth::default());
    let run = ready
        .run_probed(&mut watcher, None, &mut truth, &mut ())
        .unwrap();
    assert!(run.stopped.is_none(), "{name} {seed}: {:?}", run.stopped);
    assert_eq!(watcher.perceived.len(), 4, "{name} {seed}");
    assert_eq!(truth.poses.len(), 4, "{name} {seed}");

    let dt = robot.control_dt;
    let window_s =
        p.latency_ms * 1e-3 + 1.0 / p.rate_hz + 2.0 * (p.dropout_max_ms * 1e-3 + dt) + dt;
    let window = (window_s / dt).ceil() as usize;
    let noise_rad = 5.0 * 3f64.sqrt() * p.noise_deg.to_radians();
    let noise_m = 5.0 * 3f64.sqrt() * p.noise_mm * 1e-3;
    let cal_rad = p.bias_deg.to_radians();
    for (e, (seen, true_poses)) in watcher.perceived.iter().zip(&truth.poses).enumerate() {
        assert_eq!(seen.len(), true_poses.len(), "{name} {seed} execution {e}");
        for (k, (s, t)) in seen.iter().zip(true_poses).enumerate() {
            let past = &true_poses[k.saturating_sub(window)..=k];
            let turned = past
                .iter()
                .map(|q| normal(q).angle(&normal(t)))
                .fold(0.0, f64::max);
            let moved = past
                .iter()
                .map(|q| (q.translation.vector - t.translation.vector).norm())
                .fold(0.0, f64::max);
            let lever = t.translation.vector.norm() + moved;
            let angle = normal(s).angle(&normal(t));
            let distance = (s.translation.vector - t.translation.vector).norm();
            let what = format!(
                "{name}, world {seed}, execution {}, t {:.3} s",
                e + 1,
                k as f64 * dt
            );
            let most_angle = cal_rad + noise_rad + turned;
            assert!(
                angle <= most_angle,
                "{what}: the perceived normal is {:.3} deg off (at most {:.3})",
                angle.to_degrees(),
                most_angle.to_degrees()
            );
            let most_distance = p.bias_mm * 1e-3 + cal_rad * lever + noise_m + moved;
            assert!(
                distance <= most_distance,
                "{what}: the perceived surface is {:.2} mm off (at most {:.2})",
                distance * 1e3,
                most_distance * 1e3
            );
        }
    }
    (watcher.perceived.len(), watcher.later_blackout_ticks)
}

#[test]
fn a_tracked_moving_surface_is_seen_near_the_truth_in_every_execution() {
    let (mut executions, mut blackouts) = (0, 0);
    for name in ["wipe_rotating", "wipe_translating"] {
        for seed in 1..=4 {
            let (e, b) = check(name, seed, &[]);
            executions += e;
            blackouts += b;
        }
    }
    // The report's sensing stress: calibration error at the top of its range, an
    // occlusion every 5 s on average, five times the drift.
    let stress = studies::report_text::STRESSES
        .iter()
        .find(|s| s.suffix == "_sensing")
        .expect("the sensing stress stage");
    for name in ["wipe_rotating", "wipe_translating"] {
        for seed in 5..=6 {
            let (e, b) = check(name, seed, stress.sets);
            executions += e;
            blackouts += b;
        }
    }
    assert_eq!(executions, 48);
    // Occlusions of 100-300 ms at up to 0.2 Hz over 12 x 24 s of later executions: some
    // hundreds of ticks at least (a blackout of 100 ms is 50 ticks past 50 ms).
    assert!(
        blackouts >= 100,
        "{blackouts} blackout ticks in later executions"
    );
}
