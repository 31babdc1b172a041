//! LWPR on the standard benchmark functions of the LWPR literature. Protocols (samples, epochs,
//! seeds, configuration) and the measured figures are recorded in `LWPR_RESULTS.md`; run with
//! `cargo test -p cc-dmp --test lwpr_benchmarks -- --nocapture` to print them.
//!
//! Thresholds are about twice the measured errors (deterministic, seeded runs), far below the
//! nMSE of 1 of a constant predictor, so a regression in any part of the algorithm (PLS,
//! distance metric, RF allocation) trips them.

mod common;

use cc_dmp::{Lwpr, LwprConfig};
use common::{cross, wave, SplitMix64};
use nalgebra::DVector;

/// Normalised mean squared error: MSE / variance of the targets.
fn nmse(targets: &[f64], predictions: &[f64]) -> f64 {
    let n = targets.len() as f64;
    let mean = targets.iter().sum::<f64>() / n;
    let var = targets.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n;
    let mse = targets
        .iter()
        .zip(predictions)
        .map(|(y, p)| (y - p).powi(2))
        .sum::<f64>()
        / n;
    mse / var
}

/// nMSE of `model` on the noise-free 41 × 41 grid over [−1, 1]² (spacing 0.05), with the grid
/// point mapped to the model input by `embed`.
fn cross_grid_nmse(model: &Lwpr, mut embed: impl FnMut(f64, f64) -> DVector<f64>) -> f64 {
    let mut targets = Vec::new();
    let mut predictions = Vec::new();
    for i in 0..41 {
        for j in 0..41 {
            let (x1, x2) = (-1.0 + 0.05 * i as f64, -1.0 + 0.05 * j as f64);
            targets.push(cross(x1, x2));
            predictions.push(model.predict(&embed(x1, x2)));
        }
    }
    nmse(&targets, &predictions)
}

#[test]
fn lwpr_1d_reference_example() {
    // Reference library 1-D example: y = 5 + 10 sin(7.8 ln(1+x)) / (1 + 0.1 x²) on [0, 10] with
    // heteroscedastic noise 0.1·x·N(0,1); 500 samples, 20 shuffled epochs; init_D = 20,
    // init_alpha = 40, penalty = 1e-4 (as in the example), seed 5.
    let mut rng = SplitMix64::new(5);
    let config = LwprConfig {
        init_d: 20.0,
        init_alpha: 40.0,
        penalty: 1e-4,
        ..Default::default()
    };
    let mut model = Lwpr::new(1, config);
    let mut train: Vec<(f64, f64)> = (0..500)
        .map(|_| {
            let x = rng.range(0.0, 10.0);
            (x, 5.0 + wave(x) + 0.1 * x * rng.normal())
        })
        .collect();
    for _ in 0..20 {
        rng.shuffle(&mut train);
        for (x, y) in &train {
            model.update(&DVector::from_element(1, *x), *y);
        }
    }
    let xs: Vec<f64> = (0..500).map(|k| 10.0 * k as f64 / 499.0).collect();
    let targets: Vec<f64> = xs.iter().map(|&x| 5.0 + wave(x)).collect();
    let predictions: Vec<f64> = xs
        .iter()
        .map(|&x| model.predict(&DVector::from_element(1, x)))
        .collect();
    let e = nmse(&targets, &predictions);
    println!(
        "LWPR 1-D: nMSE {e:.4} with {} RFs",
        model.num_receptive_fields()
    );
    // Measured: nMSE 0.0085, 21 RFs.
    assert!(e < 0.02, "nMSE {e}");
    assert!((10..=40).contains(&model.num_receptive_fields()));
}

#[test]
fn lwpr_cross_2d() {
    // Reference C example protocol with Gaussian noise: 20 epochs of 1000 fresh samples
    // x ~ U[−1,1]², y = cross(x) + N(0, 0.1²); init_D = 50·I, init_alpha = 250, w_gen = 0.2,
    // other parameters default (diag_only, no meta); seed 1.
    let mut rng = SplitMix64::new(1);
    let config = LwprConfig {
        init_d: 50.0,
        init_alpha: 250.0,
        w_gen: 0.2,
        ..Default::default()
    };
    let mut model = Lwpr::new(2, config);
    for _ in 0..20 {
        for _ in 0..1000 {
            let (x1, x2) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            model.update(
                &DVector::from_vec(vec![x1, x2]),
                cross(x1, x2) + 0.1 * rng.normal(),
            );
        }
    }
    let e = cross_grid_nmse(&model, |a, b| DVector::from_vec(vec![a, b]));
    println!(
        "LWPR cross 2-D: nMSE {e:.4} with {} RFs",
        model.num_receptive_fields()
    );
    // Measured: nMSE 0.025, 59 RFs.
    assert!(e < 0.05, "nMSE {e}");
    assert!((30..=100).contains(&model.num_receptive_fields()));
}

#[test]
fn lwpr_cross_2d_full_metric_with_meta_learning() {
    // Same function, a fixed set of 1000 noisy samples shuffled over 20 epochs (seed 7), full
    // distance metric and meta learning (as in the reference 2-D/n-D Matlab tests).
    let mut rng = SplitMix64::new(7);
    let config = LwprConfig {
        init_d: 50.0,
        init_alpha: 250.0,
        w_gen: 0.2,
        diag_only: false,
        meta: true,
        ..Default::default()
    };
    let mut model = Lwpr::new(2, config);
    let mut train: Vec<(DVector<f64>, f64)> = (0..1000)
        .map(|_| {
            let (x1, x2) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            (
                DVector::from_vec(vec![x1, x2]),
                cross(x1, x2) + 0.1 * rng.normal(),
            )
        })
        .collect();
    for _ in 0..20 {
        rng.shuffle(&mut train);
        for (x, y) in &train {
            model.update(x, *y);
        }
    }
    let e = cross_grid_nmse(&model, |a, b| DVector::from_vec(vec![a, b]));
    println!(
        "LWPR cross 2-D (full D, meta): nMSE {e:.4} with {} RFs",
        model.num_receptive_fields()
    );
    // Measured: nMSE 0.024, 55 RFs.
    assert!(e < 0.05, "nMSE {e}");
    assert!((30..=100).contains(&model.num_receptive_fields()));
}

/// 10-D input: (x1, x2), 4 redundant inputs (unit-norm linear combinations of x1, x2) and 4
/// irrelevant inputs N(0, 0.05²).
fn embed_10d(x1: f64, x2: f64, rng: &mut SplitMix64) -> DVector<f64> {
    let mut v = vec![x1, x2];
    for k in 0..4 {
        let angle = 0.7 * k as f64 + 0.3;
        v.push(angle.cos() * x1 + angle.sin() * x2);
    }
    for _ in 0..4 {
        v.push(0.05 * rng.normal());
    }
    DVector::from_vec(v)
}

#[test]
fn lwpr_cross_embedded_in_10d() {
    // Cross function behind 4 redundant and 4 irrelevant inputs: 1000 noisy samples (seed 7),
    // 5 shuffled epochs; init_D = 25·I (the redundant inputs count the x1-x2 distance about
    // three times), init_alpha = 250, w_gen = 0.2, diag_only. PLS must find the 2-D structure.
    let mut rng = SplitMix64::new(7);
    let config = LwprConfig {
        init_d: 25.0,
        init_alpha: 250.0,
        w_gen: 0.2,
        ..Default::default()
    };
    let mut model = Lwpr::new(10, config);
    let mut train: Vec<(DVector<f64>, f64)> = (0..1000)
        .map(|_| {
            let (x1, x2) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            (
                embed_10d(x1, x2, &mut rng),
                cross(x1, x2) + 0.1 * rng.normal(),
            )
        })
        .collect();
    for _ in 0..5 {
        rng.shuffle(&mut train);
        for (x, y) in &train {
            model.update(x, *y);
        }
    }
    let mut test_rng = SplitMix64::new(99);
    let e = cross_grid_nmse(&model, |a, b| embed_10d(a, b, &mut test_rng));
    let projections: usize = model
        .receptive_fields()
        .iter()
        .map(cc_dmp::ReceptiveField::num_projections)
        .max()
        .unwrap_or(0);
    println!(
        "LWPR cross 10-D: nMSE {e:.4} with {} RFs (max {projections} projections)",
        model.num_receptive_fields()
    );
    // Measured: nMSE 0.036, 81 RFs, at most 2 PLS projections per RF.
    assert!(e < 0.06, "nMSE {e}");
    assert!(model.num_receptive_fields() <= 150);
}
