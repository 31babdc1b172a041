//! The leader's demonstrated DMP ([`cc_dmp::PoseDmp`]) and the virtual leader that runs it
//! ([`cc_dmp::DemonstratedLeader`]).

use std::f64::consts::TAU;

use cc_dmp::{DemonstratedLeader, PoseDmp, VirtualLeaderConfig};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

const DT: f64 = 0.001;

/// A board's demonstrated motion: a sway of 8 degrees at 0.1 Hz about y and a
/// minimum-jerk shift of 4 cm along y between 2 s and 8 s, over 16 s.
fn demonstrated(t: f64) -> Isometry3<f64> {
    let s = ((t - 2.0) / 6.0).clamp(0.0, 1.0);
    let shift = 0.04 * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5));
    let sway = 8f64.to_radians() * (TAU * 0.1 * t).sin();
    Isometry3::from_parts(
        Translation3::new(0.55, shift, 0.55),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), sway),
    )
}

fn plan() -> PoseDmp {
    let times: Vec<f64> = (0..=1600).map(|k| k as f64 * 0.01).collect();
    let poses: Vec<_> = times.iter().map(|&t| demonstrated(t)).collect();
    PoseDmp::from_poses(&times, &poses, 80).unwrap()
}

#[test]
fn the_leaders_dmp_reproduces_its_demonstration() {
    let mut dmp = plan();
    assert_eq!(dmp.duration(), 16.0);
    let (mut worst_p, mut worst_a) = (0.0f64, 0.0f64);
    for k in 1..=16_000 {
        let s = *dmp.step(DT);
        let d = demonstrated(k as f64 * DT);
        worst_p = worst_p.max((s.pose.translation.vector - d.translation.vector).norm());
        worst_a = worst_a.max(s.pose.rotation.angle_to(&d.rotation));
    }
    // Within 2 % of each motion's size (4 cm, 8 degrees): the demonstrated DMP is the
    // demonstration, not an approximation of it a follower would have to correct.
    assert!(worst_p < 0.02 * 0.04, "position off by {worst_p} m");
    assert!(
        worst_a < 0.02 * 8f64.to_radians(),
        "orientation off by {worst_a} rad"
    );
}

#[test]
fn perception_on_the_plan_leaves_the_plan_and_an_offset_is_taken_up() {
    let config = VirtualLeaderConfig::default();
    let mut reference = plan();
    let mut leader = DemonstratedLeader::new(plan(), config);
    for _ in 0..3000 {
        let p = *reference.step(DT);
        let s = *leader.step(DT, &p.pose, &p.linear_velocity, &p.angular_velocity);
        assert!((s.pose.translation.vector - p.pose.translation.vector).norm() < 1e-12);
        assert!((s.linear_velocity - p.linear_velocity).norm() < 1e-9);
        assert!(s.pose.rotation.angle_to(&p.pose.rotation) < 1e-12);
    }
    // A perceived pose 1 cm off the plan, along the plan's own z, from here on (the leader
    // pushed off its plan and held there): taken up with the attractor's time constant τ/√K = 0.1 s, the jump's
    // peak acceleration bounded by K/τ² × 1 cm = 1 m/s² over the plan's own.
    let offset = Vector3::new(0.0, 0.0, 0.01);
    let mut peak = 0.0f64;
    for k in 0..2000 {
        let p = *reference.step(DT);
        let perceived = p.pose * Translation3::from(offset);
        let arm = p.pose.rotation * offset;
        let velocity = p.linear_velocity + p.angular_velocity.cross(&arm);
        let s = *leader.step(DT, &perceived, &velocity, &p.angular_velocity);
        peak = peak.max((s.linear_acceleration - p.linear_acceleration).norm());
        if k == 1999 {
            let left = (s.pose.translation.vector - perceived.translation.vector).norm();
            assert!(left < 1e-6, "{left} m left after 2 s (20 time constants)");
        }
    }
    assert!(peak <= 1.0 + 1e-6, "peak acceleration {peak} m/s^2");
    assert!(peak > 0.5, "the correction did act ({peak} m/s^2)");
}

/// A leader that moves off its plan (the held board dragged by the pad's friction at the
/// wiping frequency: 1 mm along the plan's x and 0.5 degree about its z, at 0.5 Hz), seen
/// with its twist: the correction follows that motion as the critically damped attractor
/// with a goal velocity follows a sinusoid, with the closed-form steady amplitude
/// `A ω² / (ω² + ω_n²)` (ω_n = √K/τ = 10 rad/s: 0.09 of the motion), not the lag of an
/// attractor without one (`A ω √(ω² + 4ω_n²) / (ω² + ω_n²)`, 0.58 of it).
#[test]
fn a_leader_moving_off_its_plan_is_followed_with_the_attractors_closed_form_error() {
    let config = VirtualLeaderConfig::default();
    let mut reference = plan();
    let mut leader = DemonstratedLeader::new(plan(), config);
    let (a, phi, w) = (1e-3, 0.5f64.to_radians(), TAU * 0.5);
    let (mut worst_p, mut worst_a) = (0.0f64, 0.0f64);
    for k in 1..=10_000 {
        let t = k as f64 * DT;
        let p = *reference.step(DT);
        let offset = Vector3::new(a * (w * t).sin(), 0.0, 0.0);
        let offset_rate = Vector3::new(a * w * (w * t).cos(), 0.0, 0.0);
        let turn = Vector3::z() * phi * (w * t).sin();
        let turn_rate = Vector3::z() * phi * w * (w * t).cos();
        let relative = Isometry3::from_parts(
            Translation3::from(offset),
            UnitQuaternion::from_scaled_axis(turn),
        );
        let perceived = p.pose * relative;
        let arm = p.pose.rotation * offset;
        let velocity =
            p.linear_velocity + p.angular_velocity.cross(&arm) + p.pose.rotation * offset_rate;
        let angular_velocity = p.angular_velocity + p.pose.rotation * turn_rate;
        let s = *leader.step(DT, &perceived, &velocity, &angular_velocity);
        if t >= 6.0 {
            let d = s.pose.translation.vector - perceived.translation.vector;
            worst_p = worst_p.max(d.norm());
            worst_a = worst_a.max(s.pose.rotation.angle_to(&perceived.rotation));
        }
    }
    let ratio = w * w / (w * w + 100.0);
    for (worst, amplitude, what) in [(worst_p, a, "position"), (worst_a, phi, "angle")] {
        let expected = amplitude * ratio;
        assert!(
            (worst - expected).abs() < 0.1 * expected,
            "{what}: steady error {worst}, closed form {expected}"
        );
    }
}

/// A frame `e` moving and turning in a frame `p` that itself turns and translates: the
/// composed world state's velocities and accelerations are the finite differences of its
/// composed poses (rigid-body kinematics: eq. 3's transport and its orientation counterpart).
#[test]
fn a_frame_carried_by_a_turning_frame_has_the_composed_twist_and_acceleration() {
    use cc_dmp::leader::compose;
    use cc_dmp::LeaderState;
    // p turns at 0.7 rad/s about z and moves along (0.1 t, 0.15 t², 0); e sits at
    // (0.2 + 0.01 t, 0.05, 0.1) in p and turns at 0.4 rad/s about p's y.
    let world = |t: f64| {
        let wp = Vector3::new(0.0, 0.0, 0.7);
        let p = LeaderState {
            pose: Isometry3::from_parts(
                Translation3::new(0.1 * t, 0.15 * t * t, 0.0),
                UnitQuaternion::from_scaled_axis(wp * t),
            ),
            linear_velocity: Vector3::new(0.1, 0.3 * t, 0.0),
            angular_velocity: wp,
            linear_acceleration: Vector3::new(0.0, 0.3, 0.0),
            angular_acceleration: Vector3::zeros(),
        };
        let we = Vector3::new(0.0, 0.4, 0.0);
        let e = LeaderState {
            pose: Isometry3::from_parts(
                Translation3::new(0.2 + 0.01 * t, 0.05, 0.1),
                UnitQuaternion::from_scaled_axis(we * t),
            ),
            linear_velocity: Vector3::new(0.01, 0.0, 0.0),
            angular_velocity: we,
            linear_acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        };
        compose(&p, &e)
    };
    let (t, h) = (1.3, 1e-4);
    let (before, now, after) = (world(t - h), world(t), world(t + h));
    let x = |s: &LeaderState| s.pose.translation.vector;
    let v_fd = (x(&after) - x(&before)) / (2.0 * h);
    let a_fd = (x(&after) - 2.0 * x(&now) + x(&before)) / (h * h);
    assert!(
        (v_fd - now.linear_velocity).norm() < 1e-6,
        "{v_fd} against {}",
        now.linear_velocity
    );
    assert!(
        (a_fd - now.linear_acceleration).norm() < 1e-4,
        "{a_fd} against {}",
        now.linear_acceleration
    );
    let w_fd = (after.pose.rotation * before.pose.rotation.inverse()).scaled_axis() / (2.0 * h);
    assert!(
        (w_fd - now.angular_velocity).norm() < 1e-6,
        "{w_fd} against {}",
        now.angular_velocity
    );
    let alpha_fd = (after.angular_velocity - before.angular_velocity) / (2.0 * h);
    assert!(
        (alpha_fd - now.angular_acceleration).norm() < 1e-6,
        "{alpha_fd} against {}",
        now.angular_acceleration
    );
    assert!(
        now.angular_acceleration.norm() > 0.1,
        "the test turns e's axis"
    );
}
