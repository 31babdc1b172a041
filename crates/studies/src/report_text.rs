//! The report's text, aggregate table and plot, written from the joined summary table of
//! [`crate::report`] (one row per method, case and seed). Every figure is a mean over seeds
//! with its 95 % bootstrap interval, and every verdict a paired comparison over seeds
//! ([`crate::stats`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use controllers::wiping::Method;

use crate::stats::{self, Estimate, Paired, Verdict};
use crate::sweep::{CellStatus, StudyError, Table};
use crate::tune::Tuned;

/// The main cases: the ideal-sensing reference and the stress stages run on these (a
/// plane, an unknown incline, an unknown surface curved both ways, a translating and a
/// rotating surface, and the wash-back).
pub const MAIN: [&str; 6] = [
    "wipe_flat",
    "wipe_incline_10deg_unknown",
    "wipe_dome_unknown",
    "wipe_translating",
    "wipe_rotating",
    "wipe_washback",
];

/// A stress stage: its case suffix, what it changes, and the overrides that change it
/// (laid over the standard randomised world).
pub struct Stress {
    /// The case suffix (`_physics`).
    pub suffix: &'static str,
    /// What it changes, for the report.
    pub what: &'static str,
    /// The overrides, as `FIELD=VALUE`.
    pub sets: &'static [&'static str],
}

/// The stress stages.
pub const STRESSES: [Stress; 3] = [
    Stress {
        suffix: "_physics",
        what: "MuJoCo's default frictional impedance (`solreffriction 0.02 1`, ten times stiffer than the shipped `0.2 1`) at 10 kHz physics under the 1 kHz controller, a rate at which the friction's figure has converged (`cargo xtask convergence` measures it against the timestep): stick-slip kept",
        sets: &["scene.physics_hz=10000.0", "scene.solreffriction=[0.02, 1.0]"],
    },
    Stress {
        suffix: "_sensing",
        what: "the tracker's calibration error at the top of its range (2 mm and 1 degree), an occlusion of 100-300 ms every 5 s on average, and five times the wrist's drift (0.05 N/sqrt(s))",
        sets: &[
            "randomize.tracker_bias_mm=[2.0, 2.0]",
            "randomize.tracker_bias_deg=[1.0, 1.0]",
            "randomize.tracker_dropout_rate_hz=[0.2, 0.2]",
            "sensing.wrist.drift_force_n_per_sqrt_s=0.05",
            "sensing.wrist.drift_torque_nm_per_sqrt_s=0.001",
        ],
    },
    Stress {
        suffix: "_robot",
        what: "every link and the tool 10 % heavier than the controller's model, the tool's centre of mass 5 mm off on each axis, the Panda's identified joint friction in full and twice the joint damping",
        sets: &[
            "randomize.link_mass_scale=[1.1, 1.1]",
            "randomize.tool_mass_scale=[1.1, 1.1]",
            "randomize.tool_com_shift_m=[0.005, 0.005]",
            "randomize.joint_coulomb_scale=[1.0, 1.0]",
            "randomize.joint_damping_scale=[2.0, 2.0]",
        ],
    },
];

/// One stage's figures for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct StageTime {
    /// The stage's plan name.
    pub name: String,
    /// Its cells.
    pub cells: usize,
    /// Cells run now (the rest were finished and reused).
    pub ran: usize,
    /// Its wall time (s).
    pub wall_s: f64,
}

/// The suffix of the ideal-sensing reference cases (`wipe_flat_ideal`, ...).
pub const IDEAL_SUFFIX: &str = "_ideal";

/// What a stopped run scores in a paired comparison of a force figure (N): the target
/// force, as if it had not touched the surface at all (the tuning's penalty).
pub const PENALTY_N: f64 = crate::tune::PENALTY_N;

/// What a stopped run scores on the path on the surface (mm): more than the pattern's own
/// size.
pub const PENALTY_MM: f64 = 100.0;

/// The metrics of the method-by-case table: (column, heading).
pub const TABLE_METRICS: [(&str, &str); 12] = [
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
    ("coverage", "coverage"),
    ("force_limit_ticks", "ticks over +50 %"),
];

/// The columns of the report's main table, with their interval (the rest are in
/// `aggregate.csv`).
const SHOWN: [(&str, &str); 8] = [
    ("converged_rmse", "converged RMSE (N)"),
    ("first_period_rmse", "first period (N)"),
    ("learned_first_period_rmse", "learned first period (N)"),
    ("learned_touchdown_force_max", "learned touch-down peak (N)"),
    ("surface_path_rmse_mm", "path on the surface (mm)"),
    ("contact_loss_fraction", "contact loss"),
    ("coverage", "coverage"),
    ("force_limit_ticks", "ticks over +50 %"),
];

/// One run: its seed, how it ended, its row.
#[derive(Debug, Clone, Copy)]
struct Run {
    seed: usize,
    status: CellStatus,
    row: usize,
}

/// The table's runs by method and case, in seed order.
pub struct RunsByCase<'a> {
    t: &'a Table,
    runs: BTreeMap<(String, String), Vec<Run>>,
    /// The cases in table order.
    pub cases: Vec<String>,
    /// The methods the table holds, in [`Method::ALL`]'s order.
    pub methods: Vec<Method>,
}

impl<'a> RunsByCase<'a> {
    /// Indexes `t`.
    pub fn new(t: &'a Table) -> RunsByCase<'a> {
        let mut runs: BTreeMap<(String, String), Vec<Run>> = BTreeMap::new();
        for r in 0..t.rows.len() {
            let key = (
                t.get(r, "method").unwrap_or("").to_string(),
                t.get(r, "case").unwrap_or("").to_string(),
            );
            let seed = t.get(r, "seed").and_then(|v| v.parse().ok()).unwrap_or(1);
            runs.entry(key).or_default().push(Run {
                seed,
                status: t.status(r),
                row: r,
            });
        }
        for v in runs.values_mut() {
            v.sort_by_key(|r| r.seed);
        }
        let methods = Method::ALL
            .into_iter()
            .filter(|m| runs.keys().any(|(name, _)| name == m.name()))
            .collect();
        RunsByCase {
            t,
            runs,
            cases: t.distinct("case"),
            methods,
        }
    }

    /// Whether the table holds `case`.
    pub fn has_case(&self, case: &str) -> bool {
        self.cases.iter().any(|c| c == case)
    }

    fn runs(&self, m: Method, case: &str) -> &[Run] {
        self.runs_named(m.name(), case)
    }

    fn runs_named(&self, method: &str, case: &str) -> &[Run] {
        self.runs
            .get(&(method.to_string(), case.to_string()))
            .map_or(&[], Vec::as_slice)
    }

    /// The methods of the table that are not the report's (`--with`), sorted.
    pub fn outside_methods(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .runs
            .keys()
            .map(|(m, _)| m.clone())
            .filter(|m| !Method::ALL.iter().any(|b| b.name() == m))
            .filter(|m| {
                !controllers::handover::HandoverMethod::ALL
                    .iter()
                    .any(|h| h.name() == m)
            })
            .collect();
        v.dedup();
        v
    }

    /// The cases `method` ran, in table order.
    pub fn cases_of(&self, method: &str) -> Vec<String> {
        self.cases
            .iter()
            .filter(|c| !self.runs_named(method, c).is_empty())
            .cloned()
            .collect()
    }

    fn number(&self, run: &Run, column: &str) -> f64 {
        self.t
            .get(run.row, column)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }

    /// `column` of the completed runs of `m` on `case`, with its interval.
    pub fn estimate(&self, m: Method, case: &str, column: &str) -> Option<Estimate> {
        stats::mean_ci(&self.completed(m, case, column))
    }

    /// The mean of `column` over the completed runs (NaN when none; no interval drawn).
    pub fn mean(&self, m: Method, case: &str, column: &str) -> f64 {
        let x = self.completed(m, case, column);
        if x.is_empty() {
            f64::NAN
        } else {
            x.iter().sum::<f64>() / x.len() as f64
        }
    }

    /// `column` of the runs of `m` on `case` that ran to their end (finite values only).
    fn completed(&self, m: Method, case: &str, column: &str) -> Vec<f64> {
        self.completed_named(m.name(), case, column)
    }

    /// [`RunsByCase::completed`] of a method by its name (an outside method's).
    pub fn completed_named(&self, method: &str, case: &str, column: &str) -> Vec<f64> {
        self.runs_named(method, case)
            .iter()
            .filter(|r| r.status == CellStatus::Ok)
            .map(|r| self.number(r, column))
            .filter(|v| v.is_finite())
            .collect()
    }

    /// `column` per seed, a stopped run scoring `penalty` or the worst completed run of
    /// its case (every method, every seed), whichever is larger, so that stopping never
    /// scores better than finishing (a run that could not run at all, or a value missing,
    /// is left out).
    fn per_seed(&self, m: Method, case: &str, column: &str, penalty: f64) -> BTreeMap<usize, f64> {
        self.per_seed_named(m.name(), case, column, penalty)
    }

    /// [`RunsByCase::per_seed`] of a method by its name (an outside method's).
    pub fn per_seed_named(
        &self,
        method: &str,
        case: &str,
        column: &str,
        penalty: f64,
    ) -> BTreeMap<usize, f64> {
        let stopped = penalty.max(self.worst_completed(case, column));
        self.runs_named(method, case)
            .iter()
            .filter_map(|r| match r.status {
                CellStatus::Ok => Some((r.seed, self.number(r, column))),
                CellStatus::Failed => Some((r.seed, stopped)),
                _ => None,
            })
            .filter(|(_, v)| v.is_finite())
            .collect()
    }

    /// The largest `column` of a completed run of `case`, any method and seed (-inf when
    /// none completed).
    fn worst_completed(&self, case: &str, column: &str) -> f64 {
        self.runs
            .iter()
            .filter(|((_, c), _)| c == case)
            .flat_map(|(_, runs)| runs)
            .filter(|r| r.status == CellStatus::Ok)
            .map(|r| self.number(r, column))
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Runs of `m` on `case`: (completed, stopped, could not run).
    fn counts(&self, m: Method, case: &str) -> (usize, usize, usize) {
        let runs = self.runs(m, case);
        let n = |s: CellStatus| runs.iter().filter(|r| r.status == s).count();
        (
            n(CellStatus::Ok),
            n(CellStatus::Failed),
            runs.len() - n(CellStatus::Ok) - n(CellStatus::Failed),
        )
    }

    /// The first stop reason of `m` on `case` (empty when none stopped).
    fn reason(&self, m: Method, case: &str) -> String {
        self.runs(m, case)
            .iter()
            .find(|r| r.status != CellStatus::Ok)
            .and_then(|r| self.t.get(r.row, "error"))
            .unwrap_or("")
            .to_string()
    }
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

/// `mean [lo, hi]`, or `-`.
pub(crate) fn fmt_ci(e: Option<Estimate>) -> String {
    match e {
        None => "-".into(),
        Some(e) if e.n == 1 => fmt(e.mean),
        Some(e) => format!("{} [{}, {}]", fmt(e.mean), fmt(e.lo), fmt(e.hi)),
    }
}

/// `, k stopped` (and `, j could not run`) for a cell's runs, or nothing.
pub(crate) fn fmt_stops(c: &RunsByCase<'_>, m: Method, case: &str) -> String {
    let (_, stopped, error) = c.counts(m, case);
    let mut s = String::new();
    if stopped > 0 {
        let _ = write!(s, " ({stopped} stopped)");
    }
    if error > 0 {
        let _ = write!(s, " ({error} could not run)");
    }
    s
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
Every force figure is MuJoCo's contact force between the pad and the surface. Windows: *converged RMSE* and *p95 error*: the last three periods of the last execution; *touch-down peak*: the peak contact force in period 0 (approach end, first contact, first oscillation) of the first execution, *learned touch-down peak* the same of the last; *learned settle*: from the last execution's first contact until the error stays within 10 % of the target for 0.5 s; *first period*: period 1 of the first execution (cold); *learned first period*: period 1 of the last execution; *periods to converge*: the first period, counted across executions, that starts three periods under 10 % of the target; *path on the surface*: the tool in the true surface frame against the pattern, counted periods of the last execution; *contact loss*: share of ticks out of contact after the settle time.

**Seeds.** Every case runs once per seed; seed K is sensing seed K in the world K drawn from `[randomize] preset = \"standard\"` (the surface's pose, friction 0.3-0.8, the pad's stiffness, the start posture, the simulated arm's masses against the controller's model, the Panda's joint friction, the tracker's calibration error and occlusions, the believed pose of an unknown surface seen once through the tracker, and each execution's phase, frequency and amplitude of a moving surface's motion; see docs/scenarios.md). A figure is the mean over the seeds that ran to their end, with its 95 % bootstrap interval in brackets; a cell's stopped runs (for example on the force limit of 4 times the target) are counted beside it and left out of its mean. A claim is judged **paired by seed**: per seed, the margin by which it holds (a stopped run scoring 5 N on a force figure, 100 mm on the path); it **holds** where the 95 % interval of the mean margin lies above zero, **does not hold** where it lies below, and is **not separable** where it contains zero. The share of seeds in which the margin was positive is given beside it. Sensing is the realistic preset the scenarios ship with; the ideal-sensing table is a reference column, not a result.
";

/// How the report ran.
pub struct RunInfo<'a> {
    /// Its wall time (s).
    pub wall_s: f64,
    /// Seeds per case.
    pub seeds: usize,
    /// Each stage: name, cells, cells run now, wall time (s).
    pub stages: &'a [StageTime],
}

/// The Markdown report; `tuned` holds each method's tuned configuration (none where a
/// method was not tuned).
pub fn markdown(t: &Table, tuned: &[(Method, Option<Tuned>)], run: &RunInfo<'_>) -> String {
    let c = RunsByCase::new(t);
    let mut s = String::new();
    let _ = writeln!(s, "# Methods on the wiping benchmark\n");
    let _ = writeln!(
        s,
        "Written by `cargo xtask report` ({} seeds per case; this run: {:.0} s on this machine, finished cells reused).\n",
        run.seeds, run.wall_s
    );
    s.push_str(&stage_table(run.stages));
    let _ = writeln!(s, "\n{WINDOWS}\n## Methods\n\n{METHOD_NOTES}");
    s.push_str(&tuning_table(tuned, crate::tune::TaskClass::OneArm));
    s.push_str(&case_table(&c));
    s.push_str(&transfer_table(&c));
    s.push_str(&claims(&c, Method::CcdmpLwpr));
    s.push_str(&claims(&c, Method::CcdmpLwprDetail));
    s.push_str(&targets(&c));
    for stress in &STRESSES {
        s.push_str(&stress_table(&c, stress));
    }
    s.push_str(&ideal_table(&c));
    s
}

fn stage_table(stages: &[StageTime]) -> String {
    let mut s = String::from("| stage | cells | run now | wall time (s) |\n|---|---|---|---|\n");
    for t in stages {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.0} |",
            t.name, t.cells, t.ran, t.wall_s
        );
    }
    s
}

fn case_table(c: &RunsByCase<'_>) -> String {
    let mut s = String::from("\n## Every method on every case\n\nMean [95 % interval] over the seeds; `aggregate.csv` has every metric.\n\n| case | method |");
    for (_, h) in SHOWN {
        let _ = write!(s, " {h} |");
    }
    let _ = write!(s, " runs |\n|---|---|{}\n", "---|".repeat(SHOWN.len() + 1));
    for case in c.cases.iter().filter(|x| is_scenario_case(x)) {
        for &m in &c.methods {
            let _ = write!(s, "| {case} | {m} |");
            for (col, _) in SHOWN {
                let _ = write!(s, " {} |", fmt_ci(c.estimate(m, case, col)));
            }
            let (ok, stopped, error) = c.counts(m, case);
            let why = if stopped + error > 0 {
                format!(": {}", c.reason(m, case))
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                " {ok} ran, {stopped} stopped, {error} could not run{why} |"
            );
        }
    }
    s
}

/// The tuning worlds' corners, as the tuning table says them (empty where the class has
/// none).
fn corner_text(class: crate::tune::TaskClass) -> String {
    use crate::tune::Corner;
    let seeds = class.corner_seeds();
    if seeds.is_empty() {
        return String::new();
    }
    // `field` value, each pin of a corner.
    let pins = |corner: Corner| -> String {
        let pins: Vec<String> = corner
            .overrides()
            .iter()
            .map(|(k, v)| format!("`{}` {}", k.trim_start_matches("randomize."), v))
            .collect();
        pins.join(", ")
    };
    let heavy = class.seeds_at(Corner::Heavy);
    let heavy = if heavy.is_empty() {
        String::new()
    } else {
        format!(
            ", seed {heavy:?} at its heaviest, least damped corner ({})",
            pins(Corner::Heavy)
        )
    };
    format!(
        ", seed {seeds:?} at the preset's stiffest, least damped corner ({}; the other ranges drawn){heavy}, where a gain that limit-cycles anywhere in the range scores as a stop",
        pins(Corner::Stiff)
    )
}

/// Each method's tuning: parameter, final range, chosen value, objective and budget.
pub(crate) fn tuning_table(
    tuned: &[(Method, Option<Tuned>)],
    class: crate::tune::TaskClass,
) -> String {
    let mut s = format!(
        "\n## Tuning\n\n`cargo xtask tune` ({}): seeded random search, {} evaluations a method ({} a round: the first uniform over the ranges, its first candidate the defaults{}; later rounds perturb the best; a range whose best value sits at its edge is widened before the next round, and such a round may extend the budget). Tuning set: `{}/` (never a case below), each scene in the world seeds {:?} of the standard `[randomize]` preset{} (protocol {}). Objective: the mean over the set of (converged RMSE + learned first-period RMSE) / 2, a stopped or limit-cycling run (converged above {} N) scoring {} N or the worst completed run of its scene, whichever is larger, in both.\n\n| method | parameter | range searched | chosen | objective (N), defaults → tuned | evaluations |\n|---|---|---|---|---|---|\n",
        "`studies::tune`",
        crate::tune::BUDGET,
        crate::tune::ROUND,
        if class.protocol() >= 4 {
            ", its second the class's committed choice before the tuning, each range widened to hold it"
        } else {
            ""
        },
        class.tuning_dir().display(),
        class.worlds().iter().map(|w| w.seed).collect::<Vec<_>>(),
        corner_text(class),
        class.protocol(),
        crate::tune::LIMIT_CYCLE_N,
        crate::tune::PENALTY_N
    );
    for (m, t) in tuned {
        let Some(t) = t else {
            let _ = writeln!(
                s,
                "| {m} | not tuned under protocol {}: its defaults | | | | |",
                class.protocol()
            );
            continue;
        };
        for (i, (field, value)) in t.wiping.iter().enumerate() {
            let range = t
                .ranges
                .get(field)
                .map(|&[lo, hi]| {
                    // A widened end is a product (0.018000000000000002): four digits.
                    let [lo, hi] = [lo, hi].map(|v| crate::stats::significant(v, 4));
                    format!("{lo} to {hi}")
                })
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

/// Whether `case` is a hand-over case (`scenarios/handover_*.toml`: the report's hand-over
/// section's, not the wiping tables').
pub fn is_handover_case(case: &str) -> bool {
    case.starts_with("handover_")
}

/// A shipped scenario's case (not a transfer case, an ideal-sensing reference or a stress).
fn is_scenario_case(c: &str) -> bool {
    !c.starts_with("transfer_")
        && !is_handover_case(c)
        && !c.ends_with(IDEAL_SUFFIX)
        && !STRESSES.iter().any(|st| c.ends_with(st.suffix))
}

/// Converged RMSE per main case and method: realistic (mean over seeds) beside ideal (one
/// run in the nominal world).
fn ideal_table(c: &RunsByCase<'_>) -> String {
    let mut s = String::from(
        "\n## Reference: ideal sensing\n\nConverged RMSE (N): the realistic mean over the seeds (randomised worlds) beside one run under ideal sensing (exact wrist force, surface pose and joint angles, no command delay) in the exact, nominal world.\n\n| case |",
    );
    for &m in &c.methods {
        let _ = write!(s, " {m} realistic | {m} ideal |");
    }
    let _ = write!(s, "\n|---|{}\n", "---|---|".repeat(c.methods.len()));
    for case in MAIN {
        let _ = write!(s, "| {case} |");
        let ideal = format!("{case}{IDEAL_SUFFIX}");
        for &m in &c.methods {
            let _ = write!(
                s,
                " {}{} | {}{} |",
                fmt(c.mean(m, case, "converged_rmse")),
                fmt_stops(c, m, case),
                fmt(c.mean(m, &ideal, "converged_rmse")),
                fmt_stops(c, m, &ideal)
            );
        }
        s.push('\n');
    }
    s
}

/// The mean over `cases` of `column` (stopped: the penalty) per seed, for each method.
fn score_by_seed(
    c: &RunsByCase<'_>,
    m: Method,
    cases: &[String],
    column: &str,
    penalty: f64,
) -> BTreeMap<usize, f64> {
    let per: Vec<BTreeMap<usize, f64>> = cases
        .iter()
        .map(|case| c.per_seed(m, case, column, penalty))
        .collect();
    let seeds: Vec<usize> = per
        .first()
        .map(|p| p.keys().copied().collect())
        .unwrap_or_default();
    seeds
        .into_iter()
        .filter(|k| per.iter().all(|p| p.contains_key(k)))
        .map(|k| (k, per.iter().map(|p| p[&k]).sum::<f64>() / per.len() as f64))
        .collect()
}

/// One stress stage: converged RMSE per main case and method, and the ranking of the
/// methods by their mean over the main cases, without and with the stress.
fn stress_table(c: &RunsByCase<'_>, stress: &Stress) -> String {
    let name = stress.suffix.trim_start_matches('_');
    let mut s = format!(
        "\n## Stress: {name}\n\n{}. Converged RMSE (N), mean [95 % interval] over the seeds, the same worlds as the main table.\n\n| case | method | without | with the stress |\n|---|---|---|---|\n",
        capitalised(stress.what)
    );
    for case in MAIN {
        let stressed = format!("{case}{}", stress.suffix);
        for &m in &c.methods {
            let _ = writeln!(
                s,
                "| {case} | {m} | {}{} | {}{} |",
                fmt_ci(c.estimate(m, case, "converged_rmse")),
                fmt_stops(c, m, case),
                fmt_ci(c.estimate(m, &stressed, "converged_rmse")),
                fmt_stops(c, m, &stressed)
            );
        }
    }
    let rank = |suffix: &str| -> Vec<(Method, f64)> {
        let cases: Vec<String> = MAIN.iter().map(|x| format!("{x}{suffix}")).collect();
        let mut v: Vec<(Method, f64)> = c
            .methods
            .iter()
            .map(|&m| {
                let by = score_by_seed(c, m, &cases, "converged_rmse", PENALTY_N);
                let mean = if by.is_empty() {
                    f64::NAN
                } else {
                    by.values().sum::<f64>() / by.len() as f64
                };
                (m, mean)
            })
            .collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        v
    };
    let line = |v: &[(Method, f64)]| {
        v.iter()
            .map(|(m, x)| format!("`{m}` {}", fmt(*x)))
            .collect::<Vec<_>>()
            .join(" < ")
    };
    let _ = writeln!(
        s,
        "\nRanking by the mean converged RMSE over the main cases (a stopped run scores {PENALTY_N} N):\n\n- without: {}\n- with the stress: {}",
        line(&rank("")),
        line(&rank(stress.suffix))
    );
    s
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// The transfer cases in the table (warm), in order.
fn transfer_cases(c: &RunsByCase<'_>) -> Vec<String> {
    c.cases
        .iter()
        .filter(|x| x.starts_with("transfer_") && !x.ends_with("_cold"))
        .cloned()
        .collect()
}

/// Learned / cold first-period RMSE of `m` on transfer case `case`, per seed (a stopped
/// run scores the penalty on its side).
fn transfer_ratio(c: &RunsByCase<'_>, m: Method, case: &str) -> BTreeMap<usize, f64> {
    let warm = c.per_seed(m, case, "first_period_rmse", PENALTY_N);
    let cold = c.per_seed(m, &format!("{case}_cold"), "first_period_rmse", PENALTY_N);
    warm.iter()
        .filter_map(|(k, w)| cold.get(k).map(|c| (*k, w / c)))
        .filter(|(_, r)| r.is_finite())
        .collect()
}

fn transfer_table(c: &RunsByCase<'_>) -> String {
    let mut s = String::from(
        "\n## Transfer: learned on an unknown surface, run on a changed task\n\n\
         One execution from the learned state (of the same seed's source run) against one cold execution of the same case; \
         first-period RMSE (N), mean [95 % interval] over the seeds. `transfer_dome_*` learn on `wipe_dome_unknown`, the others on \
         `wipe_incline_10deg_unknown`. Methods that learn nothing start cold in both.\n\n\
         | case | method | cold first period | learned first period | learned / cold |\n|---|---|---|---|---|\n",
    );
    for case in transfer_cases(c) {
        let cold = format!("{case}_cold");
        for &m in &c.methods {
            let ratio: Vec<f64> = transfer_ratio(c, m, &case).into_values().collect();
            let _ = writeln!(
                s,
                "| {case} | {m} | {}{} | {}{} | {} |",
                fmt_ci(c.estimate(m, &cold, "first_period_rmse")),
                fmt_stops(c, m, &cold),
                fmt_ci(c.estimate(m, &case, "first_period_rmse")),
                fmt_stops(c, m, &case),
                fmt_ci(stats::mean_ci(&ratio))
            );
        }
    }
    s
}

/// The moving surfaces of claim 1.
const MOVING: [&str; 6] = [
    "wipe_rotating",
    "wipe_translating",
    "wipe_rotating_fast",
    "wipe_translating_fast",
    "wipe_rotating_translating",
    "wipe_washback",
];
/// The unknown static surfaces of claims 2 and 4 and the targets.
const UNKNOWN: [&str; 5] = [
    "wipe_incline_10deg_unknown",
    "wipe_incline_20deg_unknown",
    "wipe_bump_unknown",
    "wipe_cylinder_unknown",
    "wipe_dome_unknown",
];
/// The unknown reliefs beyond the feedback loops' bandwidth: claim 2's fast regime, judged
/// apart (`docs/bandwidth.md`; their scenario files state each one's frequency).
const FAST: [&str; 2] = ["wipe_ribs_fast_unknown", "wipe_bump_fast_unknown"];
/// The methods that do not learn across executions (claim 2's comparators).
const NOT_LEARNING: [Method; 3] = [Method::Ccdmp, Method::ImpedancePi, Method::WorldDmpForce];

/// Per-seed margins `f(seed)` over the seeds every input has.
fn margins(parts: &[BTreeMap<usize, f64>], f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    let Some(first) = parts.first() else {
        return Vec::new();
    };
    first
        .keys()
        .filter(|k| parts.iter().all(|p| p.contains_key(k)))
        .map(|k| f(&parts.iter().map(|p| p[k]).collect::<Vec<_>>()))
        .collect()
}

/// The margin `worse − better` of `column` per seed between two (method, case) groups of
/// runs, a stopped run scoring `penalty` (or its case's worst), paired by seed.
pub(crate) fn paired_margin(
    c: &RunsByCase<'_>,
    (worse, better): ((&str, &str), (&str, &str)),
    column: &str,
    penalty: f64,
) -> Option<Paired> {
    let a = c.per_seed_named(worse.0, worse.1, column, penalty);
    let b = c.per_seed_named(better.0, better.1, column, penalty);
    let margins: Vec<f64> = a
        .iter()
        .filter_map(|(k, x)| b.get(k).map(|y| x - y))
        .collect();
    stats::paired(&margins)
}

/// `**verdict**: mean margin M [lo, hi] over n seeds, positive in k of n (x %)`.
pub(crate) fn fmt_paired(p: Option<Paired>, unit: &str) -> String {
    match p {
        None => "**not separable** (no seeds to compare)".into(),
        Some(p) => format!(
            "**{}**: mean margin {}{} [{}, {}] over {} seeds, positive in {} of them ({:.0} %)",
            p.verdict,
            fmt(p.margin.mean),
            if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            },
            fmt(p.margin.lo),
            fmt(p.margin.hi),
            p.margin.n,
            (p.share * p.margin.n as f64).round(),
            100.0 * p.share
        ),
    }
}

fn verdict_of(p: &Option<Paired>) -> Verdict {
    p.map_or(Verdict::NotSeparable, |p| p.verdict)
}

fn strings(cases: &[&str]) -> Vec<String> {
    cases.iter().map(std::string::ToString::to_string).collect()
}

/// The paper's claims judged on `subject` (`ccdmp_lwpr`, the paper's method, or its
/// extension `ccdmp_lwpr_detail`), paired by seed.
fn claims(c: &RunsByCase<'_>, subject: Method) -> String {
    let title = if subject == Method::CcdmpLwpr {
        "The paper's claims, judged on `ccdmp_lwpr` (the paper's method as published)"
    } else {
        "The same claims for `ccdmp_lwpr_detail` (this project's extension)"
    };
    let mut s = format!("\n## {title}\n\nEach verdict is paired by seed (see the windows above): a margin whose interval contains zero is no result.\n");
    s.push_str(&claim_moving(c, subject));
    s.push_str(&claim_first_period(c, subject));
    s.push_str(&claim_transfer(c, subject));
    s.push_str(&claim_force_needed(c, subject));
    s
}

fn claim_moving(c: &RunsByCase<'_>, subject: Method) -> String {
    let mut s = String::from("\n### 1. CC-DMP keeps force and path on rotating and moving surfaces (against `impedance_pi` and `world_dmp_force`)\n\n| case | method | converged RMSE (N) | path on the surface (mm) |\n|---|---|---|---|\n");
    for case in MOVING {
        for m in [subject, Method::ImpedancePi, Method::WorldDmpForce] {
            let _ = writeln!(
                s,
                "| {case} | {m} | {}{} | {} |",
                fmt_ci(c.estimate(m, case, "converged_rmse")),
                fmt_stops(c, m, case),
                fmt_ci(c.estimate(m, case, "surface_path_rmse_mm"))
            );
        }
    }
    let cases = strings(&MOVING);
    let mut parts = Vec::new();
    s.push_str("\nMargins (the comparator's mean over the moving surfaces minus `");
    let _ = writeln!(s, "{subject}`'s, per seed):\n");
    for other in [Method::ImpedancePi, Method::WorldDmpForce] {
        for (col, unit, penalty) in [
            ("converged_rmse", "N", PENALTY_N),
            ("surface_path_rmse_mm", "mm", PENALTY_MM),
        ] {
            let a = score_by_seed(c, subject, &cases, col, penalty);
            let b = score_by_seed(c, other, &cases, col, penalty);
            let p = stats::paired(&margins(&[a, b], |v| v[1] - v[0]));
            parts.push(verdict_of(&p));
            let _ = writeln!(s, "- `{col}` against `{other}`: {}", fmt_paired(p, unit));
        }
    }
    let _ = writeln!(
        s,
        "\nVerdict: **{}** (it holds where all four margins hold; a stopped run scores {PENALTY_N} N and {PENALTY_MM} mm).\n",
        stats::all_of(&parts)
    );
    s
}

fn claim_first_period(c: &RunsByCase<'_>, subject: Method) -> String {
    let mut s = claim_first_period_on(
        c,
        subject,
        &UNKNOWN,
        "### 2. After learning, the same surface is wiped at the right force from the first period (against the best method that does not learn, per case)",
    );
    if FAST.iter().any(|case| c.has_case(case)) {
        s.push_str(&claim_first_period_on(
            c,
            subject,
            &FAST,
            "### 2, fast. The same claim where feedback cannot follow: reliefs that pass under the pad around and above the feedback loops' −3 dB frequencies (4.8-6.2 Hz, `docs/bandwidth.md`; each case's frequency is in its scenario file), judged separately",
        ));
    }
    s
}

/// Claim 2 on `cases` under `heading`: the table and its verdict.
fn claim_first_period_on(
    c: &RunsByCase<'_>,
    subject: Method,
    cases: &[&str],
    heading: &str,
) -> String {
    let mut s = format!("\n{heading}\n\n| case | `{subject}` learned first period (N) | best not learning: method | its learned first period (N) | `{subject}` learned touch-down peak (N) |\n|---|---|---|---|---|\n");
    let mut a_parts = Vec::new();
    let mut b_parts = Vec::new();
    for &case in cases {
        // The strongest comparator per case (lowest mean), which only makes the claim harder.
        let best = NOT_LEARNING
            .iter()
            .copied()
            .map(|m| (m, c.mean(m, case, "learned_first_period_rmse")))
            .filter(|(_, x)| x.is_finite())
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map_or(Method::Ccdmp, |(m, _)| m);
        let _ = writeln!(
            s,
            "| {case} | {}{} | {best} | {}{} | {} |",
            fmt_ci(c.estimate(subject, case, "learned_first_period_rmse")),
            fmt_stops(c, subject, case),
            fmt_ci(c.estimate(best, case, "learned_first_period_rmse")),
            fmt_stops(c, best, case),
            fmt_ci(c.estimate(subject, case, "learned_touchdown_force_max"))
        );
        a_parts.push(c.per_seed(subject, case, "learned_first_period_rmse", PENALTY_N));
        b_parts.push(c.per_seed(best, case, "learned_first_period_rmse", PENALTY_N));
    }
    let n = cases.len();
    let mut all = a_parts;
    all.extend(b_parts);
    let p = stats::paired(&margins(&all, |v| {
        (0..n).map(|i| 0.5 * v[n + i] - v[i]).sum::<f64>() / n as f64
    }));
    let _ = writeln!(
        s,
        "\nVerdict: {} (margin: half the best non-learning method's learned first period minus `{subject}`'s, averaged over the unknown surfaces, per seed).\n",
        fmt_paired(p, "N")
    );
    s
}

fn claim_transfer(c: &RunsByCase<'_>, subject: Method) -> String {
    let mut s = format!("\n### 3. A coupling learned over the contact position transfers to a new path, speed and amplitude where a phase-indexed one does not (against `phase_ilc`)\n\n| case | `{subject}` learned / cold | `phase_ilc` learned / cold | margin (ratio) |\n|---|---|---|---|\n");
    let cases = transfer_cases(c);
    let mut parts = Vec::new();
    for case in &cases {
        let a = transfer_ratio(c, subject, case);
        let b = transfer_ratio(c, Method::PhaseIlc, case);
        let stat =
            |m: &BTreeMap<usize, f64>| stats::mean_ci(&m.values().copied().collect::<Vec<_>>());
        let per = stats::paired(&margins(&[a.clone(), b.clone()], |v| v[1] - v[0]));
        let _ = writeln!(
            s,
            "| {case} | {} | {} | {} |",
            fmt_ci(stat(&a)),
            fmt_ci(stat(&b)),
            per.map_or("-".into(), |p| format!(
                "{} {}",
                fmt_ci(Some(p.margin)),
                p.verdict
            ))
        );
        parts.push(a);
        parts.push(b);
    }
    let p = stats::paired(&margins(&parts, |v| {
        let k = v.len() / 2;
        (0..k).map(|i| v[2 * i + 1] - v[2 * i]).sum::<f64>() / k.max(1) as f64
    }));
    let _ = writeln!(
        s,
        "\nVerdict: {} (margin: `phase_ilc`'s learned / cold ratio minus `{subject}`'s, averaged over the {} transfer cases, per seed).\n",
        fmt_paired(p, ""),
        cases.len()
    );
    s
}

fn claim_force_needed(c: &RunsByCase<'_>, subject: Method) -> String {
    let mut s = format!("\n### 4. The force controller is needed on an unknown surface (against `fixed_offset`)\n\n| case | `{subject}` converged RMSE (N) | `fixed_offset` converged RMSE (N) |\n|---|---|---|\n");
    for case in UNKNOWN {
        let _ = writeln!(
            s,
            "| {case} | {}{} | {}{} |",
            fmt_ci(c.estimate(subject, case, "converged_rmse")),
            fmt_stops(c, subject, case),
            fmt_ci(c.estimate(Method::FixedOffset, case, "converged_rmse")),
            fmt_stops(c, Method::FixedOffset, case)
        );
    }
    let cases = strings(&UNKNOWN);
    let a = score_by_seed(c, subject, &cases, "converged_rmse", PENALTY_N);
    let b = score_by_seed(c, Method::FixedOffset, &cases, "converged_rmse", PENALTY_N);
    let p = stats::paired(&margins(&[a, b], |v| v[1] - v[0]));
    let _ = writeln!(
        s,
        "\nVerdict: {} (margin: `fixed_offset`'s converged RMSE minus `{subject}`'s, averaged over the unknown surfaces, per seed; a stopped run scores {PENALTY_N} N).",
        fmt_paired(p, "N")
    );
    s
}

/// The earlier issues' target: the learned first period at most 0.4 of the cold one on
/// the unknown surfaces, for each method that learns (mean over seeds of the ratio).
fn targets(c: &RunsByCase<'_>) -> String {
    let learners: Vec<Method> = c.methods.iter().copied().filter(|m| m.learns()).collect();
    let mut s = String::from(
        "\n## Target: the learned first period at most 0.4 of the cold first period\n\nLearned / cold first-period RMSE of each method that learns, on every unknown surface, mean [95 % interval] over the seeds (a target of earlier issues for the best learning method shipped; met where the interval's upper end is at most 0.4).\n\n| case |",
    );
    for m in &learners {
        let _ = write!(s, " {m} |");
    }
    let _ = write!(s, "\n|---|{}\n", "---|".repeat(learners.len()));
    let mut met = vec![true; learners.len()];
    for case in UNKNOWN {
        let _ = write!(s, "| {case} |");
        for (i, m) in learners.iter().enumerate() {
            let learned = c.per_seed(*m, case, "learned_first_period_rmse", f64::NAN);
            let cold = c.per_seed(*m, case, "first_period_rmse", f64::NAN);
            let r: Vec<f64> = margins(&[learned, cold], |v| v[0] / v[1]);
            let e = stats::mean_ci(&r);
            met[i] &= e.is_some_and(|e| e.hi <= 0.4);
            let _ = write!(s, " {} |", fmt_ci(e));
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

/// One row per method and case: runs, stops, and for every metric of [`TABLE_METRICS`]
/// the mean and the 95 % interval over the completed seeds.
pub fn aggregate(t: &Table) -> Table {
    let c = RunsByCase::new(t);
    let mut header: Vec<String> = [
        "method",
        "case",
        "runs",
        "completed",
        "stopped",
        "could_not_run",
    ]
    .map(String::from)
    .to_vec();
    for (col, _) in TABLE_METRICS {
        for part in ["mean", "ci_lo", "ci_hi"] {
            header.push(format!("{col}_{part}"));
        }
    }
    let mut rows = Vec::new();
    for case in &c.cases {
        for &m in &c.methods {
            let (ok, stopped, error) = c.counts(m, case);
            if ok + stopped + error == 0 {
                continue;
            }
            let mut row = vec![
                m.to_string(),
                case.clone(),
                (ok + stopped + error).to_string(),
                ok.to_string(),
                stopped.to_string(),
                error.to_string(),
            ];
            for (col, _) in TABLE_METRICS {
                match c.estimate(m, case, col) {
                    Some(e) => row.extend([e.mean, e.lo, e.hi].map(|v| v.to_string())),
                    None => row.extend([(); 3].map(|_| String::new())),
                }
            }
            rows.push(row);
        }
    }
    Table { header, rows }
}

/// Points of a figure: per series, its (x, y) points.
type Series = Vec<Vec<(f64, f64)>>;

/// The points of [`plot`]: per method, `metric`'s mean on each case (x: the case's index,
/// each method set a little apart), positive values only; and the log axis' range.
fn plot_points(cells: &RunsByCase<'_>, names: &[String], metric: &str) -> (Series, (f64, f64)) {
    let m = cells.methods.len().max(1) as f64;
    let series: Series = (cells.methods.iter().enumerate())
        .map(|(k, method)| {
            let dodge = 0.5 * (k as f64 - (m - 1.0) / 2.0) / m;
            (names.iter().enumerate())
                .map(|(i, c)| (i as f64 + dodge, cells.mean(*method, c, metric)))
                .filter(|(_, y)| y.is_finite() && *y > 0.0)
                .collect()
        })
        .collect();
    let (lo, hi) = series
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let range = if lo.is_finite() {
        (lo / 1.5, hi * 1.5)
    } else {
        (0.005, 20.0)
    };
    (series, range)
}

/// `metric` of every method across the (non-transfer) cases, log scale (labelled at 1-2-5
/// steps over the range the means span): each method one hue and one marker shape, set a
/// little apart within a case so that none hides another, the legend in a column beside
/// the plot.
pub fn plot(t: &Table, metric: &str, file: &Path) -> Result<(), StudyError> {
    use harness::figure::{self, Dashes, Entry, Line, Mark, Shape};
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let cells = RunsByCase::new(t);
    let names: Vec<String> = cells
        .cases
        .iter()
        .filter(|c| is_scenario_case(c))
        .cloned()
        .collect();
    let err = |e: &dyn std::fmt::Display| StudyError::io(file, e.to_string());
    let (series, (lo, hi)) = plot_points(&cells, &names, metric);
    let (labelled, minor) = figure::log_ticks(lo, hi);
    let plot_w = 1000;
    let mut svg = String::new();
    let mut dashes = Dashes::default();
    {
        let size = (plot_w + figure::LEGEND_WIDTH, 620);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (area, side) = root.split_horizontally(plot_w);
        let n = names.len().max(1);
        let y = (lo..hi)
            .log_scale()
            .with_key_points(labelled)
            .with_light_points(minor);
        let mut chart = ChartBuilder::on(&area)
            .caption(
                format!("{metric} by case and method (mean over seeds)"),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(200)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), y)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .axis_desc_style(("sans-serif", 15))
            .label_style(("sans-serif", 13))
            // The case names are drawn below, each starting at its tick (plotters centres a
            // rotated label on its tick, across the axis).
            .x_labels(n)
            .x_label_formatter(&|_| String::new())
            .y_desc(format!("{metric} (N, log scale)"))
            .y_label_formatter(&|v| figure::tick_label(*v))
            .draw()
            .map_err(|e| err(&e))?;
        let name_style = ("sans-serif", 12)
            .into_font()
            .transform(FontTransform::Rotate90)
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (i, name) in names.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(i as f64, lo));
            root.draw(&Text::new(name.clone(), (x, y + 8), name_style.clone()))
                .map_err(|e| err(&e))?;
        }
        let mut entries = Vec::new();
        for (k, (method, pts)) in cells.methods.iter().zip(&series).enumerate() {
            // Five shapes filled, then the same five open: ten methods apart.
            let mark = Mark {
                shape: Shape::nth(k),
                filled: k < Shape::ALL.len(),
                size: 4,
            };
            let colour = figure::hue(k);
            chart
                .draw_series(pts.iter().map(|&p| figure::marker(mark, p, colour)))
                .map_err(|e| err(&e))?;
            entries.push(Entry {
                label: method.name().to_string(),
                color: colour,
                line: Line::None,
                width: 1,
                mark: Some(mark),
            });
        }
        figure::legend(&side, &entries, &mut dashes).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    figure::write_svg(file, &dashes.finish(svg)).map_err(|e| StudyError::io(file, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joined table over 6 seeds: `converged_rmse` and `learned_first_period_rmse` per
    /// method on the unknown surfaces; the LWPR methods' learned first period is
    /// `lwpr_learned` plus a seed-dependent wiggle of `spread`.
    fn table(lwpr_learned: f64, spread: f64, fixed_status: &str) -> Table {
        let header = [
            "method",
            "case",
            "seed",
            "status",
            "error",
            "converged_rmse",
            "learned_first_period_rmse",
        ];
        let mut rows = Vec::new();
        for case in UNKNOWN {
            for m in Method::ALL {
                for k in 1..=6 {
                    let wiggle = if k % 2 == 0 { spread } else { -spread };
                    let (status, learned) = match m {
                        Method::CcdmpLwpr | Method::CcdmpLwprDetail => {
                            ("ok", lwpr_learned + wiggle)
                        }
                        Method::FixedOffset => (fixed_status, 2.0),
                        _ => ("ok", 1.0),
                    };
                    rows.push(
                        [
                            m.name(),
                            case,
                            &k.to_string(),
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
        }
        Table {
            header: header.map(String::from).to_vec(),
            rows,
        }
    }

    /// `converged_rmse.svg` from a made-up table (every method on the unknown cases, its
    /// RMSE spread over two decades): a marker per method and case, each method a shape
    /// and hue of its own, the legend in the column beside the plot, and the log axis
    /// labelled at three values at least. With `FIGURES_OUT=DIR` set, the figure is copied
    /// there to be looked at.
    #[test]
    fn the_converged_rmse_plot_has_markers_a_legend_column_and_log_labels() {
        let header = ["method", "case", "seed", "status", "converged_rmse"];
        let mut rows = Vec::new();
        for (i, case) in UNKNOWN.iter().enumerate() {
            for (k, m) in Method::ALL.iter().enumerate() {
                let v = 0.01 * 1.8f64.powi((k + i) as i32);
                rows.push(
                    [m.name(), case, "1", "ok", &v.to_string()]
                        .map(String::from)
                        .to_vec(),
                );
            }
        }
        let t = Table {
            header: header.map(String::from).to_vec(),
            rows,
        };
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("converged_rmse.svg");
        plot(&t, "converged_rmse", &file).unwrap();
        let text = std::fs::read_to_string(&file).unwrap();
        if let Some(out) = std::env::var_os("FIGURES_OUT") {
            std::fs::create_dir_all(&out).unwrap();
            std::fs::write(Path::new(&out).join("converged_rmse.svg"), &text).unwrap();
        }
        let doc = roxmltree::Document::parse(&text).unwrap();
        let elements: Vec<_> = doc
            .descendants()
            .filter(roxmltree::Node::is_element)
            .collect();
        let texts: Vec<(String, f64, &str)> = (elements.iter())
            .filter(|n| n.has_tag_name("text"))
            .map(|n| {
                let x = n.attribute("x").and_then(|v| v.parse().ok()).unwrap_or(0.0);
                let anchor = n.attribute("text-anchor").unwrap_or("start");
                (n.text().unwrap_or("").trim().to_string(), x, anchor)
            })
            .collect();
        let find = |label: &str| texts.iter().find(|t| t.0 == label);
        assert!(find("converged_rmse (N, log scale)").is_some());
        for m in Method::ALL {
            let entry = find(m.name()).unwrap_or_else(|| panic!("no legend entry {m}"));
            assert!(
                entry.1 > 1000.0,
                "{m}'s entry at x = {}: on the plot",
                entry.1
            );
        }
        let log = texts
            .iter()
            .filter(|t| t.2 == "end" && t.0.parse::<f64>().is_ok());
        assert!(log.count() >= 3, "{texts:?}");
        // Markers: circles, squares, triangles, diamonds and crosses.
        let count = |tag: &str| elements.iter().filter(|n| n.has_tag_name(tag)).count();
        let markers = count("circle") + count("rect") + count("polygon") + count("polyline");
        let points = Method::ALL.len() * (UNKNOWN.len() + 1);
        assert!(
            markers >= points,
            "{markers} markers for {points} points and entries"
        );
        assert!(
            count("circle") > 0 && count("polygon") > 0,
            "several shapes"
        );
    }

    fn verdict_of(md: &str, claim: &str) -> String {
        let section = &md[md.find(claim).expect("the claim is in the report")..];
        let line = section.lines().find(|l| l.starts_with("Verdict")).unwrap();
        let start = line.find("**").unwrap() + 2;
        let end = start + line[start..].find("**").unwrap();
        line[start..end].to_string()
    }

    fn md(t: &Table) -> String {
        markdown(
            t,
            &[],
            &RunInfo {
                wall_s: 0.0,
                seeds: 6,
                stages: &[],
            },
        )
    }

    #[test]
    fn verdicts_follow_the_paired_intervals() {
        // Learned first period 0.2 against the best non-learning method's 1.0 on every
        // seed: half of it is 0.5, a margin of 0.3 on every seed: claim 2 holds.
        assert_eq!(verdict_of(&md(&table(0.2, 0.0, "ok")), "### 2."), "holds");
        // 0.7 against 1.0: the margin is -0.2 on every seed: it does not hold.
        assert_eq!(
            verdict_of(&md(&table(0.7, 0.0, "ok")), "### 2."),
            "does not hold"
        );
        // 0.5 +- 0.3 by seed: the mean margin is 0 and its interval spans it.
        assert_eq!(
            verdict_of(&md(&table(0.5, 0.3, "ok")), "### 2."),
            "not separable"
        );
        // Claim 4: equal converged RMSE (0.3 both) on every seed: the margin is exactly
        // zero, an interval of zero width at zero, which separates nothing.
        assert_eq!(
            verdict_of(&md(&table(0.2, 0.0, "ok")), "### 4."),
            "not separable"
        );
        // A fixed_offset stopped on every seed scores the penalty: it holds, and the
        // stops are counted in the table.
        let text = md(&table(0.2, 0.0, "failed"));
        assert_eq!(verdict_of(&text, "### 4."), "holds");
        assert!(text.contains("(6 stopped)"), "{text}");
    }

    /// Claim 2's fast regime is its own verdict over the fast cases, beside the slow one
    /// (which it does not change), and absent from a table without them.
    #[test]
    fn claim_2_is_judged_apart_where_feedback_cannot_follow() {
        let mut t = table(0.7, 0.0, "ok");
        assert!(!md(&t).contains("### 2, fast."));
        let header: Vec<&str> = t.header.iter().map(String::as_str).collect();
        for case in FAST {
            for m in Method::ALL {
                for k in 1..=6 {
                    let learned = if m.learns() { "0.2" } else { "1.0" };
                    let row: Vec<String> = header
                        .iter()
                        .map(|&col| match col {
                            "method" => m.name().to_string(),
                            "case" => case.to_string(),
                            "seed" => k.to_string(),
                            "status" => "ok".into(),
                            "learned_first_period_rmse" => learned.into(),
                            "converged_rmse" => "0.3".into(),
                            _ => String::new(),
                        })
                        .collect();
                    t.rows.push(row);
                }
            }
        }
        let text = md(&t);
        assert_eq!(verdict_of(&text, "### 2."), "does not hold");
        assert_eq!(verdict_of(&text, "### 2, fast."), "holds");
    }

    #[test]
    fn the_aggregate_has_one_row_per_method_and_case_with_its_interval() {
        let t = table(0.2, 0.1, "ok");
        let a = aggregate(&t);
        assert_eq!(a.rows.len(), UNKNOWN.len() * Method::ALL.len());
        let r = (0..a.rows.len())
            .find(|&r| a.get(r, "method") == Some("ccdmp_lwpr"))
            .unwrap();
        let get = |c: &str| a.get(r, c).unwrap().parse::<f64>().unwrap();
        assert_eq!(get("runs"), 6.0);
        assert!((get("learned_first_period_rmse_mean") - 0.2).abs() < 1e-12);
        assert!(get("learned_first_period_rmse_ci_lo") < 0.2);
        assert!(get("learned_first_period_rmse_ci_hi") > 0.2);
    }
}
