//! LWPR on the 2-D cross function (reference library protocol with Gaussian noise): 20 epochs
//! of 1000 fresh samples, nMSE on the noise-free 41 × 41 grid. Run with `--release` for speed:
//! `cargo run -p cc-dmp --release --example lwpr_cross`.

use cc_dmp::{Lwpr, LwprConfig};
use nalgebra::DVector;

/// SplitMix64: a tiny seeded PRNG (same as the tests').
struct SplitMix64(u64);
impl SplitMix64 {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (1.0 - self.next(), self.next());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

fn cross(x1: f64, x2: f64) -> f64 {
    (-10.0 * x1 * x1)
        .exp()
        .max((-50.0 * x2 * x2).exp())
        .max(1.25 * (-5.0 * (x1 * x1 + x2 * x2)).exp())
}

fn main() {
    let mut rng = SplitMix64(1);
    let config = LwprConfig {
        init_d: 50.0,
        init_alpha: 250.0,
        w_gen: 0.2,
        ..Default::default()
    };
    let mut model = Lwpr::new(2, config);
    let grid: Vec<(f64, f64)> = (0..41)
        .flat_map(|i| (0..41).map(move |j| (-1.0 + 0.05 * i as f64, -1.0 + 0.05 * j as f64)))
        .collect();
    let targets: Vec<f64> = grid.iter().map(|&(a, b)| cross(a, b)).collect();
    let mean = targets.iter().sum::<f64>() / targets.len() as f64;
    let var = targets.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / targets.len() as f64;
    for epoch in 1..=20 {
        let mut train_se = 0.0;
        for _ in 0..1000 {
            let (x1, x2) = (2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0);
            let y = cross(x1, x2) + 0.1 * rng.normal();
            let yp = model.update(&DVector::from_vec(vec![x1, x2]), y);
            train_se += (y - yp).powi(2);
        }
        let mse = grid
            .iter()
            .zip(&targets)
            .map(|(&(a, b), y)| (y - model.predict(&DVector::from_vec(vec![a, b]))).powi(2))
            .sum::<f64>()
            / grid.len() as f64;
        println!(
            "epoch {epoch:2}  #data {:5}  #RFs {:3}  train MSE {:.4}  test nMSE {:.4}",
            model.num_data(),
            model.num_receptive_fields(),
            train_se / 1000.0,
            mse / var
        );
    }
    let (y, conf) = model.predict_with_confidence(&DVector::from_vec(vec![0.0, 0.0]));
    println!(
        "prediction at the origin: {y:.3} ± {conf:.3} (true {:.3})",
        cross(0.0, 0.0)
    );
}
