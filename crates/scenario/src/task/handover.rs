//! The hand-over task: a discrete reach of the arm's tool-centre point to a meeting point
//! on a moving hand (the two-arm scene's board, held and moved by the other arm, `[holder]`),
//! by one of three methods (`controllers::handover`).

use controllers::field::{self, Bound, FieldError, Interval};
use controllers::handover::{HandoverConfig, HandoverController};

use super::{Built, Common, TaskPlan};

/// The ranges of the `[handover]` table's fields.
pub const BOUNDS: &[Bound<HandoverConfig>] = &[
    Bound {
        field: "handover.reach_time_s",
        value: |h| Some(h.reach_time_s),
        range: Interval::closed(0.5, 10.0, "s"),
        why: "a reach of an arm's length",
    },
    Bound {
        field: "handover.hold_time_s",
        value: |h| Some(h.hold_time_s),
        range: Interval::closed(0.01, 10.0, "s"),
        why: "the figures at τ difference 5 ticks after it",
    },
    Bound {
        field: "handover.executions",
        value: |h| Some(h.executions as f64),
        range: Interval::closed(1.0, 100.0, ""),
        why: "",
    },
    Bound {
        field: "handover.meeting_offset_m[0]",
        value: |h| Some(h.meeting_offset_m[0]),
        range: Interval::closed(-0.3, 0.3, "m"),
        why: "on or near the hand",
    },
    Bound {
        field: "handover.meeting_offset_m[1]",
        value: |h| Some(h.meeting_offset_m[1]),
        range: Interval::closed(-0.3, 0.3, "m"),
        why: "on or near the hand",
    },
    Bound {
        field: "handover.meeting_offset_m[2]",
        value: |h| Some(h.meeting_offset_m[2]),
        range: Interval::closed(-0.3, 0.3, "m"),
        why: "on or near the hand",
    },
    Bound {
        field: "handover.meet_within_m",
        value: |h| Some(h.meet_within_m),
        range: Interval::above(0.0, 0.1, "m"),
        why: "",
    },
    Bound {
        field: "handover.smoothing_time_constant_s",
        value: |h| Some(h.smoothing_time_constant_s),
        range: Interval::closed(0.01, 1.0, "s"),
        why: "from the control period's scale to the reach's",
    },
    Bound {
        field: "handover.tracker_gain_per_s",
        value: |h| Some(h.tracker_gain_per_s),
        range: Interval::closed(0.5, 50.0, "1/s"),
        why: "",
    },
    Bound {
        field: "handover.tracker_max_speed_m_s",
        value: |h| Some(h.tracker_max_speed_m_s),
        range: Interval::above(0.0, 2.0, "m/s"),
        why: "a Panda's Cartesian speed limit is 1.7 m/s",
    },
];

/// What a run's length is made of (for a message).
pub const RUN_LENGTH: &str = "handover.executions x (handover.reach_time_s + handover.hold_time_s)";

/// Checks the `[handover]` table.
pub fn validate(h: &HandoverConfig) -> Result<(), FieldError> {
    field::check(h, BOUNDS)
}

/// Control ticks of one execution.
pub fn ticks_per_execution(h: &HandoverConfig, control_dt: f64) -> usize {
    ((h.reach_time_s + h.hold_time_s) / control_dt).round() as usize
}

/// The controller and its plan.
pub fn build(h: &HandoverConfig, c: &Common) -> Built {
    Built {
        controller: Box::new(HandoverController::new(h.clone(), c.impedance, c.robot)),
        plan: plan(h, c.robot.control_dt),
        demonstration: Vec::new(),
    }
}

/// The plan: its executions, no force target (the reach should touch nothing: the
/// records' force is what it touched), no force limit, no periods.
pub fn plan(h: &HandoverConfig, control_dt: f64) -> TaskPlan {
    TaskPlan {
        executions: h.executions,
        ticks_per_execution: ticks_per_execution(h, control_dt),
        force_target_n: 0.0,
        force_limit_n: None,
        periodic: false,
    }
}
