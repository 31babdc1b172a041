//! Metrics of a run, all computed from the ground-truth contact force (MuJoCo's), each
//! with a `_sensor` twin from the wrist reading the controller sees.
//!
//! The *metric window* of an execution runs from its first contact plus the scenario's
//! settle time to its end. Per-period figures (wiping) use every tick of a counted period
//! (1, 2, ...; period 0 is the approach and the touch-down) after the execution's first
//! contact, so the first counted period of a cold execution shows how far the force
//! controller alone is from the target on a surface it has not learned.

use serde::Serialize;

use crate::record::TickRecord;

mod accumulator;
pub mod coverage;
pub mod handover;

pub use accumulator::{Accumulator, RunMetrics};

/// One run's summary, as written to `summary.csv` (one header, one row). Wiping-only
/// columns are NaN for a press scenario.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Who performed the task: the wiping method (`ccdmp_lwpr`, ...), `press` for the
    /// press task, empty for a caller's own controller.
    pub method: String,
    /// Target force (N).
    pub force_target: f64,
    /// RMS of `force_contact - force_target` over the metric windows (N).
    pub force_rmse: f64,
    /// The same with the wrist sensor's normal force (N).
    pub force_rmse_sensor: f64,
    /// Mean contact force over the last second of the last execution (N).
    pub force_final_mean: f64,
    /// `force_final_mean - force_target` (N): the steady-state error.
    pub steady_state_error: f64,
    /// Largest contact force over the whole run (N).
    pub force_max: f64,
    /// Fraction of the metric windows without contact.
    pub contact_loss_fraction: f64,
    /// RMS of `force_sensor - force_contact` over the metric windows (N): how well the
    /// gravity-compensated wrist reading agrees with the physics.
    pub sensor_vs_contact_rmse: f64,
    /// Time of the first contact in the first execution (s); NaN if none.
    pub first_contact_s: f64,
    /// Start of the first execution's metric window (s).
    pub metrics_from_s: f64,
    /// Executions run (wiping; 1 for press).
    pub executions: usize,
    /// Force RMSE of the first period of the first execution (N): the cold start.
    pub first_period_rmse: f64,
    /// Its wrist-sensor twin (N).
    pub first_period_rmse_sensor: f64,
    /// Force RMSE of the first period of the last execution (N): starting learned.
    pub learned_first_period_rmse: f64,
    /// Its wrist-sensor twin (N).
    pub learned_first_period_rmse_sensor: f64,
    /// Force RMSE of the last period of the last execution (N).
    pub last_period_rmse: f64,
    /// Its wrist-sensor twin (N).
    pub last_period_rmse_sensor: f64,
    /// Force RMSE over the last three periods of the last execution (N).
    pub converged_rmse: f64,
    /// Its wrist-sensor twin (N).
    pub converged_rmse_sensor: f64,
    /// 95th percentile of |force error| over the last three periods of the last execution (N).
    pub force_p95_abs_err: f64,
    /// Its wrist-sensor twin (N).
    pub force_p95_abs_err_sensor: f64,
    /// The first period, counted 1, 2, ... across all executions' counted periods, that
    /// starts three consecutive periods whose RMSE is under 10 % of the target; NaN when
    /// there is none.
    pub periods_to_converge: f64,
    /// RMS tangential distance between the tool and the pattern in the leader frame over
    /// the wiping ticks after first contact of the last execution (mm).
    pub path_rmse_mm: f64,
    /// RMS angle between the pad's axis and the true surface normal over the same ticks (deg).
    pub tilt_error_deg: f64,
    /// As `path_rmse_mm`, with the tool in the *true* surface frame: the path drawn on the
    /// surface, which a controller that does not follow a moving surface gets wrong even
    /// when it tracks its own belief (mm).
    pub surface_path_rmse_mm: f64,
    /// Coverage of the last execution: the share of the path's swept area wiped at half
    /// the target force or more over its counted periods ([`coverage`]; NaN for press).
    pub coverage: f64,
    /// Ticks of the run, every execution's touch-down included, whose contact force
    /// exceeded the target by more than [`FORCE_EXCESS_SHARE`] (50 %).
    pub force_limit_ticks: usize,
    /// Smallest manipulability of the arm (`sqrt(det(J J^T))`, see
    /// [`crate::record::manipulability`]) over every tick of the run: how close the path
    /// came to a singularity.
    pub manipulability_min: f64,
    /// Peak contact force in the touch-down period (period 0) of the first execution (N):
    /// the approach end, the first contact and the first oscillation.
    pub touchdown_force_max: f64,
    /// RMS contact-force error of the first execution from its first contact to the end
    /// of its touch-down period (N; loss of contact counts as the full error).
    pub touchdown_rmse: f64,
    /// Time from the first execution's first contact until the error stays under 10 % of
    /// the target for [`SETTLE_HOLD_S`] (s); NaN when it never does.
    pub touchdown_settle_s: f64,
    /// `touchdown_force_max` of the last execution (N): the touch-down after learning.
    pub learned_touchdown_force_max: f64,
    /// `touchdown_rmse` of the last execution (N).
    pub learned_touchdown_rmse: f64,
    /// `touchdown_settle_s` of the last execution (s).
    pub learned_touchdown_settle_s: f64,
    /// The two-arm task: RMS distance of the board from the holding arm's plan over the
    /// metric window (mm): what the wiping pushed it off by, with the arm's own tracking
    /// error. NaN without a holding arm.
    pub holder_deviation_rms_mm: f64,
    /// The largest such distance over the metric window (mm).
    pub holder_deviation_max_mm: f64,
    /// RMS of its component along the planned board normal (mm): the yield under the pad.
    pub holder_normal_deviation_rms_mm: f64,
    /// RMS angle between the board and its plan (deg).
    pub holder_deviation_deg: f64,
    /// The hand-over: time from an execution's start until the tool-centre point first
    /// comes within the meeting's tolerance of the true meeting point on the hand (s), the
    /// mean over the executions that met ([`handover`]); NaN for every other task.
    pub handover_time_to_meet_s: f64,
    /// The share of executions that met.
    pub handover_met_fraction: f64,
    /// The distance to the meeting point at the reach's planned end (mm), the mean over
    /// the executions.
    pub handover_position_error_mm: f64,
    /// The speed relative to the hand there (mm/s), the mean over the executions.
    pub handover_velocity_error_mm_s: f64,
    /// The largest acceleration of the tool-centre point in the world over the run (m/s²).
    pub handover_peak_accel_m_s2: f64,
    /// The distance to the meeting point at each execution's end (mm), the mean.
    pub handover_final_error_mm: f64,
    /// Physics steps taken.
    pub steps: usize,
    /// Simulated time (s), all executions.
    pub sim_time_s: f64,
    /// Wall-clock time of the simulation loops (s).
    pub wall_time_s: f64,
    /// Why the run stopped early; `None` when it completed (empty in `summary.csv`).
    #[serde(
        rename = "stopped_reason",
        serialize_with = "crate::episode::stop::serialize"
    )]
    pub stopped: Option<crate::episode::StopReason>,
}

impl Summary {
    /// The columns that hold text, not figures.
    pub const TEXT_COLUMNS: [&'static str; 3] = ["scenario", "method", "stopped_reason"];

    /// The columns of `summary.csv`, in order.
    pub fn columns() -> Vec<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(Summary::default())
            .expect("a summary serializes to CSV");
        let bytes = w.into_inner().expect("writing to memory cannot fail");
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        r.headers()
            .expect("the header just written")
            .iter()
            .map(str::to_string)
            .collect()
    }
}

/// One period of one execution, as written to `periods.csv`.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct PeriodRow {
    /// Execution (0-based).
    pub execution: u32,
    /// Period within the execution (1-based).
    pub period: u32,
    /// RMS force error (N, contact force).
    pub force_rmse: f64,
    /// RMS force error of the wrist sensor (N).
    pub force_rmse_sensor: f64,
    /// Mean absolute force error (N).
    pub force_mae: f64,
    /// Largest absolute force error (N).
    pub force_max_abs_err: f64,
    /// Fraction of the period's ticks without contact.
    pub contact_loss_fraction: f64,
    /// Mean coupling term over the period (K·m).
    pub coupling_mean: f64,
}

/// A running root mean square.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Rms {
    sum_sq: f64,
    n: usize,
}

impl Rms {
    pub(crate) fn add(&mut self, v: f64) {
        self.sum_sq += v * v;
        self.n += 1;
    }

    pub(crate) fn value(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            (self.sum_sq / self.n as f64).sqrt()
        }
    }
}

/// A running mean.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Mean {
    sum: f64,
    n: usize,
}

impl Mean {
    pub(crate) fn add(&mut self, v: f64) {
        self.sum += v;
        self.n += 1;
    }

    pub(crate) fn value(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.sum / self.n as f64
        }
    }
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let mut r = Rms::default();
    values.for_each(|v| r.add(v));
    r.value()
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let mut m = Mean::default();
    values.for_each(|v| m.add(v));
    m.value()
}

/// The `q`-quantile (0..1) of `values` (nearest rank); NaN when empty.
pub fn quantile(mut values: Vec<f64>, q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len());
    values[rank - 1]
}

/// Splits the records into executions (consecutive runs of the same `execution`).
pub fn split_executions(records: &[TickRecord]) -> Vec<&[TickRecord]> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=records.len() {
        if i == records.len() || records[i].execution != records[start].execution {
            if i > start {
                out.push(&records[start..i]);
            }
            start = i;
        }
    }
    out
}

/// What a run's loop measured besides the records.
#[derive(Debug, Clone, Default)]
pub struct RunInfo<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Settle time after first contact before the metric window (s).
    pub settle_time_s: f64,
    /// Physics steps taken.
    pub steps: usize,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Why the run stopped early, if it did.
    pub stopped: Option<crate::episode::StopReason>,
    /// The pad's contact radius (m, [`control_loop::Simulation::pad_radius`]): the
    /// coverage's disc; 0 gives no coverage (NaN).
    pub pad_radius_m: f64,
}

/// A tick counts in `force_limit_ticks` where MuJoCo's contact force exceeds the target
/// by more than this share of it (50 %: 7.5 N at a 5 N target), the overshoot that marks
/// or damages a surface.
pub const FORCE_EXCESS_SHARE: f64 = 0.5;

/// The settle time's hold: the error must stay under 10 % of the target this long (s), a
/// quarter of the default 2 s period.
pub const SETTLE_HOLD_S: f64 = 0.5;

/// One execution's touch-down and periods, as written to `executions.csv`.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ExecutionRow {
    /// Execution (0-based).
    pub execution: u32,
    /// First contact (s since the execution started); NaN if none.
    pub first_contact_s: f64,
    /// Peak contact force in the touch-down period (period 0: the approach, the first
    /// contact and one oscillation with eq. 6 running) (N).
    pub touchdown_force_max: f64,
    /// RMS contact-force error from the first contact to the end of period 0 (N).
    pub touchdown_rmse: f64,
    /// From the first contact until |error| stays under 10 % of the target for
    /// [`SETTLE_HOLD_S`] (s); NaN when it never does.
    pub touchdown_settle_s: f64,
    /// Force RMSE of period 1, the first counted period (N).
    pub first_period_rmse: f64,
    /// Force RMSE over all counted periods (N).
    pub periods_rmse: f64,
    /// Share of the path's swept area wiped at half the target force or more, over the
    /// counted periods ([`coverage`]); NaN without counted periods.
    pub coverage: f64,
    /// Ticks of the execution (every one, the touch-down included) whose contact force
    /// exceeded the target by more than [`FORCE_EXCESS_SHARE`].
    pub force_limit_ticks: usize,
}

/// The wiping-only columns of a [`Summary`], and the tilt error over the last
/// execution's wiping ticks.
struct WipingFigures {
    first_period_rmse: f64,
    first_period_rmse_sensor: f64,
    learned_first_period_rmse: f64,
    learned_first_period_rmse_sensor: f64,
    last_period_rmse: f64,
    last_period_rmse_sensor: f64,
    converged_rmse: f64,
    converged_rmse_sensor: f64,
    force_p95_abs_err: f64,
    force_p95_abs_err_sensor: f64,
    periods_to_converge: f64,
    path_rmse_mm: f64,
    tilt_error_deg: f64,
    surface_path_rmse_mm: f64,
    touchdown_force_max: f64,
    touchdown_rmse: f64,
    touchdown_settle_s: f64,
    learned_touchdown_force_max: f64,
    learned_touchdown_rmse: f64,
    learned_touchdown_settle_s: f64,
}

impl WipingFigures {
    /// Every figure NaN: what a press run reports.
    fn nan() -> Self {
        let nan = f64::NAN;
        WipingFigures {
            first_period_rmse: nan,
            first_period_rmse_sensor: nan,
            learned_first_period_rmse: nan,
            learned_first_period_rmse_sensor: nan,
            last_period_rmse: nan,
            last_period_rmse_sensor: nan,
            converged_rmse: nan,
            converged_rmse_sensor: nan,
            force_p95_abs_err: nan,
            force_p95_abs_err_sensor: nan,
            periods_to_converge: nan,
            path_rmse_mm: nan,
            tilt_error_deg: nan,
            surface_path_rmse_mm: nan,
            touchdown_force_max: nan,
            touchdown_rmse: nan,
            touchdown_settle_s: nan,
            learned_touchdown_force_max: nan,
            learned_touchdown_rmse: nan,
            learned_touchdown_settle_s: nan,
        }
    }
}

/// The metrics of `records`, all at once (see [`Accumulator`] for a run's ticks as they
/// come).
pub fn compute(records: &[TickRecord], info: RunInfo<'_>) -> RunMetrics {
    let mut acc = Accumulator::new(info.settle_time_s, info.pad_radius_m);
    for r in records {
        acc.push(r);
    }
    acc.finish(info)
}

/// The summary of `records`.
pub fn summarize(records: &[TickRecord], info: RunInfo<'_>) -> Summary {
    compute(records, info).summary
}

/// Per-period rows of a wiping run (ticks with `period > 0`, after each execution's
/// first contact).
pub fn periods(records: &[TickRecord]) -> Vec<PeriodRow> {
    compute(records, RunInfo::default()).periods
}

/// Per-execution rows of a wiping run (the touch-down figures of each execution).
pub fn executions(records: &[TickRecord]) -> Vec<ExecutionRow> {
    compute(records, RunInfo::default()).executions
}

/// The first period (1-based, across executions) that starts three periods in a row
/// under 10 % of the target; NaN when there is none.
fn periods_to_converge(rows: &[PeriodRow], target: f64) -> f64 {
    let ok: Vec<bool> = rows.iter().map(|r| r.force_rmse < 0.1 * target).collect();
    ok.windows(3)
        .position(|w| w.iter().all(|&b| b))
        .map_or(f64::NAN, |i| (i + 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two executions of four counted periods, 10 ticks each, after a touch-down period;
    /// the contact force error of each period is a known constant.
    fn synthetic(errors: [[f64; 4]; 2]) -> Vec<TickRecord> {
        let mut out = Vec::new();
        for (e, errs) in errors.iter().enumerate() {
            let mut t = 0.0;
            for period in 0..=4u32 {
                for k in 0..10 {
                    // No contact in the first half of the touch-down period.
                    let touching = period > 0 || k >= 5;
                    let err = if period == 0 {
                        -4.0
                    } else {
                        errs[period as usize - 1]
                    };
                    out.push(TickRecord {
                        execution: e as u32,
                        period,
                        t,
                        force_target: 5.0,
                        force_sensor: 5.0 + err + 0.1,
                        force_sensor_filtered: 5.0 + err + 0.1,
                        force_contact: if touching { 5.0 + err } else { 0.0 },
                        in_contact: touching as u8,
                        contact_x: 0.0,
                        contact_y: 0.0,
                        tool_x: 0.0,
                        tool_y: 0.0,
                        tool_z: 0.0,
                        tool_world_x: 0.0,
                        tool_world_y: 0.0,
                        tool_world_z: 0.0,
                        target_depth: f64::NAN,
                        coupling: 1.0 + period as f64,
                        coupling_predicted: 0.0,
                        desired_x: 0.0,
                        desired_y: 0.0,
                        desired_z: 0.0,
                        path_error_mm: 2.0,
                        surface_path_error_mm: 2.0,
                        leader_error_mm: 0.0,
                        leader_normal_error_mm: 0.0,
                        tilt_error_deg: 1.0,
                        surface_height: 0.0,
                        torque_clipped: 0,
                        manipulability: 0.05,
                        surface_tilt_deg: 0.0,
                        surface_shift_mm: 0.0,
                        holder_deviation_mm: f64::NAN,
                        holder_normal_deviation_mm: f64::NAN,
                        holder_deviation_deg: f64::NAN,
                    });
                    t += 0.1;
                }
            }
        }
        out
    }

    fn info() -> RunInfo<'static> {
        RunInfo {
            scenario: "synthetic",
            settle_time_s: 0.0,
            steps: 0,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            stopped: None,
            pad_radius_m: 0.03,
        }
    }

    #[test]
    fn period_figures_follow_their_definitions() {
        let records = synthetic([[2.0, 1.0, 0.4, 0.3], [0.6, 0.2, -0.3, 0.1]]);
        let rows = periods(&records);
        assert_eq!(rows.len(), 8, "counted periods only, both executions");
        assert_eq!((rows[0].execution, rows[0].period), (0, 1));
        assert!((rows[0].force_rmse - 2.0).abs() < 1e-12);
        assert!((rows[0].force_rmse_sensor - 2.1).abs() < 1e-12);
        assert!((rows[6].force_mae - 0.3).abs() < 1e-12);
        assert!((rows[3].coupling_mean - 5.0).abs() < 1e-12);
        let s = summarize(&records, info());
        assert_eq!(s.executions, 2);
        assert!((s.first_period_rmse - 2.0).abs() < 1e-12);
        assert!((s.learned_first_period_rmse - 0.6).abs() < 1e-12);
        assert!((s.last_period_rmse - 0.1).abs() < 1e-12);
        // Last three periods of the last execution: errors 0.2, -0.3, 0.1, 10 ticks each.
        let converged = ((0.04 + 0.09 + 0.01) / 3.0f64).sqrt();
        assert!((s.converged_rmse - converged).abs() < 1e-12);
        assert!((s.force_p95_abs_err - 0.3).abs() < 1e-12);
        // Under 0.5 N: periods 3, 4 (exec 0), then 2, 3, 4 of exec 1 (counted 6..8) are;
        // period 5 (exec 1, period 1: 0.6 N) is not. The first run of three starts at 6.
        assert_eq!(s.periods_to_converge, 6.0);
        assert!((s.path_rmse_mm - 2.0).abs() < 1e-12);
        assert!((s.tilt_error_deg - 1.0).abs() < 1e-12);
        // The touch-down's first five ticks have no contact and come before first contact.
        assert_eq!(s.contact_loss_fraction, 0.0);
        assert!((s.first_contact_s - 0.5).abs() < 1e-12);
    }

    #[test]
    fn touchdown_figures_follow_their_definitions() {
        let records = synthetic([[2.0, 1.0, 0.4, 0.3], [0.6, 0.2, -0.3, 0.1]]);
        let rows = executions(&records);
        assert_eq!(rows.len(), 2);
        // Period 0: no contact for 5 ticks, then 1 N (error -4 N) for 5 ticks.
        for r in &rows {
            assert!((r.first_contact_s - 0.5).abs() < 1e-12);
            assert!((r.touchdown_force_max - 1.0).abs() < 1e-12);
            assert!((r.touchdown_rmse - 4.0).abs() < 1e-12);
        }
        // Within 0.5 N from period 3 (t = 3.0 s) in execution 0, from period 2 (t = 2.0 s)
        // in execution 1; first contact at 0.5 s.
        assert!((rows[0].touchdown_settle_s - 2.5).abs() < 1e-9);
        assert!((rows[1].touchdown_settle_s - 1.5).abs() < 1e-9);
        assert!((rows[1].first_period_rmse - 0.6).abs() < 1e-12);
        let s = summarize(&records, info());
        assert_eq!(s.touchdown_settle_s, rows[0].touchdown_settle_s);
        assert_eq!(s.learned_touchdown_settle_s, rows[1].touchdown_settle_s);
        assert_eq!(s.learned_touchdown_rmse, rows[1].touchdown_rmse);
        // Never within the band: NaN.
        let never = executions(&synthetic([[2.0; 4], [1.0; 4]]));
        assert!(never[0].touchdown_settle_s.is_nan());
    }

    #[test]
    fn a_run_that_never_converges_says_so() {
        let s = summarize(&synthetic([[2.0; 4], [1.0; 4]]), info());
        assert!(s.periods_to_converge.is_nan());
        assert!(s.stopped.is_none());
    }

    #[test]
    fn quantile_is_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(v.clone(), 0.95), 95.0);
        assert_eq!(quantile(v, 1.0), 100.0);
        assert!(quantile(vec![], 0.5).is_nan());
    }
}
