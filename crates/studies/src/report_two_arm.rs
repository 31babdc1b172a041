//! The report's section on the two-arm task (`docs/bimanual.md`): every method on the
//! held board with the holding arm's deviation from its plan, and verdicts paired by seed
//! (the cases share their worlds: seed K draws the same world, calibration error included,
//! in each): what the leader's demonstrated DMP buys over the on-the-fly virtual leader,
//! what knowing the board from the holding arm's encoders buys over the tracker, and the
//! paper's method against every other method on the task.

use std::fmt::Write as _;

use controllers::wiping::Method;

use crate::report_text::{
    fmt_ci, fmt_paired, fmt_stops, paired_margin, RunsByCase, PENALTY_MM, PENALTY_N,
};

/// The leader's demonstrated DMP, the board from the encoders.
pub const LEADER_DMP: &str = "wipe_bimanual";
/// The zero-forcing virtual leader, the board from the encoders.
pub const VIRTUAL_LEADER: &str = "wipe_bimanual_virtual_leader";
/// The zero-forcing virtual leader, the board from the tracker (the on-the-fly form).
pub const TRACKER: &str = "wipe_bimanual_tracker";

/// The methods whose leader frame follows the board (the leader's DMP applies to them).
const LED: [Method; 5] = [
    Method::CcdmpLwpr,
    Method::CcdmpLwprDetail,
    Method::Ccdmp,
    Method::PhaseIlc,
    Method::FixedOffset,
];

const COLUMNS: [(&str, &str); 9] = [
    ("converged_rmse", "converged RMSE (N)"),
    ("first_period_rmse", "first period (N)"),
    ("learned_first_period_rmse", "learned first period (N)"),
    ("touchdown_force_max", "touch-down peak (N)"),
    ("learned_touchdown_force_max", "learned touch-down peak (N)"),
    ("surface_path_rmse_mm", "path on the board (mm)"),
    ("coverage", "coverage"),
    ("holder_deviation_rms_mm", "board off its plan (mm)"),
    ("holder_normal_deviation_rms_mm", "along its normal (mm)"),
];

/// The section, empty when the table holds none of the two-arm cases.
pub fn section(c: &RunsByCase<'_>) -> String {
    let cases: Vec<&str> = [LEADER_DMP, VIRTUAL_LEADER, TRACKER]
        .into_iter()
        .filter(|k| c.has_case(k))
        .collect();
    if cases.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n## The two-arm task\n\n\
         A second arm of the same robot file holds the board and moves it along the leader's demonstrated \
         motion under its own Cartesian impedance; the pad pushes it back (`docs/bimanual.md`). `wipe_bimanual`: \
         the board known from the holding arm's encoders with a 2 mm / 0.3° base calibration error, the leader's \
         demonstrated DMP as the CC-DMP's leader; `wipe_bimanual_virtual_leader`: the same knowledge, the \
         zero-forcing virtual leader; `wipe_bimanual_tracker`: the tracker and the zero-forcing virtual leader \
         (the on-the-fly form). Every method with its two-arm tuning (`scenarios/tuned/two_arm/`, its own tuning \
         set), in the standard randomised worlds; the board's deviation is from the holding arm's plan over the \
         metric window. Mean [95 % interval] over the seeds.\n\n| case | method |",
    );
    for (_, h) in COLUMNS {
        let _ = write!(s, " {h} |");
    }
    let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(COLUMNS.len()));
    for case in &cases {
        for m in Method::ALL {
            let _ = write!(s, "| {case} | {m} |");
            for (i, (col, _)) in COLUMNS.iter().enumerate() {
                let stops = if i == 0 {
                    fmt_stops(c, m, case)
                } else {
                    String::new()
                };
                let _ = write!(s, " {}{stops} |", fmt_ci(c.estimate(m, case, col)));
            }
            s.push('\n');
        }
    }
    s.push_str(&contrast(
        c,
        (VIRTUAL_LEADER, LEADER_DMP),
        "The leader's demonstrated DMP against the zero-forcing virtual leader, both knowing the board from the encoders",
    ));
    s.push_str(&contrast(
        c,
        (TRACKER, VIRTUAL_LEADER),
        "The encoders against the tracker, both with the zero-forcing virtual leader",
    ));
    s.push_str(&against_the_others(c));
    s
}

/// Per method with a leader frame, the margin `worse − better` (case `cases.0` minus case
/// `cases.1`, per seed: positive where the second case is better).
fn contrast(c: &RunsByCase<'_>, (worse, better): (&str, &str), title: &str) -> String {
    if !(c.has_case(worse) && c.has_case(better)) {
        return String::new();
    }
    let mut s = format!(
        "\n### {title}\n\nMargin: `{worse}` minus `{better}`, per seed (positive: `{better}` is better; a stopped run scores {PENALTY_N} N and {PENALTY_MM} mm).\n\n"
    );
    for m in LED {
        for (col, unit, penalty) in [
            ("converged_rmse", "N", PENALTY_N),
            ("learned_first_period_rmse", "N", PENALTY_N),
            ("surface_path_rmse_mm", "mm", PENALTY_MM),
        ] {
            let p = paired_margin(c, ((m.name(), worse), (m.name(), better)), col, penalty);
            let _ = writeln!(s, "- `{m}`, `{col}`: {}", fmt_paired(p, unit));
        }
    }
    s
}

/// The paper's method against every other method on `wipe_bimanual`.
fn against_the_others(c: &RunsByCase<'_>) -> String {
    if !c.has_case(LEADER_DMP) {
        return String::new();
    }
    let subject = Method::CcdmpLwpr;
    let mut s = format!(
        "\n### The paper's method against every other method on `{LEADER_DMP}`\n\nMargin: the other method's value minus `{subject}`'s, per seed (positive: `{subject}` is better).\n\n"
    );
    for m in Method::ALL.into_iter().filter(|&m| m != subject) {
        for (col, unit, penalty) in [
            ("converged_rmse", "N", PENALTY_N),
            ("surface_path_rmse_mm", "mm", PENALTY_MM),
        ] {
            let groups = ((m.name(), LEADER_DMP), (subject.name(), LEADER_DMP));
            let p = paired_margin(c, groups, col, penalty);
            let _ = writeln!(s, "- against `{m}`, `{col}`: {}", fmt_paired(p, unit));
        }
    }
    s
}
