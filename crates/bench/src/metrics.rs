//! Metrics of a run, all computed from the ground-truth contact force (MuJoCo's), with a
//! `_sensor` twin from the wrist reading the controller sees.

use serde::Serialize;

use crate::runner::TickRecord;

/// One run's summary, as written to `summary.csv` (one header, one row).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Target force (N).
    pub force_target: f64,
    /// RMS of `force_contact - force_target` over the metric window (N): the ticks from
    /// first contact plus the settle time to the end.
    pub force_rmse: f64,
    /// The same with the wrist sensor's normal force (N).
    pub force_rmse_sensor: f64,
    /// Mean contact force over the last second of the run (N).
    pub force_final_mean: f64,
    /// `force_final_mean - force_target` (N): the steady-state error.
    pub steady_state_error: f64,
    /// Largest contact force over the whole run (N).
    pub force_max: f64,
    /// Fraction of the metric window without contact.
    pub contact_loss_fraction: f64,
    /// RMS of `force_sensor - force_contact` over the metric window (N): how well the
    /// gravity-compensated wrist reading agrees with the physics.
    pub sensor_vs_contact_rmse: f64,
    /// Time of the first contact (s); NaN if none.
    pub first_contact_s: f64,
    /// Start of the metric window (s).
    pub metrics_from_s: f64,
    /// Physics steps taken.
    pub steps: usize,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the simulation loop (s).
    pub wall_time_s: f64,
    /// Why the run stopped early; empty when it completed.
    pub stopped_reason: String,
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in values {
        sum += v * v;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

/// Computes the summary of `records`.
pub fn summarize(
    scenario: &str,
    records: &[TickRecord],
    settle_time_s: f64,
    steps: usize,
    sim_time_s: f64,
    wall_time_s: f64,
    stopped_reason: String,
) -> Summary {
    let target = records.first().map_or(f64::NAN, |r| r.force_target);
    let first_contact = records.iter().find(|r| r.in_contact == 1).map(|r| r.t);
    let from = first_contact.map_or(f64::INFINITY, |t| t + settle_time_s);
    let window: Vec<&TickRecord> = records.iter().filter(|r| r.t >= from).collect();
    let end = records.last().map_or(0.0, |r| r.t);
    let last_second: Vec<f64> = window
        .iter()
        .filter(|r| r.t > end - 1.0)
        .map(|r| r.force_contact)
        .collect();
    let final_mean = if last_second.is_empty() {
        f64::NAN
    } else {
        last_second.iter().sum::<f64>() / last_second.len() as f64
    };
    let mut stopped_reason = stopped_reason;
    if first_contact.is_none() && stopped_reason.is_empty() {
        stopped_reason = "the pad never touched the surface".into();
    }
    Summary {
        scenario: scenario.to_string(),
        force_target: target,
        force_rmse: rms(window.iter().map(|r| r.force_contact - r.force_target)),
        force_rmse_sensor: rms(window.iter().map(|r| r.force_sensor - r.force_target)),
        force_final_mean: final_mean,
        steady_state_error: final_mean - target,
        force_max: records.iter().map(|r| r.force_contact).fold(0.0, f64::max),
        contact_loss_fraction: if window.is_empty() {
            f64::NAN
        } else {
            window.iter().filter(|r| r.in_contact == 0).count() as f64 / window.len() as f64
        },
        sensor_vs_contact_rmse: rms(window.iter().map(|r| r.force_sensor - r.force_contact)),
        first_contact_s: first_contact.unwrap_or(f64::NAN),
        metrics_from_s: if from.is_finite() { from } else { f64::NAN },
        steps,
        sim_time_s,
        wall_time_s,
        stopped_reason,
    }
}
