//! The report's text and plot, written from the joined summary table of [`crate::report`].
//! Every verdict is computed from the numbers in the table.

use std::fmt::Write as _;
use std::path::Path;

use controllers::wiping::Method;

use crate::sweep::{CellStatus, SweepError, Table};
use crate::tune::Tuned;

/// The suffix of the ideal-sensing reference cases (`wipe_flat_ideal`, ...).
pub const IDEAL_SUFFIX: &str = "_ideal";

/// The metrics of the method-by-case table: (column, heading).
pub const TABLE_METRICS: [(&str, &str); 10] = [
    ("converged_rmse", "converged RMSE (N)"),
    ("force_p95_abs_err", "p95 error (N)"),
    ("touchdown_force_max", "touch-down peak (N)"),
    ("learned_touchdown_force_max", "learned touch-down peak (N)"),
    ("learned_touchdown_settle_s", "learned settle (s)"),
    ("first_period_rmse", "first period (N)"),
    ("learned_first_period_rmse", "learned first period (N)"),
    ("periods_to_converge", "periods to converge"),
    ("surface_path_rmse_mm", "path on the surface (mm)"),
    ("contact_loss_fraction", "contact loss"),
];

/// The row of `method` on `case`.
fn row(t: &Table, method: &str, case: &str) -> Option<usize> {
    (0..t.rows.len())
        .find(|&r| t.get(r, "method") == Some(method) && t.get(r, "case") == Some(case))
}

/// How `method` on `case` ended.
fn status(t: &Table, method: &str, case: &str) -> CellStatus {
    row(t, method, case).map_or(CellStatus::Missing, |r| t.status(r))
}

/// Why `method` on `case` stopped or could not run (empty when it completed).
fn reason<'a>(t: &'a Table, method: &str, case: &str) -> &'a str {
    row(t, method, case)
        .and_then(|r| t.get(r, "error"))
        .unwrap_or("")
}

/// A metric of `method` on `case` (NaN when absent or the cell failed).
fn value(t: &Table, method: &str, case: &str, column: &str) -> f64 {
    row(t, method, case)
        .filter(|&r| t.status(r) == CellStatus::Ok)
        .and_then(|r| t.get(r, column))
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

fn cases(t: &Table) -> Vec<String> {
    t.distinct("case")
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}

const METHOD_NOTES: &str = "\
- `ccdmp_lwpr`: **the paper's method as published**: two-layer CC-DMP on the surface leader (eq. 3), eq. 6 force control, the coupling learned over the contact position by one LWPR after every execution (Sec. IV-B), configured as the reference library configures it (distance-metric adaptation on, forgetting 0.999 to 0.99999), inputs normalised by 0.1 m and its output to millimetres of depth (the library's `norm_in` and `norm_out`).
- `ccdmp_lwpr_detail`: **this project's extension** of it: the coupling learned by two LWPR models, a trend and a narrow detail model on its residual (learned from the second execution on, on a surface perceived at rest).
- `ccdmp`: the same CC-DMP and eq. 6 without learning: every execution starts cold.
- `impedance_pi`: what a practitioner builds without CC-DMP: the pattern re-expressed every tick in the tracker's pose through a constant-velocity Kalman filter, Cartesian impedance, and a PI normal-force loop with anti-windup along a normal blended from the filtered tracker's and the low-passed wrist force's directions (after Villani and De Schutter, *Force control*, Springer Handbook of Robotics, 2016).
- `world_dmp_force`: the pattern and setting-point DMPs in the world frame, placed once on the surface as perceived at the start of each execution, with a PI force loop along that initial normal, rate-limited to the touch-down speed while touching down and to its own limit after.
- `world_dmp_lwpr`: the ablation between `world_dmp_force` and the paper: its world-frame motion with the paper's eq. 6 and LWPR over the contact position (what the leader frame adds, with the learning held equal).
- `phase_ilc`: the CC-DMP with the coupling learned over the pattern's phase across executions by iterative learning control (Gams, Nemec, Ijspeert and Ude, IEEE T-RO 2014), over the whole execution, touch-down included, with a lead for the loop's delay and a zero-phase Q-filter (Bristow, Tharayil and Alleyne, IEEE Control Systems 2006); eq. 6 runs online as its feedback.
- `fixed_offset`: the CC-DMP pattern pressed a fixed, tuned depth into the believed surface, no force feedback.

Every method runs with its tuned configuration (below): the same budget, search and objective for each, on a tuning set of scenes no table here uses.
";

const WINDOWS: &str = "\
Every force figure is MuJoCo's contact force between the pad and the surface. Windows: *converged RMSE* and *p95 error*: the last three periods of the last execution; *touch-down peak*: the peak contact force in period 0 (approach end, first contact, first oscillation) of the first execution, *learned touch-down peak* the same of the last; *learned settle*: from the last execution's first contact until the error stays within 10 % of the target for 0.5 s; *first period*: period 1 of the first execution (cold); *learned first period*: period 1 of the last execution; *periods to converge*: the first period, counted across executions, that starts three periods under 10 % of the target; *path on the surface*: the tool in the true surface frame against the pattern, counted periods of the last execution; *contact loss*: share of ticks out of contact after the settle time. A cell marked `failed` stopped early (for example on the force limit of 4 times the target); its figures are left out, and it counts against its method in the verdicts. Sensing is the realistic preset the scenarios ship with (wrist sensor, tracker, encoders and fieldbus delay; see the README); the last table repeats the converged RMSE under ideal sensing as a reference.
";

/// The Markdown report; `tuned` holds each method's tuned configuration (none where a
/// method was not tuned).
pub fn markdown(t: &Table, tuned: &[(Method, Option<Tuned>)], wall_s: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Methods on the wiping benchmark\n");
    let _ = writeln!(
        s,
        "Written by `cargo xtask report` (this run: {wall_s:.0} s on this machine, finished cells reused).\n\n{WINDOWS}\n## Methods\n\n{METHOD_NOTES}"
    );
    s.push_str(&tuning_table(tuned));
    let _ = writeln!(s, "## Every method on every case\n");
    let _ = write!(s, "| case | method |");
    for (_, h) in TABLE_METRICS {
        let _ = write!(s, " {h} |");
    }
    let _ = write!(s, "\n|---|---|");
    for _ in TABLE_METRICS {
        let _ = write!(s, "---|");
    }
    s.push('\n');
    for case in cases(t).iter().filter(|c| is_scenario_case(c)) {
        for m in Method::ALL {
            let _ = write!(s, "| {case} | {m} |");
            match status(t, m.name(), case) {
                CellStatus::Ok => {
                    for (col, _) in TABLE_METRICS {
                        let _ = write!(s, " {} |", fmt(value(t, m.name(), case, col)));
                    }
                }
                other => {
                    let _ = write!(s, " {other}: {} |", reason(t, m.name(), case));
                    for _ in 1..TABLE_METRICS.len() {
                        s.push_str(" |");
                    }
                }
            }
            s.push('\n');
        }
    }
    s.push_str(&transfer_table(t));
    s.push_str(&claims(t, Method::CcdmpLwpr));
    s.push_str(&claims(t, Method::CcdmpLwprDetail));
    s.push_str(&targets(t));
    s.push_str(&ideal_table(t));
    s
}

/// Each method's tuning: parameter, final range, chosen value, objective and budget.
fn tuning_table(tuned: &[(Method, Option<Tuned>)]) -> String {
    let mut s = format!(
        "\n## Tuning\n\n`cargo xtask tune` ({}): seeded random search, {} evaluations a method ({} a round: the first uniform over the ranges, its first candidate the defaults; later rounds perturb the best; a range whose best value sits at its edge is widened before the next round, and such a round may extend the budget). Tuning set: `scenarios/tuning/` (never a case below). Objective: the mean over the set of (converged RMSE + learned first-period RMSE) / 2, a stopped run scoring {} N in both.\n\n| method | parameter | range searched | chosen | objective (N), defaults → tuned | evaluations |\n|---|---|---|---|---|---|\n",
        "`bench::tune`",
        crate::tune::BUDGET,
        crate::tune::ROUND,
        crate::tune::PENALTY_N
    );
    for (m, t) in tuned {
        let Some(t) = t else {
            let _ = writeln!(s, "| {m} | not tuned: its defaults | | | | |");
            continue;
        };
        for (i, (field, value)) in t.wiping.iter().enumerate() {
            let range = t
                .ranges
                .get(field)
                .map(|[lo, hi]| format!("{lo} to {hi}"))
                .unwrap_or_default();
            let edge = if t.at_edge.iter().any(|e| e == field) {
                " (at the range's edge)"
            } else {
                ""
            };
            let (objective, budget) = if i == 0 {
                (
                    format!("{:.3} → {:.3}", t.default_objective_n, t.objective_n),
                    t.evaluations.to_string(),
                )
            } else {
                (String::new(), String::new())
            };
            let _ = writeln!(
                s,
                "| {} | `{field}` | {range} | {value}{edge} | {objective} | {budget} |",
                if i == 0 { m.name() } else { "" }
            );
        }
    }
    s
}

/// A shipped scenario's case (not a transfer case, not an ideal-sensing reference).
fn is_scenario_case(c: &str) -> bool {
    !c.starts_with("transfer_") && !c.ends_with(IDEAL_SUFFIX)
}

/// Converged RMSE per case and method, realistic beside ideal sensing.
fn ideal_table(t: &Table) -> String {
    let mut s = String::from(
        "
## Reference: ideal sensing

Converged RMSE (N) under the realistic sensing of every table above, and under ideal sensing (exact wrist force, surface pose and joint angles, no command delay).

| case |",
    );
    for m in Method::ALL {
        let _ = write!(s, " {m} realistic | {m} ideal |");
    }
    s.push_str(
        "
|---|",
    );
    s.push_str(&"---|---|".repeat(Method::ALL.len()));
    s.push('\n');
    for case in cases(t).iter().filter(|c| is_scenario_case(c)) {
        let _ = write!(s, "| {case} |");
        let ideal = format!("{case}{}", IDEAL_SUFFIX);
        for m in Method::ALL {
            let shown = |c: &str| match status(t, m.name(), c) {
                CellStatus::Ok => fmt(value(t, m.name(), c, "converged_rmse")),
                other => other.to_string(),
            };
            let _ = write!(s, " {} | {} |", shown(case), shown(&ideal));
        }
        s.push('\n');
    }
    s
}

/// The transfer cases in the table (warm), in order.
fn transfer_cases(t: &Table) -> Vec<String> {
    cases(t)
        .into_iter()
        .filter(|c| c.starts_with("transfer_") && !c.ends_with("_cold"))
        .collect()
}

fn transfer_table(t: &Table) -> String {
    let mut s = String::from(
        "\n## Transfer: learned on an unknown surface, run on a changed task\n\n\
         One execution from the learned state against one cold execution of the same case; \
         first-period RMSE (N). `transfer_dome_*` learn on `wipe_dome_unknown`, the others on \
         `wipe_incline_10deg_unknown`. Methods that learn nothing start cold in both.\n\n\
         | case | method | cold first period | learned first period | learned / cold |\n|---|---|---|---|---|\n",
    );
    for case in transfer_cases(t) {
        for m in Method::ALL {
            let cold = value(t, m.name(), &format!("{case}_cold"), "first_period_rmse");
            let warm = value(t, m.name(), &case, "first_period_rmse");
            let st = |c: &str| match status(t, m.name(), c) {
                CellStatus::Ok => String::new(),
                other => format!(" ({other})"),
            };
            let _ = writeln!(
                s,
                "| {case} | {m} | {}{} | {}{} | {} |",
                fmt(cold),
                st(&format!("{case}_cold")),
                fmt(warm),
                st(&case),
                fmt(warm / cold)
            );
        }
    }
    s
}

fn verdict(holds: bool) -> &'static str {
    if holds {
        "**holds**"
    } else {
        "**does not hold**"
    }
}

/// The moving surfaces of claim 1.
const MOVING: [&str; 5] = [
    "wipe_rotating",
    "wipe_translating",
    "wipe_rotating_fast",
    "wipe_translating_fast",
    "wipe_rotating_translating",
];
/// The unknown static surfaces of claims 2 and 4 and the targets.
const UNKNOWN: [&str; 5] = [
    "wipe_incline_10deg_unknown",
    "wipe_incline_20deg_unknown",
    "wipe_bump_unknown",
    "wipe_cylinder_unknown",
    "wipe_dome_unknown",
];
/// The methods that do not learn across executions (claim 2's comparators).
const NOT_LEARNING: [Method; 3] = [Method::Ccdmp, Method::ImpedancePi, Method::WorldDmpForce];

/// The paper's claims judged on `subject` (`ccdmp_lwpr`, the paper's method, or its
/// extension `ccdmp_lwpr_detail`).
fn claims(t: &Table, subject: Method) -> String {
    let v = |m: Method, c: &str, col: &str| value(t, m.name(), c, col);
    let title = if subject == Method::CcdmpLwpr {
        "The paper's claims, judged on `ccdmp_lwpr` (the paper's method as published)"
    } else {
        "The same claims for `ccdmp_lwpr_detail` (this project's extension)"
    };
    let mut s = format!(
        "\n## {title}\n\nEach verdict is computed from one run per cell (sensor seed 1): a margin smaller than the seed-to-seed spread (0.01-0.035 N on the converged RMSE across seeds 1-3) decides it without being a result, so read the margins in the tables.\n\n"
    );
    let shown = |m: Method, c: &str, col: &str| match status(t, m.name(), c) {
        CellStatus::Ok => fmt(v(m, c, col)),
        other => format!("{other}: {}", reason(t, m.name(), c)),
    };
    // (1) Moving surfaces.
    let _ = writeln!(s, "### 1. CC-DMP keeps force and path on rotating and moving surfaces (against `impedance_pi` and `world_dmp_force`)\n\n| case | method | converged RMSE (N) | path on the surface (mm) |\n|---|---|---|---|");
    let mut holds = true;
    for c in MOVING {
        for m in [subject, Method::ImpedancePi, Method::WorldDmpForce] {
            let _ = writeln!(
                s,
                "| {c} | {m} | {} | {} |",
                shown(m, c, "converged_rmse"),
                shown(m, c, "surface_path_rmse_mm")
            );
        }
        for other in [Method::ImpedancePi, Method::WorldDmpForce] {
            let stopped = status(t, other.name(), c) == CellStatus::Failed;
            holds &= stopped && v(subject, c, "converged_rmse").is_finite()
                || v(subject, c, "converged_rmse") < v(other, c, "converged_rmse")
                    && v(subject, c, "surface_path_rmse_mm") < v(other, c, "surface_path_rmse_mm");
        }
    }
    let _ = writeln!(
        s,
        "\nVerdict: {} (criterion: both the converged force RMSE and the path on the surface lower for `{subject}` than for each comparator on every moving surface; a comparator's stopped run counts as worse).\n",
        verdict(holds)
    );
    // (2) Right force from the first period after learning.
    let _ = writeln!(s, "### 2. After learning, the same surface is wiped at the right force from the first period (against the best method that does not learn, per case)\n\n| case | `{subject}` learned first period (N) | best not learning: method | its learned first period (N) | `{subject}` learned touch-down peak (N) |\n|---|---|---|---|---|");
    let mut holds = true;
    for c in UNKNOWN {
        let a = v(subject, c, "learned_first_period_rmse");
        let (best, b) = NOT_LEARNING
            .iter()
            .map(|&m| (m, v(m, c, "learned_first_period_rmse")))
            .filter(|(_, x)| x.is_finite())
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap_or((Method::Ccdmp, f64::NAN));
        let _ = writeln!(
            s,
            "| {c} | {} | {best} | {} | {} |",
            fmt(a),
            fmt(b),
            fmt(v(subject, c, "learned_touchdown_force_max"))
        );
        holds &= a <= 0.5 * b;
    }
    let _ = writeln!(s, "\nVerdict: {} (criterion: the learned first period at most half of the best non-learning method's, on every unknown surface).\n", verdict(holds));
    // (3) Transfer.
    let _ = writeln!(s, "### 3. A coupling learned over the contact position transfers to a new path, speed and amplitude where a phase-indexed one does not (against `phase_ilc`)\n\n| case | `{subject}` learned / cold | `phase_ilc` learned / cold | better |\n|---|---|---|---|");
    let mut wins = 0;
    let mut n = 0;
    for case in transfer_cases(t) {
        let ratio = |m: Method| {
            v(m, &case, "first_period_rmse") / v(m, &format!("{case}_cold"), "first_period_rmse")
        };
        let (a, b) = (ratio(subject), ratio(Method::PhaseIlc));
        let better = if a < b { subject.name() } else { "phase_ilc" };
        wins += usize::from(a < b);
        n += 1;
        let _ = writeln!(s, "| {case} | {} | {} | {better} |", fmt(a), fmt(b));
    }
    let _ = writeln!(
        s,
        "\nVerdict: {} (`{subject}` transfers better on {wins} of {n} cases; criterion: on every case).\n",
        verdict(n > 0 && wins == n)
    );
    // (4) Force control alone is not enough on an unknown surface.
    let _ = writeln!(s, "### 4. The force controller is needed on an unknown surface (against `fixed_offset`)\n\n| case | `{subject}` converged RMSE (N) | `fixed_offset` converged RMSE (N) |\n|---|---|---|");
    let mut holds = true;
    for c in UNKNOWN {
        let (a, b) = (
            v(subject, c, "converged_rmse"),
            v(Method::FixedOffset, c, "converged_rmse"),
        );
        let stopped = status(t, Method::FixedOffset.name(), c) == CellStatus::Failed;
        let shown = if stopped {
            format!("stopped: {}", reason(t, Method::FixedOffset.name(), c))
        } else {
            fmt(b)
        };
        let _ = writeln!(s, "| {c} | {} | {shown} |", fmt(a));
        holds &= a < b || (stopped && a.is_finite());
    }
    let _ = writeln!(s, "\nVerdict: {} (criterion: `fixed_offset` worse on every unknown surface; a run it had to stop, e.g. on the force limit, counts as worse).", verdict(holds));
    s
}

/// The earlier issues' target: the learned first period at most 0.4 of the cold one on
/// the unknown surfaces, for each method that learns.
fn targets(t: &Table) -> String {
    let learners: Vec<Method> = Method::ALL.into_iter().filter(|m| m.learns()).collect();
    let mut s = String::from(
        "\n## Target: the learned first period at most 0.4 of the cold first period\n\nLearned / cold first-period RMSE of each method that learns, on every unknown surface (a target of earlier issues for the best learning method shipped).\n\n| case |",
    );
    for m in &learners {
        let _ = write!(s, " {m} |");
    }
    let _ = write!(s, "\n|---|{}\n", "---|".repeat(learners.len()));
    let mut met = vec![true; learners.len()];
    for c in UNKNOWN {
        let _ = write!(s, "| {c} |");
        for (i, m) in learners.iter().enumerate() {
            let r = value(t, m.name(), c, "learned_first_period_rmse")
                / value(t, m.name(), c, "first_period_rmse");
            met[i] &= r <= 0.4;
            let _ = write!(s, " {} |", fmt(r));
        }
        s.push('\n');
    }
    let _ = write!(s, "| target met on every case |");
    for m in &met {
        let _ = write!(s, " {} |", if *m { "yes" } else { "no" });
    }
    s.push('\n');
    s
}

/// `metric` of every method across the (non-transfer) cases, log scale.
pub fn plot(t: &Table, metric: &str, file: &Path) -> Result<(), SweepError> {
    use plotters::prelude::*;
    let names: Vec<String> = cases(t)
        .into_iter()
        .filter(|c| is_scenario_case(c))
        .collect();
    let err = |e: &dyn std::fmt::Display| SweepError::io(file, e);
    let tmp = file.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (1000, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let n = names.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{metric} by case and method"), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(120)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (0.005f64..20.0).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .x_label_style(
                ("sans-serif", 11)
                    .into_font()
                    .transform(FontTransform::Rotate90),
            )
            .y_desc(format!("{metric} (N)"))
            .draw()
            .map_err(|e| err(&e))?;
        for (k, m) in Method::ALL.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let pts: Vec<(f64, f64)> = names
                .iter()
                .enumerate()
                .map(|(i, c)| (i as f64, value(t, m.name(), c, metric)))
                .filter(|(_, y)| y.is_finite() && *y > 0.0)
                .collect();
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(|e| err(&e))?
                .label(m.name())
                .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    std::fs::rename(&tmp, file).map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joined table with `converged_rmse` and `learned_first_period_rmse` per method on
    /// the unknown surfaces.
    fn table(lwpr_learned: f64, fixed_status: &str) -> Table {
        let header = [
            "method",
            "case",
            "status",
            "error",
            "converged_rmse",
            "learned_first_period_rmse",
        ];
        let mut rows = Vec::new();
        for case in UNKNOWN {
            for m in Method::ALL {
                let (status, learned) = match m {
                    Method::CcdmpLwpr | Method::CcdmpLwprDetail => ("ok", lwpr_learned),
                    Method::FixedOffset => (fixed_status, 2.0),
                    _ => ("ok", 1.0),
                };
                rows.push(
                    [
                        m.name(),
                        case,
                        status,
                        "force limit",
                        "0.3",
                        &learned.to_string(),
                    ]
                    .map(String::from)
                    .to_vec(),
                );
            }
        }
        Table {
            header: header.map(String::from).to_vec(),
            rows,
        }
    }

    fn verdict_of(md: &str, claim: &str) -> bool {
        let section = &md[md.find(claim).expect("the claim is in the report")..];
        let line = section.lines().find(|l| l.starts_with("Verdict")).unwrap();
        line.contains("**holds**")
    }

    #[test]
    fn verdicts_follow_the_numbers() {
        // Learned first period 0.2 against the best non-learning method's 1.0: claim 2
        // holds.
        let md = markdown(&table(0.2, "ok"), &[], 0.0);
        assert!(verdict_of(&md, "### 2."), "{md}");
        // 0.6 against 1.0 is not "at most half": it does not.
        let md = markdown(&table(0.6, "ok"), &[], 0.0);
        assert!(!verdict_of(&md, "### 2."), "{md}");
        // Claim 4: equal converged RMSE (0.3 both) does not hold; a fixed_offset that was
        // stopped by the force limit counts as worse, and its reason is shown.
        assert!(!verdict_of(
            &markdown(&table(0.2, "ok"), &[], 0.0),
            "### 4."
        ));
        let md = markdown(&table(0.2, "failed"), &[], 0.0);
        assert!(verdict_of(&md, "### 4."), "{md}");
        assert!(md.contains("stopped: force limit"), "{md}");
    }
}
