//! CC-DMP (eq. 3/4): invariance of the local relationship under leader motion, transport of
//! velocity/acceleration, the virtual leader against perception jumps, and τ-invariance of the
//! coupling (eq. 4/5).

use approx::assert_abs_diff_eq;
use cc_dmp::orientation::exp_map;
use cc_dmp::{
    CcDmp, Demonstration, DiscreteDmp, DiscreteDmpConfig, KernelCoupling, LeaderState,
    LocalPrimitive, PeriodicDmp, PeriodicDmpConfig, TwoLayerCcDmp, VirtualLeader,
    VirtualLeaderConfig,
};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::TAU;

/// A follower learned in the leader frame: a curved 3-D reach.
fn reach_follower() -> DiscreteDmp {
    let times: Vec<f64> = (0..=200).map(|k| k as f64 * 0.005).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        let s = 10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5);
        DVector::from_vec(vec![
            0.3 * s,
            0.1 * (std::f64::consts::PI * t).sin(),
            0.2 - 0.15 * s,
        ])
    })
    .unwrap();
    DiscreteDmp::from_demonstration(&demo, DiscreteDmpConfig::default())
}

/// A wiping pattern in the surface (leader) frame: ellipse in x-y around (0.3, 0.1, 0).
fn wiping_follower(period: f64) -> PeriodicDmp {
    let times: Vec<f64> = (0..=600).map(|k| k as f64 * 2.0 * period / 600.0).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        let p = TAU * t / period;
        DVector::from_vec(vec![0.3 + 0.05 * p.cos(), 0.1 + 0.03 * p.sin(), 0.0])
    })
    .unwrap();
    PeriodicDmp::from_demonstration(&demo, period, PeriodicDmpConfig::default())
}

/// Analytic leader: p(t) = p0 + v0 t + ½ a0 t², R(t) = Exp(ω1 t) Exp(ω2 t) R0, so
/// ω = ω1 + Exp(ω1 t) ω2 and ω̇ = ω1 × (Exp(ω1 t) ω2).
fn moving_leader(t: f64) -> LeaderState {
    let p0 = Vector3::new(0.5, -0.2, 0.8);
    let v0 = Vector3::new(0.1, 0.3, -0.05);
    let a0 = Vector3::new(-0.2, 0.1, 0.4);
    let w1 = Vector3::new(0.0, 0.0, 0.9);
    let w2 = Vector3::new(0.6, -0.3, 0.0);
    let r0 = UnitQuaternion::from_euler_angles(0.2, -0.4, 1.0);
    let a = exp_map(&(w1 * t));
    let rotation = a * exp_map(&(w2 * t)) * r0;
    let w2_world = a * w2;
    LeaderState {
        pose: Isometry3::from_parts(Translation3::from(p0 + v0 * t + 0.5 * a0 * t * t), rotation),
        linear_velocity: v0 + a0 * t,
        angular_velocity: w1 + w2_world,
        linear_acceleration: a0,
        angular_acceleration: w1.cross(&w2_world),
    }
}

#[test]
fn moving_leader_carries_the_local_relationship() {
    let dt = 1e-3;
    let coupling = Vector3::new(0.0, 0.0, -0.5); // a constant push along the local normal
    let mut still = CcDmp::new(
        reach_follower(),
        LeaderState::at_rest(moving_leader(0.0).pose),
    );
    let mut moving = CcDmp::new(reach_follower(), moving_leader(0.0));
    let mut world = Vec::new();
    for k in 1..=1500 {
        let t = k as f64 * dt;
        still.step(
            dt,
            &LeaderState::at_rest(moving_leader(0.0).pose),
            &coupling,
        );
        let leader = moving_leader(t);
        let w = moving.step(dt, &leader, &coupling);
        // Local trajectory is independent of the leader's motion (bitwise; 0 tolerance).
        assert_eq!(moving.local(), still.local());
        // World position is the leader transform applied to the local one (rounding: 1e-12 m).
        let expected = leader.pose.transform_point(&moving.local().position.into());
        assert_abs_diff_eq!(w.position, expected.coords, epsilon = 1e-12);
        world.push(w);
    }
    // Transported velocity and acceleration vs. central differences of the world position.
    // Central-difference errors are h²/6·|d³p/dt³| and h²/12·|d⁴p/dt⁴|: with h = 1 ms and
    // derivatives of order 10² m/s³ and 10⁴ m/s⁴ these are ≲ 2e-5 m/s and ≲ 1e-3 m/s²;
    // bounds 1e-4 m/s and 5e-3 m/s². The rounding floor of the second difference is
    // 1e-16 m / h² = 1e-10 m/s².
    let (mut worst_v, mut worst_a): (f64, f64) = (0.0, 0.0);
    for k in 5..world.len() - 1 {
        let fd_v = (world[k + 1].position - world[k - 1].position) / (2.0 * dt);
        let fd_a =
            (world[k + 1].position - 2.0 * world[k].position + world[k - 1].position) / (dt * dt);
        worst_v = worst_v.max((fd_v - world[k].velocity).norm());
        worst_a = worst_a.max((fd_a - world[k].acceleration).norm());
    }
    println!("transport vs finite differences: velocity {worst_v:.2e} m/s, acceleration {worst_a:.2e} m/s²");
    assert!(worst_v < 1e-4, "velocity mismatch {worst_v}");
    assert!(worst_a < 5e-3, "acceleration mismatch {worst_a}");
}

#[test]
fn virtual_leader_bounds_follower_acceleration_after_a_jump() {
    let dt = 1e-3;
    let period = 1.0;
    let start = Isometry3::from_parts(Translation3::new(0.4, 0.0, 0.5), UnitQuaternion::identity());
    let jump_translation = Vector3::new(0.1, -0.05, 0.0);
    let jump_angle = 0.3;
    let jumped = Isometry3::from_parts(
        Translation3::from(start.translation.vector + jump_translation),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, jump_angle)),
    );
    let config = VirtualLeaderConfig::default();
    let mut virtual_leader = VirtualLeader::new(start, config);
    let mut with_virtual = CcDmp::new(wiping_follower(period), LeaderState::at_rest(start));
    let mut direct = CcDmp::new(wiping_follower(period), LeaderState::at_rest(start));

    let (mut max_acc, mut max_local_acc, mut max_local_vel, mut max_radius): (f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0);
    let mut direct_positions = Vec::new();
    for k in 1..=3000 {
        let perceived = if k < 1000 { start } else { jumped };
        let leader = *virtual_leader.step(dt, &perceived, &Vector3::zeros(), &Vector3::zeros());
        let w = with_virtual.step(dt, &leader, &Vector3::zeros());
        direct_positions.push(
            direct
                .step(dt, &LeaderState::at_rest(perceived), &Vector3::zeros())
                .position,
        );
        let local = with_virtual.local();
        max_acc = max_acc.max(w.acceleration.norm());
        max_local_acc = max_local_acc.max(local.acceleration.norm());
        max_local_vel = max_local_vel.max(local.velocity.norm());
        max_radius = max_radius.max(local.position.norm());
    }
    // Closed-form bound: the virtual leader is a critically damped attractor with ω_n = √K/τ;
    // for a step Δ from rest its acceleration peaks at ω_n² Δ (t = 0⁺) and its speed at
    // ω_n Δ / e. Adding the transport terms of eq. 3 with the follower's own maxima:
    // |a_w| ≤ ω_n²Δp + ω_n²Δθ r + (ω_n Δθ/e)² r + 2 (ω_n Δθ/e) |ẏ_L| + |ÿ_L|.
    let wn = config.gains.stiffness.sqrt() / config.tau;
    let w_peak = wn * jump_angle / std::f64::consts::E;
    let bound = wn * wn * jump_translation.norm()
        + wn * wn * jump_angle * max_radius
        + w_peak * w_peak * max_radius
        + 2.0 * w_peak * max_local_vel
        + max_local_acc;
    println!("virtual leader: max follower acceleration {max_acc:.2} m/s² (bound {bound:.2})");
    assert!(max_acc <= bound, "{max_acc} > {bound}");
    // Without the virtual leader the world position jumps: its second difference exceeds the
    // bound by orders of magnitude (|Δp_world| / dt² ≈ 1e5 m/s²).
    let spike = (1..direct_positions.len() - 1)
        .map(|k| {
            ((direct_positions[k + 1] - 2.0 * direct_positions[k] + direct_positions[k - 1])
                / (dt * dt))
                .norm()
        })
        .fold(0.0, f64::max);
    assert!(spike > 100.0 * bound, "direct spike {spike}");
}

#[test]
fn coupling_is_invariant_to_execution_speed() {
    // C(u) over the local contact position u = (x, y) pushes along the local normal z. Run the
    // wiping CC-DMP at period T and 2T, stepping dt and 2dt so both runs visit the same phases.
    let mut coupling = KernelCoupling::on_grid(&[0.2, 0.0], &[0.4, 0.2], &[9, 9], 1.0, 3);
    for i in 0..coupling.num_kernels() {
        let c = coupling.centres().column(i).into_owned();
        coupling.theta_mut()[(i, 2)] = -2.0 - 5.0 * (c[0] - 0.3) + 3.0 * c[1];
    }
    let leader = LeaderState::at_rest(Isometry3::translation(0.0, 0.0, 0.7));
    let mut fast = CcDmp::new(wiping_follower(1.0), leader);
    let mut slow = CcDmp::new(wiping_follower(1.0), leader);
    slow.follower_mut().set_period(2.0);
    // Same start point and phase, velocity halved: the slow run is the fast one in slow motion.
    let start = fast.local().position;
    let start_velocity = fast.local().velocity * 0.5;
    slow.follower_mut().reset(
        &DVector::from_column_slice(start.as_slice()),
        &DVector::from_column_slice(start_velocity.as_slice()),
        0.0,
    );
    let mut c_fast = [0.0; 3];
    let mut c_slow = [0.0; 3];
    for _ in 0..2000 {
        let u_fast = fast.local().position;
        let u_slow = slow.local().position;
        coupling.evaluate_into(&[u_fast.x, u_fast.y], &mut c_fast);
        coupling.evaluate_into(&[u_slow.x, u_slow.y], &mut c_slow);
        // The in-plane path, hence u, is the same at the same phase (z carries the coupling
        // only), so C is the same: rounding-level agreement (1e-12).
        assert_abs_diff_eq!(u_fast.xy(), u_slow.xy(), epsilon = 1e-12);
        assert_abs_diff_eq!(c_fast[2], c_slow[2], epsilon = 1e-12);
        fast.step(1e-3, &leader, &Vector3::from(c_fast));
        slow.step(2e-3, &leader, &Vector3::from(c_slow));
    }
    // The coupling's contribution to the follower acceleration is time-scaled like the
    // attractor (eq. 4, module docs of `ccdmp`): a zero-length step re-evaluates ÿ at the same
    // state with and without C; the difference is scale_C·C/τ² for both speeds, up to rounding
    // (1e-9 m/s²).
    let c = Vector3::new(0.0, 0.0, -3.0);
    for run in [&fast, &slow] {
        let mut with_c = run.clone();
        with_c.coupling_scale = 0.7;
        let mut without_c = with_c.clone();
        with_c.step(0.0, &leader, &c);
        without_c.step(0.0, &leader, &Vector3::zeros());
        let kick = with_c.local().acceleration - without_c.local().acceleration;
        let tau = run.follower().period() / TAU;
        assert_abs_diff_eq!(kick, c * 0.7 / (tau * tau), epsilon = 1e-9);
    }
}

/// Eq. 4's speed invariance where it matters for pressing: a constant coupling C along the
/// normal moves the pattern's mean height by `scale_C·C/K` (the closed form derived in the
/// `ccdmp` module docs), the same at period T and 1.5 T. Measured as the mean over the last
/// period of the normal coordinate with C minus without C (the pattern's own z averages
/// out); 2 % is the bound, the linear system meets it to integration error.
#[test]
fn a_constant_coupling_presses_the_same_depth_at_any_speed() {
    let (c, scale) = (-1.3, 0.8);
    let depth_at = |period: f64| {
        let mean_z = |coupling: f64| {
            let mut dmp = wiping_follower(period);
            let dt = period / 500.0;
            for _ in 0..500 * 15 {
                dmp.step_with_coupling(dt, &[0.0, 0.0, coupling], scale);
            }
            let mut sum = 0.0;
            for _ in 0..500 {
                dmp.step_with_coupling(dt, &[0.0, 0.0, coupling], scale);
                sum += dmp.position()[2];
            }
            sum / 500.0
        };
        mean_z(c) - mean_z(0.0)
    };
    let stiffness = wiping_follower(1.0).config().gains.stiffness;
    let closed_form = scale * c / stiffness;
    for period in [1.0, 1.5] {
        let depth = depth_at(period);
        assert!(
            ((depth - closed_form) / closed_form).abs() < 0.02,
            "period {period} s: depth {depth} m, closed form {closed_form} m"
        );
    }
    let (d1, d15) = (depth_at(1.0), depth_at(1.5));
    assert!(
        ((d15 - d1) / d1).abs() < 0.02,
        "{d1} m at T, {d15} m at 1.5 T"
    );
}

/// The two-layer CC-DMP: the pattern rides on a translating, non-rotating anchor frame, so
/// its leader-frame kinematics are exactly the setting point's plus the pattern's own
/// (eq. 3 with R = I, omega = 0), the coupling acts on the pattern only, and the world
/// kinematics are their transport through the surface leader.
#[test]
fn two_layer_ccdmp_is_setting_point_plus_pattern() {
    let mut setting_point = reach_follower();
    let mut pattern = wiping_follower(0.8);
    let mut two = TwoLayerCcDmp::new(setting_point.clone(), pattern.clone());
    two.set_coupling_scale(2.0);
    let coupling = Vector3::new(0.0, 0.0, -3.0);
    let leader = LeaderState {
        pose: Isometry3::from_parts(
            Translation3::new(0.5, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.4, 0.2),
        ),
        angular_velocity: Vector3::new(0.2, -0.1, 0.3),
        linear_velocity: Vector3::new(0.05, 0.0, -0.02),
        ..LeaderState::default()
    };
    for _ in 0..500 {
        let local = two.step(0.002, &coupling);
        setting_point.step(0.002);
        pattern.step_local(0.002, &coupling, 2.0);
        let (a, b) = (setting_point.local_kinematics(), pattern.local_kinematics());
        // Exact up to the rounding of one addition.
        assert_abs_diff_eq!(local.position, a.position + b.position, epsilon = 1e-15);
        assert_abs_diff_eq!(local.velocity, a.velocity + b.velocity, epsilon = 1e-14);
        assert_abs_diff_eq!(
            local.acceleration,
            a.acceleration + b.acceleration,
            epsilon = 1e-12
        );
        let world = two.world(&leader);
        let expected = cc_dmp::transport(&leader, &local);
        assert_eq!(world, expected);
    }
    assert_abs_diff_eq!(two.pattern().phase(), pattern.phase(), epsilon = 1e-15);
}
