//! Orientation DMP on unit quaternions and the orientation-relationship DMP
//! (q_follower = q_leader * q_rel).

use cc_dmp::orientation::{exp_map, log_map};
use cc_dmp::{OrientationRelationshipDmp, QuaternionDmp, QuaternionDmpConfig};
use nalgebra::{UnitQuaternion, Vector3};

fn main() {
    let start = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.0);
    let goal = UnitQuaternion::from_euler_angles(0.8, -0.4, 1.5);
    let mut dmp = QuaternionDmp::new(QuaternionDmpConfig::default());
    dmp.reset(&start, &Vector3::zeros(), &goal);
    println!(
        "orientation DMP toward a goal {:.3} rad away:",
        log_map(&(goal * start.inverse())).norm()
    );
    for _ in 0..5 {
        for _ in 0..200 {
            dmp.step(0.001);
        }
        let q = dmp.orientation();
        println!(
            "  t = {:.1} s  angle to goal {:.2e} rad  |q| - 1 = {:+.1e}",
            dmp.time(),
            log_map(&(goal * q.inverse())).norm(),
            q.into_inner().norm() - 1.0
        );
    }

    // Relationship: the follower keeps a tilted orientation relative to a leader.
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let leader_demo: Vec<_> = times.iter().map(|_| UnitQuaternion::identity()).collect();
    let follower_demo: Vec<_> = times
        .iter()
        .map(|&t| UnitQuaternion::from_euler_angles(0.5 * t, 0.0, 0.0))
        .collect();
    let mut rel = OrientationRelationshipDmp::from_demonstrations(
        times,
        &leader_demo,
        &follower_demo,
        QuaternionDmpConfig::default(),
    )
    .expect("valid demonstrations");
    let w_leader = Vector3::new(0.0, 0.0, 1.0);
    println!("relationship DMP under a leader spinning at 1 rad/s about z:");
    for step in 1..=1000 {
        rel.step(0.001);
        if step % 250 == 0 {
            let t = step as f64 * 0.001;
            let leader = exp_map(&(w_leader * t));
            let follower = rel.follower_orientation(&leader);
            let relative = leader.inverse() * follower;
            let (r, p, y) = relative.euler_angles();
            println!("  t = {t:.2} s  relative (roll, pitch, yaw) = ({r:.3}, {p:.3}, {y:.3})  follower ω = {:.3?}", rel.follower_angular_velocity(&leader, &w_leader).as_slice());
        }
    }
}
