//! Discrete DMP (eq. 1/2): learn a minimum-jerk reach from a non-uniformly sampled
//! demonstration, reproduce it, then generalise to a new goal and a slower execution.

use cc_dmp::{Demonstration, DiscreteDmp, DiscreteDmpConfig};
use nalgebra::DVector;

fn main() {
    let start = DVector::from_vec(vec![0.4, -0.1, 0.3]);
    let goal = DVector::from_vec(vec![0.6, 0.2, 0.1]);
    let duration = 1.2;
    // Non-uniform timestamps, as a real recording would have.
    let times: Vec<f64> = (0..=240)
        .map(|k| duration * (k as f64 / 240.0).powf(1.1))
        .collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        let s = t / duration;
        &start + (&goal - &start) * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5))
    })
    .expect("valid demonstration");
    println!(
        "demonstration: {} samples over {:.2} s (non-uniform)",
        demo.len(),
        demo.duration()
    );

    let mut dmp = DiscreteDmp::from_demonstration(&demo, DiscreteDmpConfig::default());
    let reach = |t: f64| {
        let s = (t / duration).min(1.0);
        &start + (&goal - &start) * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5))
    };
    let dt = 0.002;
    let mut worst: f64 = 0.0;
    for _ in 0..(duration / dt).round() as usize {
        dmp.step(dt);
        worst = worst.max((dmp.position() - reach(dmp.time())).norm());
    }
    println!(
        "reproduction of a {:.3} m reach: max error {:.2e} m, final error {:.2e} m",
        (&goal - &start).norm(),
        worst,
        (dmp.position() - &goal).norm()
    );

    let new_goal = DVector::from_vec(vec![0.5, 0.4, 0.25]);
    dmp.set_tau(2.0 * duration);
    dmp.reset(&start, &DVector::zeros(3), &new_goal);
    println!("new goal, twice slower:");
    for _ in 0..6 {
        for _ in 0..(0.5 / dt) as usize {
            dmp.step(dt);
        }
        let p = dmp.position();
        println!(
            "  t = {:.1} s  y = ({:.3}, {:.3}, {:.3})  phase {:.3}",
            dmp.time(),
            p[0],
            p[1],
            p[2],
            dmp.phase()
        );
    }
}
