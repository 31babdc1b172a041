//! Periodic DMP: learn a wiping pattern from a CSV demonstration (t,x,y,z), then change its
//! amplitude, frequency and anchor while it runs.

use cc_dmp::{Demonstration, PeriodicDmp, PeriodicDmpConfig};
use nalgebra::DVector;
use std::f64::consts::TAU;

fn main() {
    // A recording as CSV text: two periods of a figure-eight, 1.5 s per period.
    let period = 1.5;
    let mut csv = String::from("t,x,y,z\n");
    for k in 0..=600 {
        let t = 2.0 * period * k as f64 / 600.0;
        let p = TAU * t / period;
        csv += &format!(
            "{t},{},{},{}\n",
            0.05 * p.sin(),
            0.03 * (2.0 * p).sin(),
            0.0
        );
    }
    let demo = Demonstration::from_csv_str(&csv).expect("valid CSV");
    let mut dmp = PeriodicDmp::from_demonstration(&demo, period, PeriodicDmpConfig::default());
    let a = dmp.anchor();
    println!(
        "learned: period {:.2} s, anchor ({:.3}, {:.3}, {:.3})",
        dmp.period(),
        a[0],
        a[1],
        a[2]
    );

    let dt = 0.002;
    let run = |dmp: &mut PeriodicDmp, label: &str| {
        let (mut min_x, mut max_x, mut min_y, mut max_y) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for _ in 0..((3.0 * dmp.period()) / dt) as usize {
            dmp.step(dt);
            if dmp.time() > 0.0 {
                let p = dmp.position();
                (min_x, max_x, min_y, max_y) = (
                    min_x.min(p[0]),
                    max_x.max(p[0]),
                    min_y.min(p[1]),
                    max_y.max(p[1]),
                );
            }
        }
        println!("{label:<28} x ∈ [{min_x:+.3}, {max_x:+.3}]  y ∈ [{min_y:+.3}, {max_y:+.3}]  period {:.2} s", dmp.period());
    };
    run(&mut dmp, "as demonstrated:");
    dmp.set_amplitude(2.0);
    run(&mut dmp, "amplitude x2:");
    dmp.set_frequency(2.0 * TAU / period);
    run(&mut dmp, "amplitude x2, frequency x2:");
    dmp.set_anchor(&DVector::from_vec(vec![0.2, -0.1, 0.0]));
    run(&mut dmp, "anchor moved to (0.2, -0.1):");
}
