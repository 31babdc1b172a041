//! The press task: approach one point of the surface and hold a force on it with a PI loop
//! (the foundation's task).

use controllers::field::{self, Bound, FieldError, Interval, Problem};
use controllers::{PressConfig, PressController};

use super::{Built, Common, TaskPlan};

/// The ranges of the `[press]` table's fields.
pub const BOUNDS: &[Bound<PressConfig>] = &[
    Bound {
        field: "press.force_target_n",
        value: |p| Some(p.force_target_n),
        range: Interval::above(0.0, 50.0, "N"),
        why: "the arm presses at most about 50 N through its joint torque limits",
    },
    Bound {
        field: "press.contact_point_m[0]",
        value: |p| Some(p.contact_point_m[0]),
        range: Interval::closed(-0.15, 0.15, "m"),
        why: "on the plate",
    },
    Bound {
        field: "press.contact_point_m[1]",
        value: |p| Some(p.contact_point_m[1]),
        range: Interval::closed(-0.15, 0.15, "m"),
        why: "on the plate",
    },
    Bound {
        field: "press.start_height_m",
        value: |p| Some(p.start_height_m),
        range: Interval::closed(0.0, 0.2, "m"),
        why: "within the arm's reach above the plate",
    },
    Bound {
        field: "press.kp",
        value: |p| Some(p.kp),
        range: Interval::closed(0.0, 1.0, "m/N"),
        why: "",
    },
    Bound {
        field: "press.ki",
        value: |p| Some(p.ki),
        range: Interval::closed(0.0, 100.0, "m/(N s)"),
        why: "",
    },
    Bound {
        field: "press.max_speed_m_s",
        value: |p| Some(p.max_speed_m_s),
        range: Interval::above(0.0, 1.0, "m/s"),
        why: "the approach's speed limit, a Panda's safe Cartesian speed",
    },
];

/// The press run's length.
pub const DURATION: Bound<f64> = Bound {
    field: "duration_s",
    value: |d| Some(*d),
    range: Interval::above(0.0, 3600.0, "s"),
    why: "an hour of simulated time at most",
};

/// Checks the `[press]` table and the run's `duration_s` (which the press task needs).
pub fn validate(p: &PressConfig, duration_s: Option<f64>) -> Result<(), FieldError> {
    let Some(d) = duration_s else {
        return Err(FieldError::new("duration_s", Problem::Missing));
    };
    field::check(&d, std::slice::from_ref(&DURATION))?;
    field::check(p, BOUNDS)
}

/// Control ticks of a press run of `duration_s`.
pub fn ticks(duration_s: f64, control_dt: f64) -> usize {
    (duration_s / control_dt).round() as usize
}

/// The press controller and its plan: one execution of `duration_s`.
pub fn build(p: &PressConfig, c: &Common, duration_s: f64) -> Built {
    let controller = PressController::new(
        p.clone(),
        c.impedance,
        c.approach_time_s,
        c.lowpass_hz,
        c.robot,
    );
    Built {
        controller: Box::new(controller),
        plan: plan(p, duration_s, c.robot.control_dt),
        demonstration: Vec::new(),
    }
}

/// The press task's plan: one execution of `duration_s`, no force limit, no periods.
pub fn plan(p: &PressConfig, duration_s: f64, control_dt: f64) -> TaskPlan {
    TaskPlan {
        executions: 1,
        ticks_per_execution: ticks(duration_s, control_dt),
        force_target_n: p.force_target_n,
        force_limit_n: None,
        periodic: false,
    }
}
