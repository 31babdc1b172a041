//! One tuning protocol for the hand-over's methods (`cargo xtask tune --task handover`):
//! every choice a method leaves open, tuned with the same budget on the same held-out
//! scenes (`scenarios/tuning_handover/`), by the same objective.
//!
//! - **What is tuned**: the CC-DMP's and the goal-switching DMP's smoothing time constant
//!   (`handover.smoothing_time_constant_s`: the virtual leader's τ/√K, the goal filter's τ_g),
//!   the Cartesian tracker's gain and speed limit (`handover.tracker_gain_per_s`,
//!   `handover.tracker_max_speed_m_s`). The reach's duration and the meeting's definition
//!   are the task's, not a method's.
//! - **Budget**: the defaults and [`GRID`] candidates a method on a log grid over each
//!   field's range (16 values of one field, 4 × 4 of two), then [`REFINE`] around the
//!   grid's best at a finer step ([`refinement`]): the same 25 evaluations for every method,
//!   each on every tuning scene in each of [`WORLD_SEEDS`]'s standard randomised worlds.
//! - **Objective** (mm): the mean over those runs of the position error at the meeting plus
//!   [`VELOCITY_WEIGHT_S`] times the velocity error there (where the two would be apart that
//!   long after the meeting: a gripper's closing time), among the candidates whose every run
//!   keeps its peak acceleration within [`PEAK_ACCEL_CAP_M_S2`] (a Panda's Cartesian
//!   acceleration limit: a faster command is not one the robot would execute). A run that
//!   failed or stopped makes its candidate infeasible too.
//! - **Choice**: the smoothest feasible candidate (the lowest peak acceleration over its
//!   runs) whose objective is within one standard error of the best one's (Breiman's
//!   one-standard-error rule; the differences paired by world, each world's averaged over
//!   the scenes, since a world's calibration error is the same in all of them): the
//!   meeting's error is mostly the tracker's calibration error, which no setting removes, so
//!   the objective is flat to a few hundredths of a millimetre over a wide range of
//!   settings, and its lowest point there is noise; a harsher reach is chosen only where it
//!   meets measurably better.
//!
//! The report applies a method's `scenarios/tuned/handover/METHOD.toml` (its `[handover]`
//! table) to every hand-over cell of the method.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use controllers::handover::{HandoverConfig, HandoverMethod};
use serde::{Deserialize, Serialize};

use crate::stats::significant;
use crate::sweep::{Cell, CellStatus, Plan, StudyError, Table};
use scenario::{self, Override};

/// The protocol's version, recorded in every tuned file.
pub const PROTOCOL: u32 = 1;
/// The worlds each candidate runs in (the standard `[randomize]` preset, seeded): eight,
/// not the wiping protocol's two, because the meeting's error is mostly the tracker's
/// calibration error, fixed per world, and in a few worlds a lag that happens to point
/// against it scores as a better meeting (measured: in one of two worlds the goal-switching
/// DMP's position error on the moving tuning scene fell from 5.0 to 1.9 mm as its
/// smoothing rose from 0.05 to 0.3 s); a hand-over cell costs a tenth of a wiping cell.
pub const WORLD_SEEDS: [u64; 8] = [1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008];
/// Grid candidates a method (besides its defaults), the first round.
pub const GRID: usize = 16;
/// Candidates of the second round, around the first round's best.
pub const REFINE: usize = 8;
/// The velocity error's weight in the objective (s).
pub const VELOCITY_WEIGHT_S: f64 = 0.1;
/// The peak acceleration a candidate's every run must keep within (m/s²): the Franka
/// Panda's Cartesian translational acceleration limit, 13 m/s².
pub const PEAK_ACCEL_CAP_M_S2: f64 = 13.0;

/// One tuned field and the range its grid spans (log-spaced; within its `[handover]`
/// bound, `scenario::task::handover::BOUNDS`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// The `[handover]` field.
    pub field: &'static str,
    /// Its grid's ends.
    pub range: (f64, f64),
}

/// The fields `method` leaves open, with their grids' ranges.
pub fn axes(method: HandoverMethod) -> Vec<Axis> {
    match method {
        HandoverMethod::Ccdmp | HandoverMethod::DmpGoalSwitching => vec![Axis {
            field: "smoothing_time_constant_s",
            range: (0.01, 1.0),
        }],
        HandoverMethod::CartesianTracker => vec![
            Axis {
                field: "tracker_gain_per_s",
                range: (0.5, 50.0),
            },
            // Up to a Panda's Cartesian speed limit, 1.7 m/s.
            Axis {
                field: "tracker_max_speed_m_s",
                range: (0.05, 1.7),
            },
        ],
    }
}

/// `field`'s default (`HandoverConfig::default`).
fn default_of(field: &str) -> f64 {
    let d = HandoverConfig::default();
    match field {
        "smoothing_time_constant_s" => d.smoothing_time_constant_s,
        "tracker_gain_per_s" => d.tracker_gain_per_s,
        "tracker_max_speed_m_s" => d.tracker_max_speed_m_s,
        _ => unreachable!("not a tuned hand-over field: {field}"),
    }
}

/// `n` log-spaced values over `range`, to three significant digits.
fn log_grid((lo, hi): (f64, f64), n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let u = k as f64 / (n - 1) as f64;
            significant((lo.ln() + u * (hi.ln() - lo.ln())).exp(), 3).clamp(lo, hi)
        })
        .collect()
}

/// The grid's points along each of `fields` axes: [`GRID`] for one field, its square root
/// for two.
fn grid_side(fields: usize) -> usize {
    if fields == 1 {
        GRID
    } else {
        (GRID as f64).sqrt() as usize
    }
}

/// The candidates: the defaults first, then the grid ([`GRID`] points: 16 values of one
/// field, 4 × 4 of two).
pub fn candidates(axes: &[Axis]) -> Vec<Vec<f64>> {
    let mut v = vec![axes.iter().map(|a| default_of(a.field)).collect::<Vec<_>>()];
    match axes {
        [a] => v.extend(log_grid(a.range, GRID).into_iter().map(|x| vec![x])),
        [a, b] => {
            let side = grid_side(2);
            for x in log_grid(a.range, side) {
                for y in log_grid(b.range, side) {
                    v.push(vec![x, y]);
                }
            }
        }
        _ => unreachable!("a hand-over method tunes one or two fields"),
    }
    v
}

/// The hand-over's tuning set (`scenarios/tuning_handover/*.toml`), sorted.
pub fn tuning_scenarios() -> Result<Vec<(String, PathBuf)>, StudyError> {
    crate::study::scenarios_in(&scenario::project_root().join("scenarios/tuning_handover"))
}

/// Where `method`'s tuned settings are kept, relative to the project's root.
pub fn tuned_path(method: HandoverMethod) -> PathBuf {
    PathBuf::from(format!("scenarios/tuned/handover/{}.toml", method.name()))
}

/// A method's tuned hand-over settings, as `scenarios/tuned/handover/METHOD.toml` holds them.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TunedHandover {
    /// The method.
    pub method: String,
    /// The protocol's version ([`PROTOCOL`]).
    pub protocol: u32,
    /// The tuned settings' objective (mm).
    pub objective_mm: f64,
    /// The defaults' objective (mm; NaN: the defaults broke the acceleration cap).
    pub default_objective_mm: f64,
    /// Evaluations (candidates).
    pub evaluations: usize,
    /// The tuning scenes.
    pub tuning_set: Vec<String>,
    /// Their worlds' seeds.
    pub world_seeds: Vec<u64>,
    /// Fields whose tuned value is an end of its grid (the range may be too narrow).
    pub at_edge: Vec<String>,
    /// The tuned `[handover]` fields.
    pub handover: toml::Table,
}

/// `method`'s tuned settings, as its file holds them; `None` without a file. A file that
/// does not parse, or is another method's or of another protocol, is an error naming it.
pub fn load_tuned(method: HandoverMethod) -> Result<Option<TunedHandover>, StudyError> {
    let file = scenario::project_root().join(tuned_path(method));
    if !file.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&file).map_err(|e| StudyError::io(&file, e))?;
    let t: TunedHandover = toml::from_str(&text).map_err(|e| StudyError::io(&file, e))?;
    if t.method != method.name() {
        return Err(StudyError::io(
            &file,
            format!("`method = \"{}\"` in {}'s file", t.method, method.name()),
        ));
    }
    if t.protocol != PROTOCOL {
        return Err(StudyError::io(
            &file,
            format!(
                "the tuning of `{}` is of protocol {}, not the present {PROTOCOL}; run `cargo xtask tune --task handover {}`",
                method.name(),
                t.protocol,
                method.name()
            ),
        ));
    }
    Ok(Some(t))
}

/// `method`'s tuned settings as `[handover]` overrides; none when it has no tuned file.
pub fn tuned_overrides(method: HandoverMethod) -> Result<Vec<Override>, StudyError> {
    Ok(load_tuned(method)?.map_or_else(Vec::new, |t| {
        t.handover
            .into_iter()
            .map(|(k, v)| (format!("handover.{k}"), v))
            .collect()
    }))
}

/// One candidate's evaluation (a row of `evaluations.csv`).
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// `c00` (the defaults), `c01`, ...
    pub candidate: String,
    /// `field=value;...`
    pub values: String,
    /// The objective (mm; NaN where infeasible).
    pub objective_mm: f64,
    /// The largest peak acceleration of its runs (m/s²).
    pub peak_accel_max_m_s2: f64,
    /// Runs that failed, stopped or broke the acceleration cap.
    pub infeasible_runs: usize,
    /// Whether its objective is within one standard error of the best's (paired by world).
    pub tied_with_best: bool,
    /// Each feasible run's objective term, by (scene, world seed).
    #[serde(skip)]
    pub terms: BTreeMap<(String, String), f64>,
}

/// What a tuning run gives back.
#[derive(Debug)]
pub struct TuningRun {
    /// The tuned file's content.
    pub tuned: TunedHandover,
    /// Its Markdown table.
    pub markdown: String,
    /// The files it wrote.
    pub files: Vec<PathBuf>,
}

/// The cells: every candidate on every tuning scene in every world.
fn plan(
    method: HandoverMethod,
    (first, candidates): (usize, &[Vec<f64>]),
    axes: &[Axis],
    scenes: &[(String, PathBuf)],
) -> Plan {
    let mut cells = Vec::new();
    for (k, values) in candidates.iter().enumerate() {
        let candidate = format!("c{:02}", first + k);
        for ((name, file), seed) in scenes
            .iter()
            .flat_map(|s| WORLD_SEEDS.iter().map(move |&w| (s, w)))
        {
            let mut overrides: Vec<Override> = vec![
                (
                    "handover.method".into(),
                    toml::Value::String(method.name().into()),
                ),
                ("sensing.seed".into(), toml::Value::Integer(seed as i64)),
            ];
            let mut params = vec![
                ("candidate".to_string(), candidate.clone()),
                ("case".to_string(), name.clone()),
                ("seed".to_string(), seed.to_string()),
            ];
            for (a, &v) in axes.iter().zip(values) {
                overrides.push((format!("handover.{}", a.field), toml::Value::Float(v)));
                params.push((a.field.to_string(), format!("{v}")));
            }
            cells.push(Cell {
                index: cells.len(),
                id: format!("{candidate}__{name}__s{seed}"),
                scenario: name.clone(),
                file: file.clone(),
                params,
                overrides,
            });
        }
    }
    let mut param_columns = vec!["candidate".into(), "case".into(), "seed".into()];
    param_columns.extend(axes.iter().map(|a| a.field.to_string()));
    Plan {
        name: format!("tune-handover-{}", method.name()),
        description: format!("hand-over tuning of {}", method.name()),
        param_columns,
        cells,
        shard_by: None,
    }
}

/// A run's score: the objective's term (mm) and its peak acceleration, or `None` where it
/// failed, stopped, has no figure or broke the cap.
fn run_score(t: &Table, r: usize) -> (Option<f64>, f64) {
    let number = |c: &str| {
        t.get(r, c)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite())
    };
    let peak = number("handover_peak_accel_m_s2").unwrap_or(f64::NAN);
    let ok = t.status(r) == CellStatus::Ok && peak <= PEAK_ACCEL_CAP_M_S2;
    let term = match (
        number("handover_position_error_mm"),
        number("handover_velocity_error_mm_s"),
    ) {
        (Some(p), Some(v)) if ok => Some(p + VELOCITY_WEIGHT_S * v),
        _ => None,
    };
    (term, peak)
}

/// Each candidate's evaluation from the sweep's table (`runs`: cells a candidate).
fn evaluate(
    t: &Table,
    (first, candidates): (usize, &[Vec<f64>]),
    axes: &[Axis],
    runs: usize,
) -> Vec<Evaluation> {
    candidates
        .iter()
        .enumerate()
        .map(|(k, values)| {
            let id = format!("c{:02}", first + k);
            let rows: Vec<usize> = (0..t.rows.len())
                .filter(|&r| t.get(r, "candidate") == Some(id.as_str()))
                .collect();
            assert!(
                rows.len() <= runs,
                "{id}: {} rows for {runs} runs",
                rows.len()
            );
            let scores: Vec<(Option<f64>, f64)> = rows.iter().map(|&r| run_score(t, r)).collect();
            let feasible: Vec<f64> = scores.iter().filter_map(|s| s.0).collect();
            let terms = rows
                .iter()
                .zip(&scores)
                .filter_map(|(&r, s)| {
                    let key = (t.get(r, "case")?.to_string(), t.get(r, "seed")?.to_string());
                    Some((key, s.0?))
                })
                .collect();
            let infeasible = runs - feasible.len().min(runs);
            Evaluation {
                candidate: id,
                values: axes
                    .iter()
                    .zip(values)
                    .map(|(a, v)| format!("{}={v}", a.field))
                    .collect::<Vec<_>>()
                    .join(";"),
                objective_mm: if infeasible == 0 {
                    feasible.iter().sum::<f64>() / runs as f64
                } else {
                    f64::NAN
                },
                peak_accel_max_m_s2: scores.iter().map(|s| s.1).fold(f64::NAN, f64::max),
                infeasible_runs: infeasible,
                tied_with_best: false,
                terms,
            }
        })
        .collect()
}

/// The feasible candidate with the lowest objective.
fn lowest(evaluations: &[Evaluation]) -> Option<usize> {
    (0..evaluations.len())
        .filter(|&k| evaluations[k].objective_mm.is_finite())
        .min_by(|&a, &b| {
            evaluations[a]
                .objective_mm
                .total_cmp(&evaluations[b].objective_mm)
        })
}

/// The second round's [`REFINE`] candidates around `centre`, within each axis's range at a
/// finer step than the grid's (its ratio `r` between neighbours), none the centre: of one
/// field, the 8 values `centre · r^{±k/5}` nearest it (one-sided at a range's end); of two,
/// the 3 × 3 values `centre · r^{-1/2, 0, 1/2}` per axis (`r^{0, 1/2, 1}` inward at an end)
/// but the centre.
pub fn refinement(axes: &[Axis], centre: &[f64]) -> Vec<Vec<f64>> {
    let side = grid_side(axes.len());
    let ratio = |a: &Axis| (a.range.1 / a.range.0).powf(1.0 / (side - 1) as f64);
    let at = |a: &Axis, c: f64, e: f64| significant(c * ratio(a).powf(e), 3);
    let inside = |a: &Axis, v: f64| (a.range.0..=a.range.1).contains(&v);
    match (axes, centre) {
        ([a], [c]) => {
            let mut v: Vec<Vec<f64>> = Vec::new();
            for k in 1..=2 * REFINE {
                for e in [-(k as f64), k as f64] {
                    let x = at(a, *c, e / 5.0);
                    if v.len() < REFINE && inside(a, x) && x != *c && !v.contains(&vec![x]) {
                        v.push(vec![x]);
                    }
                }
            }
            v
        }
        ([a, b], [c, d]) => {
            let offsets = |a: &Axis, c: f64| {
                if !inside(a, at(a, c, -0.5)) {
                    [0.0, 0.5, 1.0]
                } else if !inside(a, at(a, c, 0.5)) {
                    [-1.0, -0.5, 0.0]
                } else {
                    [-0.5, 0.0, 0.5]
                }
            };
            let mut v = Vec::new();
            for i in offsets(a, *c) {
                for j in offsets(b, *d) {
                    if i != 0.0 || j != 0.0 {
                        v.push(vec![at(a, *c, i), at(b, *d, j)]);
                    }
                }
            }
            v
        }
        _ => unreachable!("a hand-over method tunes one or two fields"),
    }
}

/// The mean of `d` (differences by (scene, world)) and its standard error with the world
/// as the unit: each world's differences averaged over the scenes first (a world's
/// calibration error is the same in every scene, so its scenes' differences are not
/// independent; a difference that is systematic but differs between scenes averages out of
/// the error instead of counting as noise). NaN with fewer than two worlds, and then no
/// candidate but the best is tied (a comparison with NaN is false).
fn mean_and_standard_error(d: &BTreeMap<(String, String), f64>) -> (f64, f64) {
    let mut by_world: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for ((_, world), &v) in d {
        by_world.entry(world).or_default().push(v);
    }
    let w: Vec<f64> = by_world
        .values()
        .map(|v| v.iter().sum::<f64>() / v.len() as f64)
        .collect();
    let n = w.len() as f64;
    let mean = w.iter().sum::<f64>() / n;
    let var = w.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Marks the feasible candidates whose objective is within one standard error of the best's
/// (the differences paired by world, the world the unit) and returns the smoothest of them
/// (the lowest peak acceleration): Breiman's one-standard-error rule. `None` when no
/// candidate is feasible.
fn choose(evaluations: &mut [Evaluation]) -> Option<usize> {
    let best = lowest(evaluations)?;
    let reference = evaluations[best].terms.clone();
    for e in evaluations.iter_mut() {
        if !e.objective_mm.is_finite() {
            continue;
        }
        let d: BTreeMap<(String, String), f64> = reference
            .iter()
            .filter_map(|(key, r)| Some((key.clone(), e.terms.get(key)? - r)))
            .collect();
        let (mean, se) = mean_and_standard_error(&d);
        e.tied_with_best = d.len() == reference.len() && mean <= se;
    }
    evaluations[best].tied_with_best = true;
    (0..evaluations.len())
        .filter(|&k| evaluations[k].tied_with_best)
        .min_by(|&a, &b| {
            evaluations[a]
                .peak_accel_max_m_s2
                .total_cmp(&evaluations[b].peak_accel_max_m_s2)
        })
}

/// Tunes `method` into `out` (`force`: redo finished cells) and writes
/// `scenarios/tuned/handover/METHOD.toml`.
pub fn run(
    method: HandoverMethod,
    out: &Path,
    force: bool,
    jobs: Option<usize>,
) -> Result<TuningRun, StudyError> {
    let tuner = Tuner {
        method,
        scenes: tuning_scenarios()?,
    };
    let how = crate::study::How {
        timeseries: false,
        ..crate::study::How::forced(force, jobs)
    };
    crate::study::conduct(&tuner, out, &how)
}

struct Tuner {
    method: HandoverMethod,
    scenes: Vec<(String, PathBuf)>,
}

impl crate::study::Study for Tuner {
    type Outcome = TuningRun;
    const KIND: &'static str = "tune-handover";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<TuningRun, StudyError> {
        let (method, scenes) = (self.method, &self.scenes);
        if scenes.is_empty() {
            let dir = scenario::project_root().join("scenarios/tuning_handover");
            return Err(StudyError::io(&dir, "no hand-over tuning scenarios"));
        }
        let axes = axes(method);
        let runs = scenes.len() * WORLD_SEEDS.len();
        let none = || {
            StudyError::io(
                out,
                format!(
                    "{}: no candidate kept every run within {PEAK_ACCEL_CAP_M_S2} m/s²",
                    method.name()
                ),
            )
        };
        let mut candidates = candidates(&axes);
        let report = sweeps.run("grid", &plan(method, (0, &candidates), &axes, scenes))?;
        let mut evaluations = evaluate(&report.table, (0, &candidates), &axes, runs);
        let grid_best = lowest(&evaluations).ok_or_else(none)?;
        let refined = refinement(&axes, &candidates[grid_best]);
        let first = candidates.len();
        let report = sweeps.run("refine", &plan(method, (first, &refined), &axes, scenes))?;
        evaluations.extend(evaluate(&report.table, (first, &refined), &axes, runs));
        candidates.extend(refined);
        let best = choose(&mut evaluations).ok_or_else(none)?;
        let values = &candidates[best];
        let tuned = TunedHandover {
            method: method.name().into(),
            protocol: PROTOCOL,
            objective_mm: evaluations[best].objective_mm,
            default_objective_mm: evaluations[0].objective_mm,
            evaluations: evaluations.len(),
            tuning_set: scenes.iter().map(|(n, _)| n.clone()).collect(),
            world_seeds: WORLD_SEEDS.to_vec(),
            at_edge: axes
                .iter()
                .zip(values)
                .filter(|(a, &v)| v <= a.range.0 || v >= a.range.1)
                .map(|(a, _)| a.field.to_string())
                .collect(),
            handover: axes
                .iter()
                .zip(values)
                .map(|(a, &v)| (a.field.to_string(), toml::Value::Float(v)))
                .collect(),
        };
        write(out, method, tuned, &evaluations)
    }
}

/// Writes `OUT/evaluations.csv`, `OUT/tuning.md` and the tuned file.
fn write(
    out: &Path,
    method: HandoverMethod,
    tuned: TunedHandover,
    evaluations: &[Evaluation],
) -> Result<TuningRun, StudyError> {
    let mut md = format!(
        "## Hand-over tuning: {}\n\n{} candidates on {} ({} worlds each); objective: position \
         error at the meeting + {VELOCITY_WEIGHT_S} s × velocity error (mm), every run's peak \
         acceleration within {PEAK_ACCEL_CAP_M_S2} m/s².\n\n\
         | candidate | values | objective (mm) | peak acceleration, largest (m/s²) | infeasible runs | within one SE of the best |\n\
         |---|---|---|---|---|---|\n",
        tuned.method,
        tuned.evaluations,
        tuned.tuning_set.join(", "),
        tuned.world_seeds.len(),
    );
    for e in evaluations {
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.2} | {} | {} |",
            e.candidate,
            e.values,
            e.objective_mm,
            e.peak_accel_max_m_s2,
            e.infeasible_runs,
            if e.tied_with_best { "yes" } else { "" }
        );
    }
    let _ = writeln!(
        md,
        "\nTuned (the smoothest candidate within one standard error of the best): {} \
         (objective {:.2} mm; the defaults {:.2}).",
        tuned
            .handover
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        tuned.objective_mm,
        tuned.default_objective_mm
    );
    let file = scenario::project_root().join(tuned_path(method));
    let header = format!(
        "# Written by `cargo xtask tune --task handover {}` (studies::tune_handover): a grid\n\
         # over the tuning set (scenarios/tuning_handover/), objective the position error at the\n\
         # meeting + {VELOCITY_WEIGHT_S} s x the velocity error, every run within {PEAK_ACCEL_CAP_M_S2} m/s^2; the\n\
         # smoothest candidate within one standard error of the best.\n\
         # The report applies `[handover]` to every hand-over cell of the method.\n",
        tuned.method,
    );
    let files = crate::tuning_files::write(out, evaluations, &md, (&file, &header, &tuned))?;
    Ok(TuningRun {
        tuned,
        markdown: md,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every method gets the same number of evaluations, its defaults first, and every
    /// grid value lies within its field's `[handover]` bound.
    #[test]
    fn every_method_gets_the_same_budget_within_its_fields_bounds() {
        for m in HandoverMethod::ALL {
            let axes = axes(m);
            let c = candidates(&axes);
            assert_eq!(c.len(), GRID + 1, "{}", m.name());
            let r = refinement(&axes, &c[0]);
            assert_eq!(r.len(), REFINE, "{}", m.name());
            assert!(
                !r.contains(&c[0]),
                "{}: the centre is not evaluated again",
                m.name()
            );
            assert_eq!(
                c[0],
                axes.iter().map(|a| default_of(a.field)).collect::<Vec<_>>()
            );
            for a in &axes {
                let bound = scenario::task::handover::BOUNDS
                    .iter()
                    .find(|b| b.field == format!("handover.{}", a.field))
                    .expect("a bounded field");
                for v in log_grid(a.range, GRID) {
                    assert!(bound.range.contains(v), "{} = {v}", a.field);
                }
                for edge in [a.range.0, a.range.1] {
                    let at_edge: Vec<f64> = axes
                        .iter()
                        .map(|b| if b == a { edge } else { default_of(b.field) })
                        .collect();
                    let k = axes.iter().position(|b| b == a).expect("its own axis");
                    let r = refinement(&axes, &at_edge);
                    assert_eq!(r.len(), REFINE, "{}: at {edge}", a.field);
                    for (i, x) in r.iter().enumerate() {
                        assert!(
                            *x != at_edge && !r[..i].contains(x),
                            "{}: {x:?} twice",
                            a.field
                        );
                    }
                    for v in r.iter().map(|c| c[k]) {
                        assert!(bound.range.contains(v), "{} = {v}", a.field);
                    }
                }
            }
        }
        assert_eq!(log_grid((0.01, 1.0), 3), vec![0.01, 0.1, 1.0]);
    }

    fn evaluation(terms: &[f64], peak: f64) -> Evaluation {
        Evaluation {
            candidate: String::new(),
            values: String::new(),
            objective_mm: terms.iter().sum::<f64>() / terms.len() as f64,
            peak_accel_max_m_s2: peak,
            infeasible_runs: 0,
            tied_with_best: false,
            terms: terms
                .iter()
                .enumerate()
                .map(|(k, &v)| ((format!("scene{}", k / 3), format!("{}", k % 3)), v))
                .collect(),
        }
    }

    /// The one-standard-error rule, paired by world (two scenes of three worlds, a world's
    /// differences averaged over its scenes): a candidate worse than the best by less than
    /// the worlds' noise is tied and chosen when smoother; one whose difference repeats by
    /// world in both scenes is tied by its worlds' spread (counting the scenes as
    /// independent strata would halve its variance and not tie it); one worse by a margin
    /// that differs between the scenes but hardly between worlds is not tied (pooled over
    /// the six runs, the scenes' difference would count as noise and tie it); an infeasible
    /// candidate never.
    #[test]
    fn the_smoothest_candidate_within_one_standard_error_is_chosen() {
        let best = [5.0, 9.0, 7.0, 6.0, 4.0, 8.0];
        let plus = |d: [f64; 6]| -> Vec<f64> { best.iter().zip(d).map(|(b, d)| b + d).collect() };
        // World means 0.3, -0.2, 0.05: mean 0.05, standard error 0.14.
        let tied = plus([0.3, -0.2, 0.1, 0.3, -0.2, 0.0]);
        // World means 0.6, -0.25, 0.25: mean 0.2, standard error 0.25 (0.17 with the scenes as
        // independent strata).
        let correlated = plus([0.6, -0.25, 0.25, 0.6, -0.25, 0.25]);
        // -0.5 in the first scene's worlds, +0.7 in the second's (+- 0.01): world means 0.1,
        // 0.11, 0.09, standard error 0.006 (pooled over the six runs 0.27).
        let worse = plus([-0.5, -0.49, -0.51, 0.7, 0.71, 0.69]);
        let mut e = vec![
            evaluation(&best, 9.0),
            evaluation(&tied, 4.0),
            evaluation(&worse, 1.0),
            Evaluation {
                objective_mm: f64::NAN,
                ..evaluation(&best, 0.5)
            },
            evaluation(&correlated, 3.0),
        ];
        assert_eq!(choose(&mut e), Some(4));
        let tied: Vec<bool> = e.iter().map(|e| e.tied_with_best).collect();
        assert_eq!(tied, vec![true, true, false, false, true]);
        let mut none = vec![Evaluation {
            objective_mm: f64::NAN,
            ..evaluation(&best, 0.5)
        }];
        assert_eq!(choose(&mut none), None);
    }
}
