//! The sensor chain runs every control tick, so it allocates nothing: `Sensors::measure`
//! under the realistic preset (noise, bias, drift, quantisation, held samples, latency
//! histories, tracker velocity) and `CommandDelay::send`. Counted by a global allocator on
//! this thread. No MuJoCo model is needed: the chain works on an `Observation`.

#[path = "../../cc-dmp/tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

use control_loop::{CommandDelay, JointVector, Observation, SensingConfig, Sensors};
use nalgebra::{Isometry3, Vector3};

#[test]
fn the_sensor_chain_and_the_fieldbus_do_not_allocate() {
    let dt = 0.001;
    let mut sensors = Sensors::new(SensingConfig::realistic(), dt);
    let mut obs = Observation::default();
    sensors.start_execution(&obs);
    let mut bus = CommandDelay::new(1);
    bus.start_execution(&JointVector::zeros());
    let mut sink = 0.0;
    let n = allocations(|| {
        for k in 0..2000 {
            obs.time = k as f64 * dt;
            obs.wrist_force = Vector3::new(0.1, -0.2, 3.0 + (k as f64 * 0.01).sin());
            obs.surface.pose = Isometry3::translation(0.55, 0.0, 0.55 + 1e-5 * k as f64);
            obs.q[3] = -2.0 + 1e-4 * k as f64;
            sensors.measure(&mut obs);
            sink += bus.send(&JointVector::repeat(obs.wrist_force.z))[0];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "the sensor chain allocated {n} times in 2000 ticks");
}
