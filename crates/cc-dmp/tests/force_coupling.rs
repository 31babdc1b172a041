//! Force controller (eq. 6) with both force-rate estimators, and the paper's learning loop:
//! LWPR over the 2-D contact position supplies the coupling, the controller refines it, LWPR
//! learns the refined values after each pass (Sec. IV-B, V-C).

use approx::assert_relative_eq;
use cc_dmp::{ForceController, ForceInterpolator, ForceRateEstimator, Lwpr, LwprConfig};
use nalgebra::{DVector, Vector2};
use std::f64::consts::TAU;

#[test]
fn interpolated_rate_compares_with_the_previous_pass() {
    // Pass 1 sees 4 N everywhere on a circle; in pass 2 a point never visited before (radius
    // 5 % larger, shifted phase) measures 5 N: Ḟ = (5 − 4)/T_pass exactly (the interpolated
    // previous-pass force is a locally weighted mean of identical values).
    let interpolator = ForceInterpolator::on_grid(
        Vector2::new(-0.1, -0.1),
        Vector2::new(0.1, 0.1),
        21,
        21,
        1.0,
    );
    let pass_duration = 2.0;
    let mut ctrl = ForceController::new(
        0.01,
        1.0,
        0.02,
        5.0,
        ForceRateEstimator::Interpolated {
            interpolator,
            pass_duration,
        },
    );
    for k in 0..500 {
        let a = TAU * k as f64 / 500.0;
        ctrl.update(4.0, &Vector2::new(0.05 * a.cos(), 0.05 * a.sin()), 0.004);
        // Within the first pass there is no reference yet: rate 0.
        assert_eq!(ctrl.last_force_rate(), 0.0);
    }
    ctrl.end_pass();
    let c_before = ctrl.coupling();
    let c_after = ctrl.update(
        5.0,
        &Vector2::new(0.0525 * 0.3f64.cos(), 0.0525 * 0.3f64.sin()),
        0.004,
    );
    assert_relative_eq!(ctrl.last_force_rate(), 0.5, epsilon = 1e-12);
    // Eq. 6 literally: ΔC = k_C (k_F (F_g − F) − d_F Ḟ) = 0.01 (1·(5 − 5) − 0.02·0.5).
    assert_relative_eq!(
        c_after - c_before,
        0.01 * (0.0 - 0.02 * 0.5),
        epsilon = 1e-15
    );
}

#[test]
fn filtered_difference_rate_of_a_ramp() {
    // A force ramp of 10 N/s: the backward difference is exactly 10 N/s and the first-order
    // filter converges to it geometrically (factor T_f/(T_f + dt) = 0.8 per step at dt = 5 ms).
    let mut ctrl = ForceController::default();
    for k in 0..200 {
        ctrl.update(1.0 + 10.0 * 0.005 * k as f64, &Vector2::zeros(), 0.005);
    }
    assert_relative_eq!(ctrl.last_force_rate(), 10.0, epsilon = 1e-9);
}

/// Contact on an inclined surface: F = k_env · max(0, C − h(u)), h(u) = 0.3 + 2 u_x (coupling
/// units), so the coupling that gives F_g is h(u) + F_g/k_env and varies along the path.
fn contact_force(c: f64, u: &Vector2<f64>) -> f64 {
    10.0 * (c - (0.3 + 2.0 * u.x)).max(0.0)
}

fn wiping_passes(estimator: ForceRateEstimator) -> Vec<f64> {
    let dt = 0.002;
    let mut ctrl = ForceController::new(0.002, 1.0, 0.02, 5.0, estimator);
    // The targets are non-stationary (the controller keeps refining them), so the RFs forget
    // faster than the defaults: λ from 0.95 toward 0.99.
    let config = LwprConfig {
        norm_in: Some(vec![0.1, 0.1]),
        init_d: 25.0,
        init_lambda: 0.95,
        final_lambda: 0.99,
        ..Default::default()
    };
    let mut lwpr = Lwpr::new(2, config);
    let mut mean_errors = Vec::new();
    for pass in 0..10 {
        ctrl.set_coupling(0.0); // the controller refines the LWPR feed-forward from scratch
        let mut samples = Vec::new();
        let mut error = 0.0;
        // The circle's radius changes a little every pass: contact points are never revisited.
        let radius = 0.05 + 0.002 * pass as f64;
        for k in 0..500 {
            let a = TAU * k as f64 / 500.0;
            let u = Vector2::new(radius * a.cos(), radius * a.sin());
            let feed_forward = lwpr.predict(&DVector::from_column_slice(u.as_slice()));
            let total = feed_forward + ctrl.coupling();
            let force = contact_force(total, &u);
            error += (force - ctrl.target_force).abs();
            ctrl.update(force, &u, dt);
            samples.push((u, total));
        }
        ctrl.end_pass();
        for (u, c) in &samples {
            lwpr.update(&DVector::from_column_slice(u.as_slice()), *c);
        }
        mean_errors.push(error / 500.0);
    }
    mean_errors
}

#[test]
fn learned_coupling_reduces_force_error_pass_after_pass() {
    for estimator in [
        ForceRateEstimator::FilteredDifference {
            time_constant: 0.02,
        },
        ForceRateEstimator::Interpolated {
            interpolator: ForceInterpolator::on_grid(
                Vector2::new(-0.08, -0.08),
                Vector2::new(0.08, 0.08),
                17,
                17,
                1.0,
            ),
            pass_duration: 1.0,
        },
    ] {
        let errors = wiping_passes(estimator);
        println!("mean |F − F_g| per pass (N): {errors:.3?}");
        // The first pass starts with C = 0 (no contact) and must ramp up; once LWPR has learned
        // the surface the controller only corrects residuals. Measured: ≈ 1.0 N in the first
        // pass, 0.02–0.05 N from the fifth on; require < 0.1 N (2 % of F_g) in passes 5–10.
        assert!(errors[0] > 0.5, "{errors:?}");
        assert!(errors[4..].iter().all(|&e| e < 0.1), "{errors:?}");
    }
}
