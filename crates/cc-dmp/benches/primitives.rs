//! Criterion benchmarks: one control step of each primitive and LWPR update/predict at 2-D
//! input. `cargo bench -p cc-dmp --bench primitives -- --warm-up-time 1 --measurement-time 2`

use cc_dmp::{
    CcDmp, Demonstration, DiscreteDmp, DiscreteDmpConfig, Integrator, LeaderState, Lwpr,
    LwprConfig, PeriodicDmp, PeriodicDmpConfig,
};
use criterion::{black_box, criterion_main, Criterion};
use nalgebra::{DVector, Isometry3, Vector3};
use std::f64::consts::TAU;

fn reach_dmp(integrator: Integrator) -> DiscreteDmp {
    let times: Vec<f64> = (0..=200).map(|k| k as f64 * 0.005).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        DVector::from_vec(vec![t * t, (3.0 * t).sin(), 0.2 * t])
    })
    .unwrap();
    DiscreteDmp::from_demonstration(
        &demo,
        DiscreteDmpConfig {
            integrator,
            ..Default::default()
        },
    )
}

fn wiping_dmp() -> PeriodicDmp {
    let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.005).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        DVector::from_vec(vec![0.04 * (TAU * t).cos(), 0.02 * (TAU * t).sin(), 0.0])
    })
    .unwrap();
    PeriodicDmp::from_demonstration(&demo, 1.0, PeriodicDmpConfig::default())
}

fn benches(c: &mut Criterion) {
    for (name, integrator) in [
        ("discrete_dmp_step_rk4_3d_50basis", Integrator::Rk4),
        (
            "discrete_dmp_step_euler_3d_50basis",
            Integrator::SemiImplicitEuler,
        ),
    ] {
        let mut dmp = reach_dmp(integrator);
        c.bench_function(name, |b| {
            b.iter(|| {
                if dmp.phase() < 1e-3 {
                    let start = dmp.position().into_owned();
                    let goal = dmp.goal().clone();
                    dmp.reset(&start, &DVector::zeros(3), &goal);
                }
                dmp.step(black_box(0.001));
            });
        });
    }

    let mut wiping = CcDmp::new(wiping_dmp(), LeaderState::at_rest(Isometry3::identity()));
    let leader = LeaderState {
        angular_velocity: Vector3::new(0.1, 0.2, 0.3),
        linear_velocity: Vector3::new(0.05, 0.0, 0.0),
        ..LeaderState::at_rest(Isometry3::translation(0.5, 0.0, 0.4))
    };
    let coupling = Vector3::new(0.0, 0.0, -1.0);
    c.bench_function("ccdmp_step_periodic_rk4_50basis", |b| {
        b.iter(|| black_box(wiping.step(black_box(0.001), &leader, &coupling)));
    });

    // LWPR on the cross function, trained first (≈ 60 RFs), then timed.
    let mut model = Lwpr::new(
        2,
        LwprConfig {
            init_d: 50.0,
            init_alpha: 250.0,
            w_gen: 0.2,
            ..Default::default()
        },
    );
    let mut seed = 1u64;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let cross = |a: f64, b: f64| {
        (-10.0 * a * a)
            .exp()
            .max((-50.0 * b * b).exp())
            .max(1.25 * (-5.0 * (a * a + b * b)).exp())
    };
    for _ in 0..10_000 {
        let (a, b) = (uniform(), uniform());
        model.update(&DVector::from_vec(vec![a, b]), cross(a, b));
    }
    println!(
        "LWPR model for the benchmark: {} receptive fields",
        model.num_receptive_fields()
    );
    let x = DVector::from_vec(vec![0.3, -0.2]);
    c.bench_function("lwpr_predict_2d", |b| {
        b.iter(|| black_box(model.predict(black_box(&x))));
    });
    c.bench_function("lwpr_predict_with_confidence_2d", |b| {
        b.iter(|| black_box(model.predict_with_confidence(black_box(&x))));
    });
    let mut trained = model.clone();
    let mut xs = DVector::zeros(2);
    c.bench_function("lwpr_update_2d", |b| {
        b.iter(|| {
            xs[0] = uniform();
            xs[1] = uniform();
            black_box(trained.update(&xs, cross(xs[0], xs[1])))
        });
    });
}

/// The benchmark group `criterion_main!` runs: every benchmark of this file, configured from
/// the command line (what `criterion_group!` would generate, with a doc comment).
fn primitives() {
    let mut criterion = Criterion::default().configure_from_args();
    benches(&mut criterion);
}

criterion_main!(primitives);
