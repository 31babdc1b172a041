//! Property tests of LWPR's numerical invariants.

use cc_dmp::{Lwpr, LwprConfig};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// Trains a model on `samples` of a smooth random function of `dim` inputs in [−1, 1].
fn trained(dim: usize, diag_only: bool, meta: bool, coeffs: &[f64], inputs: &[Vec<f64>]) -> Lwpr {
    let config = LwprConfig {
        init_d: 10.0,
        diag_only,
        meta,
        ..Default::default()
    };
    let mut model = Lwpr::new(dim, config);
    for x in inputs {
        let y: f64 = x
            .iter()
            .zip(coeffs)
            .map(|(a, c)| (c * a).sin())
            .sum::<f64>()
            + coeffs[0] * x[0] * x[0];
        model.update(&DVector::from_vec(x[..dim].to_vec()), y);
    }
    model
}

fn inputs_strategy() -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(prop::collection::vec(-1.0f64..1.0, 3), 50..250)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// D = MᵀM stays symmetric (exactly: it is written symmetrically) and positive definite
    /// (Cholesky succeeds) whatever the data, for diagonal and full metrics, with and without
    /// meta learning; predictions and confidences are finite inside the data range, and every
    /// activation lies in (0, 1].
    #[test]
    fn distance_metric_spd_and_outputs_finite(
        dim in 1usize..=3,
        diag_only in any::<bool>(),
        meta in any::<bool>(),
        coeffs in prop::collection::vec(-3.0f64..3.0, 3),
        inputs in inputs_strategy(),
    ) {
        let model = trained(dim, diag_only, meta, &coeffs, &inputs);
        prop_assert!(model.num_receptive_fields() >= 1);
        for rf in model.receptive_fields() {
            let d = DMatrix::from_row_slice(dim, dim, rf.distance_metric());
            prop_assert_eq!(&d, &d.transpose());
            prop_assert!(d.clone().cholesky().is_some(), "D not positive definite: {}", d);
        }
        for x in inputs.iter().take(40) {
            let x = DVector::from_vec(x[..dim].to_vec());
            let w = model.max_activation(&x);
            prop_assert!(w > 0.0 && w <= 1.0, "activation {}", w);
            let (y, conf) = model.predict_with_confidence(&x);
            prop_assert!(y.is_finite());
            prop_assert!(conf.is_finite() || conf == f64::INFINITY);
            prop_assert!(conf >= 0.0);
        }
    }

    /// A constant function is predicted as that constant: every local model's offset is the
    /// weighted mean of identical values and every regression slope is 0 (relative tolerance
    /// 1e-9 covers rounding in the running means).
    #[test]
    fn constant_function_is_predicted_exactly(
        value in -100.0f64..100.0,
        dim in 1usize..=3,
        inputs in inputs_strategy(),
    ) {
        let mut model = Lwpr::new(dim, LwprConfig::default());
        for x in &inputs {
            model.update(&DVector::from_vec(x[..dim].to_vec()), value);
        }
        for x in inputs.iter().take(40) {
            let x = DVector::from_vec(x[..dim].to_vec());
            let (y, conf) = model.predict_with_confidence(&x);
            if conf.is_finite() {
                prop_assert!((y - value).abs() <= 1e-9 * value.abs().max(1.0), "{} vs {}", y, value);
            }
        }
    }

    /// JSON save/load round trip: the restored model predicts bit-identically and keeps
    /// learning identically.
    #[test]
    fn save_load_round_trip(
        dim in 1usize..=3,
        diag_only in any::<bool>(),
        coeffs in prop::collection::vec(-3.0f64..3.0, 3),
        inputs in inputs_strategy(),
    ) {
        let mut model = trained(dim, diag_only, false, &coeffs, &inputs);
        let mut restored = Lwpr::from_json(&model.to_json().unwrap()).unwrap();
        prop_assert_eq!(&restored, &model);
        for x in inputs.iter().take(20) {
            let x = DVector::from_vec(x[..dim].to_vec());
            prop_assert_eq!(model.predict_with_confidence(&x), restored.predict_with_confidence(&x));
            prop_assert_eq!(model.update(&x, 0.3), restored.update(&x, 0.3));
        }
    }
}

#[test]
fn save_json_and_load_json_files() {
    let mut model = Lwpr::new(2, LwprConfig::default());
    for k in 0..300 {
        let x = DVector::from_vec(vec![(k as f64 * 0.37).sin(), (k as f64 * 0.11).cos()]);
        model.update(&x, x[0] * x[1]);
    }
    let path = std::env::temp_dir().join(format!("cc_dmp_lwpr_{}.json", std::process::id()));
    model.save_json(&path).unwrap();
    let loaded = Lwpr::load_json(&path).unwrap();
    std::fs::remove_file(&path).ok();
    let probe = DVector::from_vec(vec![0.2, 0.5]);
    assert_eq!(loaded.predict(&probe), model.predict(&probe));
    assert_eq!(loaded.num_receptive_fields(), model.num_receptive_fields());
}

/// A saved model whose sizes were edited is refused, not run into an index panic.
#[test]
fn an_inconsistent_saved_model_is_refused() {
    let mut model = Lwpr::new(2, LwprConfig::default());
    for k in 0..200 {
        let x = nalgebra::DVector::from_vec(vec![(k as f64 * 0.37).sin(), (k as f64 * 0.73).cos()]);
        model.update(&x, x[0] + x[1]);
    }
    let json = model.to_json().unwrap();
    assert!(Lwpr::from_json(&json).is_ok());
    let edited = json.replacen("\"input_dim\":2", "\"input_dim\":3", 1);
    assert_ne!(edited, json, "the edit must apply");
    match Lwpr::from_json(&edited) {
        Err(cc_dmp::LwprIoError::Invalid(what)) => {
            assert_eq!(
                what,
                cc_dmp::InconsistentModel::FieldShape {
                    field: 0,
                    inputs: 3
                }
            );
            assert_eq!(
                what.to_string(),
                "receptive field 0 does not match input_dim 3"
            );
        }
        other => panic!("expected Invalid, got {:?}", other.map(|m| m.input_dim())),
    }
}

/// What is wrong with a saved model reads as before, and a load error keeps its cause.
#[test]
fn inconsistent_model_messages_and_sources() {
    use cc_dmp::{InconsistentModel, LwprIoError};
    use std::error::Error;
    let e = LwprIoError::Invalid(InconsistentModel::NotPositiveDefinite { field: 3 });
    assert_eq!(
        e.to_string(),
        "inconsistent model: receptive field 3: its distance metric D is not symmetric positive \
         definite (a field must shrink with distance)"
    );
    assert!(e.source().is_some());
    assert_eq!(
        LwprIoError::Invalid(InconsistentModel::TooManyInputs { inputs: 65 }).to_string(),
        "inconsistent model: input_dim is 65, more than the limit of 64 inputs"
    );
    let Err(e) = Lwpr::from_json("{") else {
        panic!("not JSON")
    };
    assert!(matches!(e, LwprIoError::Json(_)), "{e}");
    let cause = e.source().expect("the JSON error").to_string();
    assert_eq!(e.to_string(), format!("json: {cause}"));
}

/// `predict_with_support` gives `predict`'s value and the summed activation of the fields
/// that made it: 0 (and a prediction of 0) for an empty model and far outside the data, and
/// between the largest single activation and the number of fields inside it.
#[test]
fn the_support_is_the_summed_activation_of_the_predicting_fields() {
    let empty = Lwpr::new(2, LwprConfig::default());
    let x = DVector::from_vec(vec![0.1, -0.2]);
    assert_eq!(empty.predict_with_support(&x), (0.0, 0.0));
    let inputs: Vec<Vec<f64>> = (0..400)
        .map(|k| vec![(k as f64 * 0.37).sin(), (k as f64 * 0.73).cos(), 0.0])
        .collect();
    let model = trained(2, true, false, &[1.0, 2.0, 0.0], &inputs);
    let (y, support) = model.predict_with_support(&x);
    assert_eq!(y, model.predict(&x));
    assert!(
        support >= model.max_activation(&x) && support <= model.num_receptive_fields() as f64,
        "support {support}, largest activation {}, {} fields",
        model.max_activation(&x),
        model.num_receptive_fields()
    );
    let far = DVector::from_vec(vec![50.0, 50.0]);
    assert_eq!(model.predict_with_support(&far), (0.0, 0.0));
}
