//! Force controller (eq. 6) with LWPR feed-forward over the 2-D contact position: wiping an
//! inclined surface whose height is unknown, the mean force error falls pass after pass.

use cc_dmp::{ForceController, ForceInterpolator, ForceRateEstimator, Lwpr, LwprConfig};
use nalgebra::{DVector, Vector2};
use std::f64::consts::TAU;

/// Stiff contact on an inclined plane: F = 10 · max(0, C − (0.3 + 2 u_x)) N.
fn contact_force(c: f64, u: &Vector2<f64>) -> f64 {
    10.0 * (c - (0.3 + 2.0 * u.x)).max(0.0)
}

fn main() {
    let interpolator = ForceInterpolator::on_grid(
        Vector2::new(-0.08, -0.08),
        Vector2::new(0.08, 0.08),
        17,
        17,
        1.0,
    );
    let mut ctrl = ForceController::new(
        0.002,
        1.0,
        0.02,
        5.0,
        ForceRateEstimator::Interpolated {
            interpolator,
            pass_duration: 1.0,
        },
    );
    let config = LwprConfig {
        norm_in: Some(vec![0.1, 0.1]),
        init_lambda: 0.95,
        final_lambda: 0.99,
        ..Default::default()
    };
    let mut lwpr = Lwpr::new(2, config);
    let dt = 0.002;
    for pass in 1..=8 {
        ctrl.set_coupling(0.0);
        let radius = 0.05 + 0.002 * pass as f64;
        let (mut err, mut max_err) = (0.0, 0.0f64);
        let mut samples = Vec::new();
        for k in 0..500 {
            let a = TAU * k as f64 / 500.0;
            let u = Vector2::new(radius * a.cos(), radius * a.sin());
            let c = lwpr.predict(&DVector::from_column_slice(u.as_slice())) + ctrl.coupling();
            let force = contact_force(c, &u);
            err += (force - ctrl.target_force).abs();
            max_err = max_err.max((force - ctrl.target_force).abs());
            ctrl.update(force, &u, dt);
            samples.push((u, c));
        }
        ctrl.end_pass();
        for (u, c) in &samples {
            lwpr.update(&DVector::from_column_slice(u.as_slice()), *c);
        }
        println!(
            "pass {pass}: mean |F - F_g| = {:.3} N, max {:.3} N, LWPR RFs {}",
            err / 500.0,
            max_err,
            lwpr.num_receptive_fields()
        );
    }
}
