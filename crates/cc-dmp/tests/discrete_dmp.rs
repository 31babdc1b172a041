//! Discrete DMP (eq. 1/2): closed-form behaviour, reproduction of demonstrations, goal and
//! temporal scaling.

use approx::{assert_abs_diff_eq, assert_relative_eq};
use cc_dmp::{Demonstration, DiscreteDmp, DiscreteDmpConfig, Integrator, SpatialScaling};
use nalgebra::{DMatrix, DVector};

/// Critically damped solution of τ² z̈ = −K z − 2√K τ ż with z = y − g.
fn critically_damped(z0: f64, zdot0: f64, k: f64, tau: f64, t: f64) -> f64 {
    let w = k.sqrt() / tau;
    (z0 + (zdot0 + w * z0) * t) * (-w * t).exp()
}

/// Non-uniform time grid on [0, duration]: spacing varies ±40 % deterministically.
fn jittered_times(duration: f64, n: usize) -> Vec<f64> {
    let raw: Vec<f64> = (0..n)
        .map(|k| 1.0 + 0.4 * ((k as f64) * 2.3).sin())
        .collect();
    let total: f64 = raw[1..].iter().sum();
    let mut t = 0.0;
    let mut out = vec![0.0];
    for r in &raw[1..] {
        t += r / total * duration;
        out.push(t);
    }
    out
}

/// Runs `dmp` from its current state through `times` (substeps of at most `max_dt`) and returns
/// the position at each time (`dims × times`).
fn rollout(dmp: &mut DiscreteDmp, times: &[f64], max_dt: f64) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(dmp.dims(), times.len());
    out.set_column(0, &dmp.position());
    for k in 1..times.len() {
        let span = times[k] - times[k - 1];
        let steps = (span / max_dt).ceil() as usize;
        for _ in 0..steps {
            dmp.step(span / steps as f64);
        }
        out.set_column(k, &dmp.position());
    }
    out
}

fn minimum_jerk(start: &DVector<f64>, goal: &DVector<f64>, duration: f64, t: f64) -> DVector<f64> {
    let s = (t / duration).clamp(0.0, 1.0);
    let blend = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
    start + (goal - start) * blend
}

#[test]
fn zero_weights_match_critically_damped_closed_form() {
    // RK4 at dt = 1 ms with ω = √K/τ ≈ 14 rad/s: per-step error ~ (ω dt)^5 ≈ 6e-10, so the
    // global error stays below 1e-7. Semi-implicit Euler is first order: (ω dt) ≈ 1.4 % of the
    // initial offset, hence 3e-2.
    for (integrator, tol) in [
        (Integrator::Rk4, 1e-7),
        (Integrator::SemiImplicitEuler, 3e-2),
    ] {
        let config = DiscreteDmpConfig {
            integrator,
            ..Default::default()
        };
        let mut dmp = DiscreteDmp::new(2, config);
        dmp.set_tau(0.7);
        let y0 = DVector::from_vec(vec![1.0, -2.0]);
        let v0 = DVector::from_vec(vec![0.5, 0.0]);
        let g = DVector::from_vec(vec![0.0, 1.0]);
        dmp.reset(&y0, &v0, &g);
        let dt = 1e-3;
        for step in 1..=2000 {
            dmp.step(dt);
            let t = step as f64 * dt;
            for j in 0..2 {
                let expected = g[j] + critically_damped(y0[j] - g[j], v0[j], 100.0, 0.7, t);
                assert_abs_diff_eq!(dmp.position()[j], expected, epsilon = tol);
            }
        }
    }
}

#[test]
fn moving_goal_is_tracked_with_critically_damped_error() {
    // With ġ constant the tracking error e = y − g obeys the homogeneous equation of eq. 2,
    // so it follows the same closed form (tolerance as for RK4 above).
    let mut dmp = DiscreteDmp::new(1, DiscreteDmpConfig::default());
    let y0 = DVector::from_element(1, 0.0);
    let g0 = DVector::from_element(1, 0.4);
    let gdot = DVector::from_element(1, -0.3);
    dmp.reset(&y0, &DVector::zeros(1), &g0);
    dmp.set_goal(&g0, &gdot);
    let dt = 1e-3;
    for step in 1..=3000 {
        dmp.step(dt);
        let t = step as f64 * dt;
        let goal_now = g0[0] + gdot[0] * t;
        assert_abs_diff_eq!(dmp.goal()[0], goal_now, epsilon = 1e-12);
        let e = critically_damped(y0[0] - g0[0], 0.0 - gdot[0], 100.0, 1.0, t);
        assert_abs_diff_eq!(dmp.position()[0] - goal_now, e, epsilon = 1e-7);
    }
}

#[test]
fn reproduces_minimum_jerk_reach() {
    let start = DVector::from_vec(vec![0.1, -0.2, 0.3]);
    let goal = DVector::from_vec(vec![0.5, 0.1, 0.25]);
    let times = jittered_times(1.5, 301);
    let demo =
        Demonstration::from_fn(times.clone(), 3, |t| minimum_jerk(&start, &goal, 1.5, t)).unwrap();
    let mut dmp = DiscreteDmp::from_demonstration(&demo, DiscreteDmpConfig::default());
    let path = rollout(&mut dmp, &times, 1e-3);
    let amplitude = (&goal - &start).norm();
    let max_err = (0..times.len())
        .map(|k| (path.column(k) - demo.positions().column(k)).norm())
        .fold(0.0, f64::max);
    println!("minimum-jerk reach: max reproduction error {max_err:.3e} m (reach {amplitude:.3} m)");
    // Measured 1.1 mm ≈ 0.22 % of the 0.5 m reach (LWR smoothing with 50 kernels); 0.5 %
    // leaves margin while still failing for a broken fit.
    assert!(max_err < 5e-3 * amplitude, "max error {max_err}");
    assert_abs_diff_eq!(
        (dmp.position() - &goal).norm(),
        0.0,
        epsilon = 5e-3 * amplitude
    );
}

#[test]
fn reproduces_two_dimensional_figure() {
    // A loop: x = t − 0.25 sin(2π t), y = 0.3 sin(π t)² + 0.1 sin(3π t), t ∈ [0, 2].
    let times = jittered_times(2.0, 401);
    let figure = |t: f64| {
        DVector::from_vec(vec![
            t - 0.25 * (std::f64::consts::TAU * t).sin(),
            0.3 * (std::f64::consts::PI * t).sin().powi(2)
                + 0.1 * (3.0 * std::f64::consts::PI * t).sin(),
        ])
    };
    let demo = Demonstration::from_fn(times.clone(), 2, figure).unwrap();
    let config = DiscreteDmpConfig {
        num_basis: 80,
        ..Default::default()
    };
    let mut dmp = DiscreteDmp::from_demonstration(&demo, config);
    let path = rollout(&mut dmp, &times, 1e-3);
    let max_err = (0..times.len())
        .map(|k| (path.column(k) - demo.positions().column(k)).norm())
        .fold(0.0, f64::max);
    println!("2D figure: max reproduction error {max_err:.3e} m");
    // Figure spans ~2 m; 1 cm (0.5 %) bound, measured 5.5 mm.
    assert!(max_err < 1e-2, "max error {max_err}");
}

#[test]
fn new_goal_is_reached_and_doubling_tau_doubles_duration() {
    let start = DVector::from_vec(vec![0.0, 0.0]);
    let goal = DVector::from_vec(vec![1.0, 0.5]);
    let times = jittered_times(1.0, 201);
    let demo = Demonstration::from_fn(times, 2, |t| minimum_jerk(&start, &goal, 1.0, t)).unwrap();
    let mut dmp = DiscreteDmp::from_demonstration(&demo, DiscreteDmpConfig::default());

    let new_goal = DVector::from_vec(vec![-0.4, 1.2]);
    dmp.reset(&start, &DVector::zeros(2), &new_goal);
    for _ in 0..3000 {
        dmp.step(1e-3);
    }
    // After 3τ the phase is 1e-6 and the spring has settled: 1 mm.
    assert_abs_diff_eq!((dmp.position() - &new_goal).norm(), 0.0, epsilon = 1e-3);

    // Same path in twice the time: run τ and 2τ with dt and 2dt; RK4 sees identical scaled
    // equations, so the samples coincide up to rounding (1e-12).
    let mut fast = dmp.clone();
    let mut slow = dmp.clone();
    fast.reset(&start, &DVector::zeros(2), &new_goal);
    slow.set_tau(2.0);
    slow.reset(&start, &DVector::zeros(2), &new_goal);
    for _ in 0..1500 {
        fast.step(1e-3);
        slow.step(2e-3);
        assert_abs_diff_eq!(
            (fast.position() - slow.position()).norm(),
            0.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(slow.time(), 2.0 * fast.time(), epsilon = 1e-12);
    }
    // And with a common fine step (physical time check): y_2τ(2t) = y_τ(t) within the RK4 error.
    let mut fine_slow = dmp.clone();
    fine_slow.set_tau(2.0);
    fine_slow.reset(&start, &DVector::zeros(2), &new_goal);
    let mut fine_fast = dmp.clone();
    fine_fast.reset(&start, &DVector::zeros(2), &new_goal);
    for _ in 0..500 {
        fine_fast.step(1e-3);
        fine_slow.step(1e-3);
        fine_slow.step(1e-3);
    }
    assert_abs_diff_eq!(
        (fine_fast.position() - fine_slow.position()).norm(),
        0.0,
        epsilon = 1e-8
    );
}

#[test]
fn spatial_scaling_guards() {
    let start = DVector::from_vec(vec![0.0, 0.0]);
    let goal = DVector::from_vec(vec![1.0, 0.0]); // second dimension has no demonstrated offset
    let times = jittered_times(1.0, 101);
    let demo = Demonstration::from_fn(times, 2, |t| {
        let mut p = minimum_jerk(&start, &goal, 1.0, t);
        p[1] = 0.2 * (std::f64::consts::PI * t).sin(); // excursion that returns to 0
        p
    })
    .unwrap();

    // GoalOffset: dimension 1 falls back to scale 1; goal at the start gives scale 0 (no NaN).
    let mut dmp = DiscreteDmp::from_demonstration(&demo, DiscreteDmpConfig::default());
    dmp.reset(
        &start,
        &DVector::zeros(2),
        &DVector::from_vec(vec![1e-12, 0.3]),
    );
    assert_abs_diff_eq!(dmp.scale()[0], 1e-12, epsilon = 1e-15);
    assert_relative_eq!(dmp.scale()[1], 1.0);
    for _ in 0..2000 {
        dmp.step(1e-3);
        assert!(dmp.position().iter().all(|v| v.is_finite()));
    }

    // A goal moving back across the start during execution leaves the scale frozen.
    dmp.reset(&start, &DVector::zeros(2), &goal);
    let frozen = dmp.scale().clone();
    for step in 0..1000 {
        let g = DVector::from_vec(vec![1.0 - 2.0 * step as f64 / 1000.0, 0.0]);
        dmp.set_goal(&g, &DVector::from_vec(vec![-2.0, 0.0]));
        dmp.step(1e-3);
        assert_eq!(dmp.scale(), &frozen);
    }

    // DemoAmplitude never flips sign.
    let config = DiscreteDmpConfig {
        scaling: SpatialScaling::DemoAmplitude,
        ..Default::default()
    };
    let mut dmp = DiscreteDmp::from_demonstration(&demo, config);
    dmp.reset(
        &start,
        &DVector::zeros(2),
        &DVector::from_vec(vec![-2.0, 0.0]),
    );
    assert_relative_eq!(dmp.scale()[0], 2.0, epsilon = 1e-12);
    assert_relative_eq!(dmp.scale()[1], 2.0, epsilon = 1e-12);
}
