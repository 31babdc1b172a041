//! The hand-over's figures, from the ticks' ground truth: the tool-centre point against the
//! true meeting point on the moving hand (the board's frame), per execution.
//!
//! - **Time to meet** (s): the first instant the tool-centre point is within the meeting's
//!   tolerance of the meeting point.
//! - **Position and velocity error at the meeting** (mm, mm/s): at the reach's planned end
//!   τ, the distance to the meeting point and the speed relative to the hand (the rate of
//!   the tool's position in the hand's frame).
//! - **Peak acceleration** (m/s²): the largest acceleration of the tool-centre point in the
//!   world over the execution, from its true positions by central differences over
//!   [`SPAN`] ticks (5 ms at 1 kHz: the arm's own motion, not the physics' step noise).
//! - **Final error** (mm): the distance at the execution's end (the hold).

use nalgebra::Vector3;

use crate::record::TickRecord;

/// Ticks over which velocities (and from them accelerations) are differenced.
pub const SPAN: usize = 5;

/// What the hand-over is judged by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandoverJudge {
    /// The meeting point in the hand's frame (m).
    pub offset: Vector3<f64>,
    /// The reach's planned duration τ (s).
    pub reach_time_s: f64,
    /// The meeting's tolerance (m).
    pub meet_within_m: f64,
}

/// One execution's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandoverRow {
    /// Time to meet (s; NaN: never met).
    pub time_to_meet_s: f64,
    /// Distance at τ (mm).
    pub position_error_mm: f64,
    /// Relative speed at τ (mm/s).
    pub velocity_error_mm_s: f64,
    /// Peak acceleration (m/s²).
    pub peak_accel_m_s2: f64,
    /// Distance at the execution's end (mm).
    pub final_error_mm: f64,
}

/// The running sums of one execution.
#[derive(Debug, Clone)]
pub(crate) struct HandoverSums {
    judge: HandoverJudge,
    /// The last `2 SPAN + 1` ticks: time, position in the hand's frame, in the world.
    history: std::collections::VecDeque<(f64, Vector3<f64>, Vector3<f64>)>,
    row: HandoverRow,
    last_distance: f64,
}

impl HandoverSums {
    pub(crate) fn new(judge: HandoverJudge) -> HandoverSums {
        let nan = f64::NAN;
        HandoverSums {
            judge,
            history: std::collections::VecDeque::with_capacity(2 * SPAN + 2),
            row: HandoverRow {
                time_to_meet_s: nan,
                position_error_mm: nan,
                velocity_error_mm_s: nan,
                peak_accel_m_s2: 0.0,
                final_error_mm: nan,
            },
            last_distance: nan,
        }
    }

    pub(crate) fn add(&mut self, r: &TickRecord) {
        let local = Vector3::new(r.tool_x, r.tool_y, r.tool_z) - self.judge.offset;
        let world = Vector3::new(r.tool_world_x, r.tool_world_y, r.tool_world_z);
        let distance = local.norm();
        if self.row.time_to_meet_s.is_nan() && distance <= self.judge.meet_within_m {
            self.row.time_to_meet_s = r.t;
        }
        self.last_distance = distance;
        self.history.push_back((r.t, local, world));
        if self.history.len() > 2 * SPAN + 1 {
            self.history.pop_front();
        }
        let h = &self.history;
        if h.len() == 2 * SPAN + 1 {
            // Central differences about the middle tick.
            let (t0, l0, w0) = h[0];
            let (tm, lm, wm) = h[SPAN];
            let (t1, l1, w1) = h[2 * SPAN];
            let v_early = (wm - w0) / (tm - t0);
            let v_late = (w1 - wm) / (t1 - tm);
            let accel = (v_late - v_early).norm() / (0.5 * (t1 - t0));
            self.row.peak_accel_m_s2 = self.row.peak_accel_m_s2.max(accel);
            if self.row.position_error_mm.is_nan() && tm >= self.judge.reach_time_s - 1e-9 {
                self.row.position_error_mm = lm.norm() * 1e3;
                self.row.velocity_error_mm_s = ((l1 - l0) / (t1 - t0)).norm() * 1e3;
            }
        }
    }

    pub(crate) fn row(&self) -> HandoverRow {
        HandoverRow {
            final_error_mm: self.last_distance * 1e3,
            ..self.row
        }
    }
}

/// The run's figures over its executions: the means of time to meet (over the executions
/// that met), of the errors at the meeting and at the end, the share of executions that met,
/// and the largest peak acceleration.
pub(crate) fn summarise(rows: &[HandoverRow]) -> [f64; 6] {
    let nan = f64::NAN;
    if rows.is_empty() {
        return [nan; 6];
    }
    let mean = |f: &dyn Fn(&HandoverRow) -> f64| {
        let v: Vec<f64> = rows.iter().map(f).filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            nan
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let met = rows.iter().filter(|r| r.time_to_meet_s.is_finite()).count();
    [
        mean(&|r| r.time_to_meet_s),
        met as f64 / rows.len() as f64,
        mean(&|r| r.position_error_mm),
        mean(&|r| r.velocity_error_mm_s),
        rows.iter().map(|r| r.peak_accel_m_s2).fold(0.0, f64::max),
        mean(&|r| r.final_error_mm),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tick at `t` with the tool at `local` in the hand's frame and `world` in the world.
    fn tick(t: f64, local: Vector3<f64>, world: Vector3<f64>) -> TickRecord {
        TickRecord {
            t,
            tool_x: local.x,
            tool_y: local.y,
            tool_z: local.z,
            tool_world_x: world.x,
            tool_world_y: world.y,
            tool_world_z: world.z,
            ..TickRecord::default()
        }
    }

    #[test]
    fn a_constant_acceleration_and_a_steady_approach_give_their_closed_forms() {
        let judge = HandoverJudge {
            offset: Vector3::new(0.0, 0.0, 0.05),
            reach_time_s: 1.0,
            meet_within_m: 0.01,
        };
        let mut sums = HandoverSums::new(judge);
        let dt = 0.001;
        // In the world: x = a t² / 2 with a = 2 m/s² (central differences of a quadratic
        // are exact). In the hand's frame: the distance to the meeting point falls at
        // 0.1 m/s from 0.1 m, so it is within 1 cm from t = 0.9 s and 0 at 1.0 s, and the
        // relative speed is 100 mm/s throughout.
        for k in 0..=1500 {
            let t = k as f64 * dt;
            let d = (0.1 - 0.1 * t).max(0.0);
            let local = judge.offset + Vector3::new(d, 0.0, 0.0);
            let world = Vector3::new(0.5 * 2.0 * t * t, 0.0, 0.0);
            sums.add(&tick(t, local, world));
        }
        let row = sums.row();
        assert!(
            (row.peak_accel_m_s2 - 2.0).abs() < 1e-6,
            "{}",
            row.peak_accel_m_s2
        );
        assert!(
            (row.time_to_meet_s - 0.9).abs() < 1.5 * dt,
            "{}",
            row.time_to_meet_s
        );
        // At τ the middle of the window sits on 1.0 s: distance 0, the window's relative
        // speed the mean over 0.995-1.005 s (half of it at rest): 50 mm/s.
        assert!(row.position_error_mm < 1e-6, "{}", row.position_error_mm);
        assert!(
            (row.velocity_error_mm_s - 50.0).abs() < 1.0,
            "{}",
            row.velocity_error_mm_s
        );
        assert!(row.final_error_mm < 1e-9);
        let s = summarise(&[
            row,
            HandoverRow {
                time_to_meet_s: f64::NAN,
                ..row
            },
        ]);
        assert_eq!(s[1], 0.5, "one of two met");
        assert!(
            (s[0] - row.time_to_meet_s).abs() < 1e-12,
            "the mean over those that met"
        );
    }
}
