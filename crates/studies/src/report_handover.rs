//! The report's section on the hand-over (`docs/bimanual.md#the-hand-over`): the three
//! reaches to the moving hand on each hand-over case, the meeting's figures, and verdicts
//! paired by seed (a seed is the same world and the same hand for every method).

use std::fmt::Write as _;

use controllers::handover::HandoverMethod;

use crate::report_text::{fmt_ci, fmt_paired, is_handover_case, paired_margin, RunsByCase};
use crate::stats;

const COLUMNS: [(&str, &str); 6] = [
    ("handover_position_error_mm", "position error at τ (mm)"),
    ("handover_velocity_error_mm_s", "velocity error at τ (mm/s)"),
    ("handover_time_to_meet_s", "time to meet (s)"),
    ("handover_met_fraction", "met"),
    ("handover_peak_accel_m_s2", "peak acceleration (m/s²)"),
    ("handover_final_error_mm", "error at the end (mm)"),
];

/// What a run that never reached its meeting scores in a margin (mm, mm/s, m/s²): the
/// start's distance, about 25 cm, and speeds and accelerations no reach makes.
const PENALTY: f64 = 250.0;

/// The section, empty when the table holds no hand-over case.
pub fn section(
    c: &RunsByCase<'_>,
    tuned: &[(HandoverMethod, Vec<scenario::Override>)],
    base: &[scenario::Override],
) -> String {
    let cases: Vec<String> = c
        .cases
        .iter()
        .filter(|k| is_handover_case(k))
        .cloned()
        .collect();
    if cases.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n## The hand-over\n\n\
         The arm reaches from a retracted posture (about 25 cm away) to meet a hand: the two-arm scene's board, 5 cm out of \
         its face, carried and swayed by the holding arm and seen through the tracker (its noise, latency and occlusions), \
         in the standard randomised worlds. `ccdmp`: the reach a discrete DMP in the hand's frame, its leader the \
         zero-forcing virtual leader (eq. 3, the on-the-fly form); `dmp_goal_switching`: the same DMP in the world, its \
         goal switched through the first-order goal filter of Ijspeert et al. 2013; `cartesian_tracker`: a servo toward \
         the perceived meeting point with a speed limit. Both DMPs are learned from the same minimum-jerk \
         demonstration and smooth the perceived hand (the virtual leader's time constant τ/√K, the goal filter's τ_g). \
         τ = 2 s, the reach's planned end. Stress cases: `handover_occluded` (occlusions at 2 Hz of 0.3-0.5 s), \
         `handover_goal_jump` (the hand moved 5 cm in 0.1 s, 1 s into the reach). Mean [95 % interval] over the \
         seeds.\n\n",
    );
    let _ = writeln!(s, "{}\n", settings(tuned, base));
    s.push_str("| case | method |");
    for (_, h) in COLUMNS {
        let _ = write!(s, " {h} |");
    }
    let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(COLUMNS.len()));
    for case in &cases {
        for m in HandoverMethod::ALL {
            let _ = write!(s, "| {case} | {} |", m.name());
            for (col, _) in COLUMNS {
                let v = c.completed_named(m.name(), case, col);
                let _ = write!(s, " {} |", fmt_ci(stats::mean_ci(&v)));
            }
            s.push('\n');
        }
    }
    let subject = HandoverMethod::Ccdmp.name();
    let _ = writeln!(
        s,
        "\nMargins: the other method's value minus `{subject}`'s, per seed (positive: `{subject}` is better; a run that stopped scores {PENALTY}).\n"
    );
    for case in &cases {
        let _ = writeln!(s, "- `{case}`:");
        for other in [
            HandoverMethod::DmpGoalSwitching,
            HandoverMethod::CartesianTracker,
        ] {
            for (col, unit) in [
                ("handover_position_error_mm", "mm"),
                ("handover_velocity_error_mm_s", "mm/s"),
                ("handover_peak_accel_m_s2", "m/s²"),
            ] {
                let groups = ((other.name(), case.as_str()), (subject, case.as_str()));
                let p = paired_margin(c, groups, col, PENALTY);
                let _ = writeln!(
                    s,
                    "  - against `{}`, `{col}`: {}",
                    other.name(),
                    fmt_paired(p, unit)
                );
            }
        }
    }
    s
}

/// The sentence naming each method's settings: its hand-over tuning's fields with the
/// report's `--set`s (`base`) over them, or the defaults where it has none.
fn settings(
    tuned: &[(HandoverMethod, Vec<scenario::Override>)],
    base: &[scenario::Override],
) -> String {
    let each: Vec<String> = HandoverMethod::ALL
        .iter()
        .map(|m| {
            let mut fields: Vec<(String, String)> = tuned
                .iter()
                .find(|(t, _)| t == m)
                .map(|(_, o)| o.as_slice())
                .unwrap_or_default()
                .iter()
                .map(|(k, v)| (k.clone(), v.to_string()))
                .collect();
            for (k, v) in base
                .iter()
                .filter(|(k, _)| k.starts_with("handover.") && k != "handover.method")
            {
                match fields.iter_mut().find(|(f, _)| f == k) {
                    Some(f) => f.1 = format!("{v} (`--set`)"),
                    None => fields.push((k.clone(), format!("{v} (`--set`)"))),
                }
            }
            if fields.is_empty() {
                format!("`{}` at its defaults", m.name())
            } else {
                let fields: Vec<String> = fields
                    .iter()
                    .map(|(k, v)| format!("{} = {v}", k.trim_start_matches("handover.")))
                    .collect();
                format!("`{}` {}", m.name(), fields.join(", "))
            }
        })
        .collect();
    format!(
        "Each method at its hand-over tuning (`scenarios/tuned/handover/`, `cargo xtask tune --task handover`: \
         the same budget on held-out scenes, every run within {} m/s² (a Panda's limit), the smoothest setting whose \
         meeting is within one standard error of the best): {}.",
        crate::tune_handover::PEAK_ACCEL_CAP_M_S2,
        each.join("; ")
    )
}
