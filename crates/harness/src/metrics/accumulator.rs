//! The metrics computed while the run goes: every figure of [`Summary`], [`PeriodRow`] and
//! [`ExecutionRow`] from one pass over the ticks, in memory that does not grow with the
//! length of the run (the rows, one per period, are the only thing that does).
//!
//! What it keeps besides running sums: the force errors of the current execution's last
//! three periods (the converged RMSE and its 95th percentile) and its last second of
//! contact force (the final mean). Sums run in tick order, as a pass over the whole
//! record would, so the figures do not depend on how the run was fed in.

use std::collections::VecDeque;

use super::{
    mean, periods_to_converge, quantile, rms, ExecutionRow, Mean, PeriodRow, Rms, RunInfo, Summary,
    WipingFigures, SETTLE_HOLD_S,
};
use crate::record::TickRecord;

/// One counted period being accumulated (its ticks after the execution's first contact).
#[derive(Debug, Clone, Copy)]
struct PeriodSums {
    execution: u32,
    period: u32,
    ticks: usize,
    err: Rms,
    err_sensor: Rms,
    abs_err: Mean,
    max_abs_err: f64,
    lost: usize,
    coupling: Mean,
}

impl PeriodSums {
    fn new(execution: u32, period: u32) -> Self {
        PeriodSums {
            execution,
            period,
            ticks: 0,
            err: Rms::default(),
            err_sensor: Rms::default(),
            abs_err: Mean::default(),
            max_abs_err: 0.0,
            lost: 0,
            coupling: Mean::default(),
        }
    }

    fn add(&mut self, r: &TickRecord) {
        let e = r.force_contact - r.force_target;
        self.ticks += 1;
        self.err.add(e);
        self.err_sensor.add(r.force_sensor - r.force_target);
        self.abs_err.add(e.abs());
        self.max_abs_err = self.max_abs_err.max(e.abs());
        self.lost += (r.in_contact == 0) as usize;
        self.coupling.add(r.coupling);
    }

    fn row(&self) -> PeriodRow {
        PeriodRow {
            execution: self.execution,
            period: self.period,
            force_rmse: self.err.value(),
            force_rmse_sensor: self.err_sensor.value(),
            force_mae: self.abs_err.value(),
            force_max_abs_err: self.max_abs_err,
            contact_loss_fraction: self.lost as f64 / self.ticks as f64,
            coupling_mean: self.coupling.value(),
        }
    }
}

/// The force errors (contact, sensor) of one recent period, kept for the converged figures.
#[derive(Debug, Clone, Default)]
struct RecentPeriod {
    period: u32,
    errors: Vec<(f64, f64)>,
}

/// One execution being accumulated.
#[derive(Debug, Clone)]
struct ExecutionSums {
    execution: u32,
    /// Time of the first contact (s since the execution started).
    first_contact: Option<f64>,
    /// Peak contact force over period 0, contact or not (N).
    touchdown_force_max: f64,
    touchdown: Rms,
    /// Start of the present stretch inside the settle band, and the settle time once found.
    settle_start: Option<f64>,
    settle: Option<f64>,
    first_period: Rms,
    periods: Rms,
    path: Rms,
    tilt: Rms,
    surface_path: Rms,
    current: Option<PeriodSums>,
    /// The last three counted periods' errors, oldest first (their buffers reused).
    recent: VecDeque<RecentPeriod>,
    /// (t, contact force) of the last second after first contact.
    last_second: VecDeque<(f64, f64)>,
    /// Time of the execution's latest tick (s).
    end: f64,
    coverage: super::coverage::Coverage,
    force_limit_ticks: usize,
}

impl ExecutionSums {
    fn new(execution: u32, pad_radius: f64) -> Self {
        ExecutionSums {
            coverage: super::coverage::Coverage::new(pad_radius),
            force_limit_ticks: 0,
            execution,
            first_contact: None,
            touchdown_force_max: 0.0,
            touchdown: Rms::default(),
            settle_start: None,
            settle: None,
            first_period: Rms::default(),
            periods: Rms::default(),
            path: Rms::default(),
            tilt: Rms::default(),
            surface_path: Rms::default(),
            current: None,
            recent: VecDeque::with_capacity(3),
            last_second: VecDeque::new(),
            end: f64::NAN,
        }
    }

    /// Adds a tick; returns a finished period's row when this tick starts a new one.
    fn add(&mut self, r: &TickRecord) -> Option<PeriodRow> {
        self.end = r.t;
        self.coverage.add(r);
        if r.force_contact > (1.0 + super::FORCE_EXCESS_SHARE) * r.force_target {
            self.force_limit_ticks += 1;
        }
        if r.period == 0 {
            self.touchdown_force_max = self.touchdown_force_max.max(r.force_contact);
        }
        let first = match self.first_contact {
            Some(t) => t,
            None if r.in_contact == 1 => {
                self.first_contact = Some(r.t);
                r.t
            }
            None => return None,
        };
        let e = r.force_contact - r.force_target;
        self.track_settle(r, e, first);
        self.last_second.push_back((r.t, r.force_contact));
        while self
            .last_second
            .front()
            .is_some_and(|&(t, _)| t <= r.t - 1.0)
        {
            self.last_second.pop_front();
        }
        if r.period == 0 {
            self.touchdown.add(e);
            return None;
        }
        if r.period == 1 {
            self.first_period.add(e);
        }
        self.periods.add(e);
        self.path.add(r.path_error_mm);
        self.tilt.add(r.tilt_error_deg);
        self.surface_path.add(r.surface_path_error_mm);
        let finished = match self.current {
            Some(p) if p.period == r.period => None,
            _ => {
                self.start_recent(r.period);
                self.current
                    .replace(PeriodSums::new(self.execution, r.period))
                    .map(|p| p.row())
            }
        };
        if let Some(p) = self.current.as_mut() {
            p.add(r);
        }
        if let Some(recent) = self.recent.back_mut() {
            recent.errors.push((e, r.force_sensor - r.force_target));
        }
        finished
    }

    /// The settle time of [`ExecutionRow::touchdown_settle_s`], one tick at a time.
    fn track_settle(&mut self, r: &TickRecord, e: f64, first: f64) {
        if self.settle.is_some() {
            return;
        }
        let in_band = e.abs() < 0.1 * r.force_target;
        if !in_band {
            self.settle_start = None;
        } else if let Some(s) = self.settle_start {
            if r.t - s >= SETTLE_HOLD_S {
                self.settle = Some(s - first);
            }
        } else {
            self.settle_start = Some(r.t);
        }
    }

    /// Makes room for period `period` among the three recent ones.
    fn start_recent(&mut self, period: u32) {
        let mut slot = if self.recent.len() >= 3 {
            self.recent.pop_front().unwrap_or_default()
        } else {
            RecentPeriod::default()
        };
        slot.period = period;
        slot.errors.clear();
        self.recent.push_back(slot);
    }

    fn row(&self) -> ExecutionRow {
        let nan = f64::NAN;
        ExecutionRow {
            execution: self.execution,
            first_contact_s: self.first_contact.unwrap_or(nan),
            touchdown_force_max: self.touchdown_force_max,
            touchdown_rmse: self.touchdown.value(),
            touchdown_settle_s: self.settle.unwrap_or(nan),
            first_period_rmse: self.first_period.value(),
            periods_rmse: self.periods.value(),
            coverage: self.coverage.value(),
            force_limit_ticks: self.force_limit_ticks,
        }
    }

    /// The errors of the last three counted periods (those numbered within three of the
    /// last), in tick order.
    fn converged(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let last = self.recent.back().map_or(0, |p| p.period);
        self.recent
            .iter()
            .filter(move |p| p.period + 3 > last)
            .flat_map(|p| p.errors.iter().copied())
    }
}

/// The metric window over all executions (each from its first contact plus the settle
/// time on).
#[derive(Debug, Clone, Copy, Default)]
struct WindowSums {
    err: Rms,
    err_sensor: Rms,
    sensor_vs_contact: Rms,
    tilt: Rms,
    ticks: usize,
    lost: usize,
    holder: Rms,
    holder_normal: Rms,
    holder_angle: Rms,
    holder_max: f64,
}

/// What [`Accumulator::finish`] gives: the run's figures.
#[derive(Debug, Clone)]
pub struct RunMetrics {
    /// The summary.
    pub summary: Summary,
    /// One row per counted period of every execution.
    pub periods: Vec<PeriodRow>,
    /// One row per execution.
    pub executions: Vec<ExecutionRow>,
}

/// Computes a run's metrics one tick at a time ([`push`](Accumulator::push)), so the ticks
/// need not be kept.
#[derive(Debug, Clone)]
pub struct Accumulator {
    settle_time_s: f64,
    pad_radius: f64,
    target: f64,
    wiping: bool,
    force_max: f64,
    manipulability_min: f64,
    window: WindowSums,
    first_contact_s: f64,
    metrics_from_s: f64,
    executions: Vec<ExecutionRow>,
    periods: Vec<PeriodRow>,
    current: Option<ExecutionSums>,
    /// The hand-over's judge, its present execution and its rows (`None`: not a hand-over).
    handover: Option<super::handover::HandoverJudge>,
    handover_current: Option<(u32, super::handover::HandoverSums)>,
    handover_rows: Vec<super::handover::HandoverRow>,
}

impl Accumulator {
    /// An accumulator whose metric window starts `settle_time_s` after each execution's
    /// first contact, its coverage wiped by a pad of `pad_radius` (m).
    pub fn new(settle_time_s: f64, pad_radius: f64) -> Self {
        Accumulator {
            settle_time_s,
            pad_radius,
            target: f64::NAN,
            wiping: false,
            force_max: 0.0,
            manipulability_min: f64::NAN,
            window: WindowSums::default(),
            first_contact_s: f64::NAN,
            metrics_from_s: f64::NAN,
            executions: Vec::new(),
            periods: Vec::new(),
            current: None,
            handover: None,
            handover_current: None,
            handover_rows: Vec::new(),
        }
    }

    /// The same, judging a hand-over by `judge` besides.
    pub fn with_handover(mut self, judge: super::handover::HandoverJudge) -> Self {
        self.handover = Some(judge);
        self
    }

    /// The hand-over's figures ([`super::handover::summarise`]), the present execution's
    /// row closed; NaN where the run is no hand-over.
    fn handover_figures(&mut self) -> [f64; 6] {
        if let Some((_, s)) = self.handover_current.take() {
            self.handover_rows.push(s.row());
        }
        if self.handover.is_some() {
            super::handover::summarise(&self.handover_rows)
        } else {
            [f64::NAN; 6]
        }
    }

    fn push_handover(&mut self, r: &TickRecord) {
        let Some(judge) = self.handover else {
            return;
        };
        if self
            .handover_current
            .as_ref()
            .is_some_and(|(e, _)| *e != r.execution)
        {
            if let Some((_, s)) = self.handover_current.take() {
                self.handover_rows.push(s.row());
            }
        }
        let (_, sums) = self
            .handover_current
            .get_or_insert_with(|| (r.execution, super::handover::HandoverSums::new(judge)));
        sums.add(r);
    }

    /// Adds the next tick (ticks in run order, executions one after another).
    pub fn push(&mut self, r: &TickRecord) {
        self.push_handover(r);
        if self.current.is_none() {
            self.target = r.force_target;
        }
        if self
            .current
            .as_ref()
            .is_some_and(|e| e.execution != r.execution)
        {
            self.end_execution();
        }
        let first_execution = self.executions.is_empty();
        let exec = self
            .current
            .get_or_insert_with(|| ExecutionSums::new(r.execution, self.pad_radius));
        self.wiping |= r.period > 0;
        self.force_max = self.force_max.max(r.force_contact);
        self.manipulability_min = self.manipulability_min.min(r.manipulability);
        if let Some(row) = exec.add(r) {
            self.periods.push(row);
        }
        let Some(first) = exec.first_contact else {
            return;
        };
        let from = first + self.settle_time_s;
        if first_execution {
            self.first_contact_s = first;
            self.metrics_from_s = from;
        }
        if r.t >= from {
            let w = &mut self.window;
            w.err.add(r.force_contact - r.force_target);
            w.err_sensor.add(r.force_sensor - r.force_target);
            w.sensor_vs_contact.add(r.force_sensor - r.force_contact);
            w.tilt.add(r.tilt_error_deg);
            if r.holder_deviation_mm.is_finite() {
                w.holder.add(r.holder_deviation_mm);
                w.holder_normal.add(r.holder_normal_deviation_mm);
                w.holder_angle.add(r.holder_deviation_deg);
                w.holder_max = w.holder_max.max(r.holder_deviation_mm);
            }
            w.ticks += 1;
            w.lost += (r.in_contact == 0) as usize;
        }
    }

    /// Closes the present execution's rows.
    fn end_execution(&mut self) {
        if let Some(exec) = self.current.take() {
            if let Some(p) = exec.current {
                self.periods.push(p.row());
            }
            self.executions.push(exec.row());
        }
    }

    /// The figures of everything pushed, with what the loop measured besides.
    pub fn finish(mut self, info: RunInfo<'_>) -> RunMetrics {
        let nan = f64::NAN;
        // The last execution's own figures, before its rows close.
        let last = self.current.as_ref();
        // `add` keeps exactly the ticks of the last second in `last_second`.
        let final_mean = last.map_or(nan, |e| mean(e.last_second.iter().map(|&(_, f)| f)));
        let converged: Vec<(f64, f64)> = last.map_or(Vec::new(), |e| e.converged().collect());
        let last_paths = last.map(|e| (e.path.value(), e.tilt.value(), e.surface_path.value()));
        self.end_execution();
        let handover = self.handover_figures();
        let mut stopped = info.stopped;
        if self.first_contact_s.is_nan() && stopped.is_none() {
            stopped = Some(crate::episode::StopReason::NeverTouched);
        }
        let target = self.target;
        let w = if self.wiping {
            let (path, tilt, surface_path) = last_paths.unwrap_or((nan, nan, nan));
            self.wiping_figures(&converged, (path, tilt, surface_path))
        } else {
            WipingFigures::nan()
        };
        let win = &self.window;
        let summary = Summary {
            scenario: info.scenario.to_string(),
            method: String::new(),
            force_target: target,
            force_rmse: win.err.value(),
            force_rmse_sensor: win.err_sensor.value(),
            force_final_mean: final_mean,
            steady_state_error: final_mean - target,
            force_max: self.force_max,
            contact_loss_fraction: if win.ticks == 0 {
                nan
            } else {
                win.lost as f64 / win.ticks as f64
            },
            sensor_vs_contact_rmse: win.sensor_vs_contact.value(),
            first_contact_s: self.first_contact_s,
            metrics_from_s: self.metrics_from_s,
            executions: self.executions.len(),
            first_period_rmse: w.first_period_rmse,
            first_period_rmse_sensor: w.first_period_rmse_sensor,
            learned_first_period_rmse: w.learned_first_period_rmse,
            learned_first_period_rmse_sensor: w.learned_first_period_rmse_sensor,
            last_period_rmse: w.last_period_rmse,
            last_period_rmse_sensor: w.last_period_rmse_sensor,
            converged_rmse: w.converged_rmse,
            converged_rmse_sensor: w.converged_rmse_sensor,
            force_p95_abs_err: w.force_p95_abs_err,
            force_p95_abs_err_sensor: w.force_p95_abs_err_sensor,
            periods_to_converge: w.periods_to_converge,
            path_rmse_mm: w.path_rmse_mm,
            tilt_error_deg: if self.wiping {
                w.tilt_error_deg
            } else {
                win.tilt.value()
            },
            surface_path_rmse_mm: w.surface_path_rmse_mm,
            coverage: if self.wiping {
                self.executions.last().map_or(nan, |e| e.coverage)
            } else {
                nan
            },
            force_limit_ticks: self.executions.iter().map(|e| e.force_limit_ticks).sum(),
            manipulability_min: self.manipulability_min,
            touchdown_force_max: w.touchdown_force_max,
            touchdown_rmse: w.touchdown_rmse,
            touchdown_settle_s: w.touchdown_settle_s,
            learned_touchdown_force_max: w.learned_touchdown_force_max,
            learned_touchdown_rmse: w.learned_touchdown_rmse,
            learned_touchdown_settle_s: w.learned_touchdown_settle_s,
            holder_deviation_rms_mm: win.holder.value(),
            holder_deviation_max_mm: if win.holder.n == 0 {
                nan
            } else {
                win.holder_max
            },
            holder_normal_deviation_rms_mm: win.holder_normal.value(),
            holder_deviation_deg: win.holder_angle.value(),
            handover_time_to_meet_s: handover[0],
            handover_met_fraction: handover[1],
            handover_position_error_mm: handover[2],
            handover_velocity_error_mm_s: handover[3],
            handover_peak_accel_m_s2: handover[4],
            handover_final_error_mm: handover[5],
            steps: info.steps,
            sim_time_s: info.sim_time_s,
            wall_time_s: info.wall_time_s,
            stopped,
        };
        RunMetrics {
            summary,
            periods: self.periods,
            executions: self.executions,
        }
    }

    /// The wiping-only figures, from the rows and the last execution's converged errors
    /// and (path, tilt, surface path) RMS.
    fn wiping_figures(&self, converged: &[(f64, f64)], paths: (f64, f64, f64)) -> WipingFigures {
        let nan = f64::NAN;
        let rows = &self.periods;
        let last_exec = self.executions.len().saturating_sub(1) as u32;
        let find = |e: u32, p: u32| rows.iter().find(|r| r.execution == e && r.period == p);
        let max_last = rows
            .iter()
            .filter(|r| r.execution == last_exec)
            .map(|r| r.period)
            .max()
            .unwrap_or(0);
        let pick = |r: Option<&PeriodRow>, sensor: bool| {
            r.map_or(nan, |r| {
                if sensor {
                    r.force_rmse_sensor
                } else {
                    r.force_rmse
                }
            })
        };
        let first_td = self.executions.first();
        let last_td = self.executions.last();
        let td = |r: Option<&ExecutionRow>, f: fn(&ExecutionRow) -> f64| r.map_or(nan, f);
        WipingFigures {
            first_period_rmse: pick(find(0, 1), false),
            first_period_rmse_sensor: pick(find(0, 1), true),
            learned_first_period_rmse: pick(find(last_exec, 1), false),
            learned_first_period_rmse_sensor: pick(find(last_exec, 1), true),
            last_period_rmse: pick(find(last_exec, max_last), false),
            last_period_rmse_sensor: pick(find(last_exec, max_last), true),
            converged_rmse: rms(converged.iter().map(|e| e.0)),
            converged_rmse_sensor: rms(converged.iter().map(|e| e.1)),
            force_p95_abs_err: quantile(converged.iter().map(|e| e.0.abs()).collect(), 0.95),
            force_p95_abs_err_sensor: quantile(converged.iter().map(|e| e.1.abs()).collect(), 0.95),
            periods_to_converge: periods_to_converge(rows, self.target),
            path_rmse_mm: paths.0,
            tilt_error_deg: paths.1,
            surface_path_rmse_mm: paths.2,
            touchdown_force_max: td(first_td, |r| r.touchdown_force_max),
            touchdown_rmse: td(first_td, |r| r.touchdown_rmse),
            touchdown_settle_s: td(first_td, |r| r.touchdown_settle_s),
            learned_touchdown_force_max: td(last_td, |r| r.touchdown_force_max),
            learned_touchdown_rmse: td(last_td, |r| r.touchdown_rmse),
            learned_touchdown_settle_s: td(last_td, |r| r.touchdown_settle_s),
        }
    }
}

impl crate::record::RecordSink for Accumulator {
    fn record(&mut self, r: &TickRecord) {
        self.push(r);
    }
}
