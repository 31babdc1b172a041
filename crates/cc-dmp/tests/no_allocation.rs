//! The step functions allocate nothing: a counting global allocator records the allocations
//! made on this thread while each step runs. (One test in this binary, so nothing else
//! allocates concurrently on the counted thread.)

use cc_dmp::{
    CcDmp, Demonstration, DiscreteDmp, DiscreteDmpConfig, ForceController, ForceInterpolator,
    ForceRateEstimator, Integrator, KernelCoupling, LeaderState, Lwpr, LwprConfig, PeriodicDmp,
    PeriodicDmpConfig, QuaternionDmp, QuaternionDmpConfig, VirtualLeader, VirtualLeaderConfig,
};
use nalgebra::{DVector, Isometry3, UnitQuaternion, Vector2, Vector3};
#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn step_functions_do_not_allocate() {
    // The counter works: a heap allocation is seen.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
    let periodic = dmps_do_not_allocate();
    leaders_do_not_allocate(&periodic);
    couplings_do_not_allocate();
    lwpr_does_not_allocate();
}

/// The discrete (both integrators), periodic and orientation DMPs' steps; returns the
/// periodic DMP for the CC-DMP's follower.
fn dmps_do_not_allocate() -> PeriodicDmp {
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        DVector::from_vec(vec![t * t, t.sin(), 0.1 * t])
    })
    .unwrap();
    for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
        let mut dmp = DiscreteDmp::from_demonstration(
            &demo,
            DiscreteDmpConfig {
                integrator,
                ..Default::default()
            },
        );
        let goal = DVector::from_vec(vec![1.0, 0.5, 0.2]);
        let goal_velocity = DVector::from_vec(vec![0.1, 0.0, 0.0]);
        let coupling = [0.0, 0.0, -1.0];
        let mut velocity = [0.0; 3];
        let n = allocations(|| {
            for _ in 0..10 {
                dmp.set_goal(&goal, &goal_velocity);
                dmp.step(0.001);
                dmp.step_with_coupling(0.001, &coupling, 0.5);
                dmp.velocity_into(&mut velocity);
            }
        });
        assert_eq!(n, 0, "DiscreteDmp ({integrator:?})");
    }

    let mut periodic = PeriodicDmp::from_demonstration(&demo, 1.0, PeriodicDmpConfig::default());
    assert_eq!(
        allocations(|| (0..10).for_each(|_| periodic.step_with_coupling(
            0.001,
            &[0.0, 0.0, 1.0],
            1.0
        ))),
        0,
        "PeriodicDmp"
    );

    let mut quaternion = QuaternionDmp::new(QuaternionDmpConfig::default());
    quaternion.reset(
        &UnitQuaternion::identity(),
        &Vector3::zeros(),
        &UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1),
    );
    assert_eq!(
        allocations(|| (0..10).for_each(|_| quaternion.step(0.001))),
        0,
        "QuaternionDmp"
    );
    periodic
}

/// The CC-DMP's step with a rotating leader, and the virtual leader's.
fn leaders_do_not_allocate(periodic: &PeriodicDmp) {
    let mut cc = CcDmp::new(periodic.clone(), LeaderState::default());
    let leader = LeaderState {
        angular_velocity: Vector3::new(0.1, 0.2, 0.3),
        ..LeaderState::default()
    };
    assert_eq!(
        allocations(|| {
            for _ in 0..10 {
                cc.step(0.001, &leader, &Vector3::new(0.0, 0.0, -1.0));
            }
        }),
        0,
        "CcDmp"
    );

    let mut virtual_leader =
        VirtualLeader::new(Isometry3::identity(), VirtualLeaderConfig::default());
    let perceived = Isometry3::translation(0.1, 0.0, 0.0);
    assert_eq!(
        allocations(|| {
            for _ in 0..10 {
                virtual_leader.step(0.001, &perceived, &Vector3::zeros(), &Vector3::zeros());
            }
        }),
        0,
        "VirtualLeader"
    );
}

/// The kernel coupling's evaluation and the force controller's update (both rate
/// estimators).
fn couplings_do_not_allocate() {
    let coupling = KernelCoupling::on_grid(&[-0.1, -0.1], &[0.1, 0.1], &[5, 5], 1.0, 3);
    let mut out = [0.0; 3];
    assert_eq!(
        allocations(|| coupling.evaluate_into(&[0.01, 0.02], &mut out)),
        0,
        "KernelCoupling"
    );

    let interpolator = ForceInterpolator::on_grid(
        Vector2::new(-0.1, -0.1),
        Vector2::new(0.1, 0.1),
        11,
        11,
        1.0,
    );
    for estimator in [
        ForceRateEstimator::FilteredDifference {
            time_constant: 0.02,
        },
        ForceRateEstimator::Interpolated {
            interpolator,
            pass_duration: 1.0,
        },
    ] {
        let mut ctrl = ForceController::new(0.01, 1.0, 0.02, 5.0, estimator);
        let n = allocations(|| {
            for k in 0..10 {
                ctrl.update(
                    4.0 + 0.1 * k as f64,
                    &Vector2::new(0.01 * k as f64, 0.0),
                    0.001,
                );
            }
            ctrl.end_pass();
        });
        assert_eq!(n, 0, "ForceController");
    }
}

/// LWPR's update inside the covered input range, and its predictions.
fn lwpr_does_not_allocate() {
    // LWPR update allocates only when it creates a receptive field: after the model covers
    // the input range, updates inside it allocate nothing.
    let mut model = Lwpr::new(2, LwprConfig::default());
    for k in 0..2000 {
        let x = DVector::from_vec(vec![(k as f64 * 0.37).sin(), (k as f64 * 0.73).cos()]);
        model.update(&x, x[0] * x[1]);
    }
    let x = DVector::from_vec(vec![0.2, 0.3]);
    let rfs = model.num_receptive_fields();
    let n = allocations(|| {
        model.update(&x, 0.06);
    });
    assert_eq!(model.num_receptive_fields(), rfs);
    assert_eq!(n, 0, "Lwpr::update");
    // Prediction (what a control loop calls every tick) allocates nothing either.
    let mut y = 0.0;
    let n = allocations(|| {
        y += model.predict(&x);
        y += model.predict_with_confidence(&x).0;
        y += model.predict_with_support(&x).0;
    });
    assert!(y.is_finite());
    assert_eq!(n, 0, "Lwpr::predict");
}
