//! Periodic DMP: reproduction of a demonstrated closed pattern period after period, and
//! amplitude / frequency / anchor changes while running.

use approx::assert_abs_diff_eq;
use cc_dmp::{Demonstration, PeriodicDmp, PeriodicDmpConfig};
use nalgebra::DVector;
use std::f64::consts::TAU;

const PERIOD: f64 = 1.2;

/// A figure-eight wiping pattern around (0.4, 0.1, 0.05) m, 8 cm × 4 cm.
fn pattern(t: f64) -> DVector<f64> {
    let p = TAU * t / PERIOD;
    DVector::from_vec(vec![
        0.4 + 0.04 * p.sin(),
        0.1 + 0.02 * (2.0 * p).sin() + 0.005 * p.cos(),
        0.05,
    ])
}

fn learned() -> PeriodicDmp {
    // Two periods, non-uniform timestamps (spacing varies ±50 %).
    let mut times = vec![0.0];
    let mut k = 0usize;
    while *times.last().unwrap() < 2.0 * PERIOD {
        k += 1;
        let dt = 0.004 * (1.0 + 0.5 * (k as f64 * 1.7).sin());
        times.push(times.last().unwrap() + dt);
    }
    let demo = Demonstration::from_fn(times, 3, pattern).unwrap();
    PeriodicDmp::from_demonstration(&demo, PERIOD, PeriodicDmpConfig::default())
}

fn max_error_over(
    dmp: &mut PeriodicDmp,
    periods: f64,
    dt: f64,
    reference: impl Fn(f64) -> DVector<f64>,
) -> f64 {
    let t0 = dmp.time();
    let steps = (periods * dmp.period() / dt).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        dmp.step(dt);
        worst = worst.max((dmp.position() - reference(dmp.time() - t0)).norm());
    }
    worst
}

#[test]
fn reproduces_closed_pattern_period_after_period() {
    let mut dmp = learned();
    assert_abs_diff_eq!(dmp.period(), PERIOD, epsilon = 1e-12);
    let dt = 0.002;
    // Error in each of five periods separately: it must not grow from period to period.
    let mut per_period = Vec::new();
    for p in 0..5 {
        let offset = p as f64 * PERIOD;
        per_period.push(max_error_over(&mut dmp, 1.0, dt, |t| pattern(t + offset)));
    }
    println!("periodic reproduction: max error per period {per_period:?} m (pattern 8 cm wide)");
    // Kernel smoothing (50 von Mises kernels, h = 125) attenuates the second harmonic by ~1-2 %;
    // measured 0.70 mm on this 8 cm × 4 cm pattern, identical in every period; 1 mm bound.
    for e in &per_period {
        assert!(*e < 1e-3, "errors {per_period:?}");
    }
    assert!(
        per_period[4] <= per_period[0] * 1.05 + 1e-6,
        "error grows: {per_period:?}"
    );
}

#[test]
fn amplitude_frequency_and_anchor_change_while_running() {
    let mut dmp = learned();
    let dt = 0.002;
    let anchor = dmp.anchor().clone();
    max_error_over(&mut dmp, 2.0, dt, |_| DVector::zeros(3));

    // Amplitude ×1.5 at a phase boundary: after settling (3 periods), the deviation from the
    // anchor is 1.5× the demonstrated one (linear system). Same 1 mm × 1.5 bound as above.
    dmp.set_amplitude(1.5);
    let phase0 = dmp.phase();
    let t_shift = phase0 / TAU * PERIOD;
    max_error_over(&mut dmp, 3.0, dt, |_| DVector::zeros(3));
    let a = anchor.clone();
    let err = max_error_over(&mut dmp, 1.0, dt, |t| {
        &a + (pattern(t + t_shift) - &a) * 1.5
    });
    assert!(err < 1.5e-3, "amplitude error {err}");

    // Double the frequency: the pattern is traced in half the period.
    dmp.set_amplitude(1.0);
    dmp.set_period(PERIOD / 2.0);
    assert_abs_diff_eq!(dmp.period(), PERIOD / 2.0, epsilon = 1e-12);
    max_error_over(&mut dmp, 4.0, dt / 2.0, |_| DVector::zeros(3));
    let phase0 = dmp.phase();
    let err = max_error_over(&mut dmp, 1.0, dt / 2.0, |t| {
        pattern(2.0 * t + phase0 / TAU * PERIOD)
    });
    assert!(err < 1e-3, "frequency error {err}");

    // New anchor: the whole pattern translates.
    let shift = DVector::from_vec(vec![-0.2, 0.05, 0.1]);
    dmp.set_anchor(&(&anchor + &shift));
    max_error_over(&mut dmp, 4.0, dt / 2.0, |_| DVector::zeros(3));
    let phase0 = dmp.phase();
    let err = max_error_over(&mut dmp, 1.0, dt / 2.0, |t| {
        pattern(2.0 * t + phase0 / TAU * PERIOD) + &shift
    });
    assert!(err < 1e-3, "anchor error {err}");
}

/// The forcing term's memo (the value at the last phase evaluated) never outlives the
/// weights it was computed from: a DMP that learned and ran another pattern, then learned
/// this one, runs it bit for bit as a DMP that only ever learned this one (a stale memo
/// would serve the old pattern's forcing at phase 0, where `learn` resets to).
#[test]
fn relearning_leaves_no_forcing_of_the_old_weights() {
    let demo = |scale: f64| {
        let times: Vec<f64> = (0..=600).map(|k| k as f64 * 0.004).collect();
        Demonstration::from_fn(times, 3, |t| pattern(t) * scale).unwrap()
    };
    let mut fresh = PeriodicDmp::from_demonstration(&demo(1.0), PERIOD, Default::default());
    let mut relearned = PeriodicDmp::from_demonstration(&demo(3.0), PERIOD, Default::default());
    for _ in 0..137 {
        relearned.step(0.001);
    }
    // Back to phase 0, the phase `learn` resets to: the memo holds the old forcing there.
    let zeros = DVector::zeros(3);
    relearned.reset(&pattern(0.0), &zeros, 0.0);
    relearned.learn(&demo(1.0), PERIOD);
    for _ in 0..500 {
        fresh.step(0.001);
        relearned.step(0.001);
        let bits = |d: &PeriodicDmp| {
            let mut v: Vec<u64> = d.position().iter().map(|x| x.to_bits()).collect();
            v.extend(d.acceleration().iter().map(|x| x.to_bits()));
            v
        };
        assert_eq!(bits(&fresh), bits(&relearned));
    }
}
