//! Orientation DMP on unit quaternions and the orientation-relationship DMP.

use approx::assert_abs_diff_eq;
use cc_dmp::orientation::{exp_map, log_map};
use cc_dmp::{
    OrientationDemonstration, OrientationRelationshipDmp, QuaternionDmp, QuaternionDmpConfig,
};
use nalgebra::{UnitQuaternion, Vector3};

fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    log_map(&(a.inverse() * b)).norm()
}

#[test]
fn reaches_goal_with_unit_norm_and_closed_form_angle() {
    // Zero weights, start at rest: the rotation stays about the fixed axis of g q0⁻¹ and its
    // angle θ obeys the critically damped scalar equation, θ(t) = θ0 (1 + ωt) e^{−ωt}, ω = √K/τ.
    let start = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
    let goal = UnitQuaternion::from_euler_angles(-1.2, 0.6, 2.5);
    let theta0 = angle_between(&start, &goal);
    let mut dmp = QuaternionDmp::new(QuaternionDmpConfig::default());
    dmp.set_tau(0.8);
    dmp.reset(&start, &Vector3::zeros(), &goal);
    let w = 10.0 / 0.8;
    let dt = 1e-3;
    for step in 1..=3000 {
        dmp.step(dt);
        let t = step as f64 * dt;
        // Unit norm to rounding after thousands of steps (renormalised each step).
        assert_abs_diff_eq!(dmp.orientation().into_inner().norm(), 1.0, epsilon = 1e-14);
        // RK4 on the chart: same error budget as the Euclidean closed-form test (1e-7 rad).
        let expected = theta0 * (1.0 + w * t) * (-w * t).exp();
        assert_abs_diff_eq!(
            angle_between(&dmp.orientation(), &goal),
            expected,
            epsilon = 1e-7
        );
    }
    // After 3 s (≈ 37 time constants) the goal is reached to 1e-9 rad.
    assert!(angle_between(&dmp.orientation(), &goal) < 1e-9);
}

#[test]
fn reproduces_demonstrated_rotation() {
    // Rotation sweeping two axes with a minimum-jerk profile plus a wobble, non-uniform times.
    let n = 301;
    let times: Vec<f64> = (0..n)
        .map(|k| 2.0 * ((k as f64) / (n - 1) as f64).powf(1.2))
        .collect();
    let q0 = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    let orient = |t: f64| {
        let s = t / 2.0;
        let mj = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
        exp_map(&Vector3::new(
            1.2 * mj,
            0.3 * (std::f64::consts::PI * s).sin(),
            -0.8 * mj,
        )) * q0
    };
    let demo =
        OrientationDemonstration::new(times.clone(), times.iter().map(|&t| orient(t)).collect())
            .unwrap();
    let mut dmp = QuaternionDmp::from_demonstration(&demo, QuaternionDmpConfig::default());
    let mut worst: f64 = 0.0;
    for k in 1..n {
        let span = times[k] - times[k - 1];
        let steps = (span / 1e-3).ceil() as usize;
        for _ in 0..steps {
            dmp.step(span / steps as f64);
        }
        worst = worst.max(angle_between(&dmp.orientation(), &orient(times[k])));
    }
    println!("orientation reproduction: max error {worst:.3e} rad over a 1.5 rad sweep");
    // Same LWR smoothing budget as the position DMP (≈ 0.3 % of the sweep): 5 mrad.
    assert!(worst < 5e-3, "worst {worst}");
}

#[test]
fn relationship_dmp_follows_rotating_leader() {
    let times: Vec<f64> = (0..201).map(|k| k as f64 * 0.005).collect();
    let leader_demo: Vec<_> = times
        .iter()
        .map(|&t| UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5 * t))
        .collect();
    let follower_demo: Vec<_> = times
        .iter()
        .zip(&leader_demo)
        .map(|(&t, l)| l * UnitQuaternion::from_euler_angles(0.4 * t, -0.2 * t * t, 0.0))
        .collect();
    let mut rel = OrientationRelationshipDmp::from_demonstrations(
        times,
        &leader_demo,
        &follower_demo,
        QuaternionDmpConfig::default(),
    )
    .unwrap();

    // Execute with a different, rotating leader: q_L(t) = Exp(ω_L t) q_L0.
    let w_leader = Vector3::new(0.2, -0.7, 0.4);
    let q_l0 = UnitQuaternion::from_euler_angles(1.0, 0.5, -0.3);
    let leader = |t: f64| exp_map(&(w_leader * t)) * q_l0;
    let dt = 1e-3;
    let mut prev = rel.follower_orientation(&leader(0.0));
    for step in 1..=1000 {
        let w_rel_before =
            rel.follower_angular_velocity(&leader((step - 1) as f64 * dt), &w_leader);
        rel.step(dt);
        let t = step as f64 * dt;
        let qf = rel.follower_orientation(&leader(t));
        // The relationship is exact by construction: q_L⁻¹ q_F = q_rel (rounding only).
        assert_abs_diff_eq!(
            angle_between(&(leader(t).inverse() * qf), &rel.relative().orientation()),
            0.0,
            epsilon = 1e-12
        );
        // Transported angular velocity vs. the finite-difference rotation rate over one step:
        // log(q_F(t) q_F(t−dt)⁻¹)/dt is the mean rate, within O(dt · |ω̇|) ≈ 1e-3 of the
        // average of the start and end rates; bound 2e-3 rad/s.
        let w_after = rel.follower_angular_velocity(&leader(t), &w_leader);
        let fd = log_map(&(qf * prev.inverse())) / dt;
        assert_abs_diff_eq!(fd, (w_rel_before + w_after) * 0.5, epsilon = 2e-3);
        prev = qf;
    }
}
