//! CC-DMP: a wiping pattern learned in a surface frame follows the surface as it translates
//! and rotates; a virtual leader smooths a jump in the perceived surface pose.

use cc_dmp::{
    CcDmp, Demonstration, LeaderState, PeriodicDmp, PeriodicDmpConfig, VirtualLeader,
    VirtualLeaderConfig,
};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::TAU;

fn main() {
    let period = 1.0;
    let times: Vec<f64> = (0..=400).map(|k| 2.0 * period * k as f64 / 400.0).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        let p = TAU * t / period;
        DVector::from_vec(vec![0.04 * p.cos(), 0.02 * p.sin(), 0.0])
    })
    .expect("valid demonstration");
    let pattern = PeriodicDmp::from_demonstration(&demo, period, PeriodicDmpConfig::default());

    let surface_at = |t: f64| {
        Isometry3::from_parts(
            Translation3::new(0.5 + 0.05 * t, 0.0, 0.4),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.3 * t, 0.2 * t)),
        )
    };
    let dt = 0.001;
    let mut virtual_leader = VirtualLeader::new(surface_at(0.0), VirtualLeaderConfig::default());
    let mut wiping = CcDmp::new(pattern, LeaderState::at_rest(surface_at(0.0)));
    let mut max_acc: f64 = 0.0;
    for k in 1..=4000 {
        let t = k as f64 * dt;
        // The perceived surface jumps by 5 cm at t = 2 s (e.g. a tracking glitch).
        let mut perceived = surface_at(t);
        if t >= 2.0 {
            perceived.translation.vector.x += 0.05;
        }
        let leader = *virtual_leader.step(
            dt,
            &perceived,
            &Vector3::new(0.05, 0.0, 0.0),
            &Vector3::zeros(),
        );
        let world = wiping.step(dt, &leader, &Vector3::zeros());
        max_acc = max_acc.max(world.acceleration.norm());
        if k % 500 == 0 {
            let local = wiping.local();
            println!(
                "t = {t:.1} s  local ({:+.3}, {:+.3}, {:+.3})  world ({:+.3}, {:+.3}, {:+.3})  |a_w| = {:.2} m/s²",
                local.position.x, local.position.y, local.position.z,
                world.position.x, world.position.y, world.position.z,
                world.acceleration.norm()
            );
        }
    }
    println!("max world acceleration over the run (jump included): {max_acc:.2} m/s²");
}
