//! `bench crossover`: where the learned coupling starts to win, across the frequency at which
//! an unknown relief passes under the pad.
//!
//! The ribs of `wipe_ribs_unknown` (crests 4 mm high, realised by the rig under the pad's
//! centre, unknown to the controller) at wavelengths [`WAVELENGTHS_M`], wiped at a 1 s
//! period (the pad at 2π · 2.5 cm / 1 s = 0.157 m/s, 1 cm above the plate at the start so
//! that the touch-down stays in its period), so the relief's frequency under the pad,
//! v / λ, runs from 0.8 Hz (the slow regime) to 8.7 Hz (beyond every feedback loop's
//! −3 dB frequency, 4.8-6.2 Hz, and into the band where the loops amplify relief:
//! `docs/bandwidth.md`). Every method at its tuned configuration, seeds 1-[`SEEDS`] (the
//! sensing seed and the standard randomised world, as the report draws them), 4 executions.
//!
//! Per point and learning method: its learned first period (the first counted period of
//! executions 2-4, MuJoCo's force) and its learned / cold ratio; the best method that does
//! not learn across executions (lowest mean learned first period at that point); and two
//! verdicts paired by seed: *better* (the best non-learner's learned first period minus
//! the learner's) and *claim 2* (half the best non-learner's minus the learner's, the
//! report's margin for "the right force from the first period"). A stopped run scores
//! [`crate::tune::PENALTY_N`]. The crossover is the lowest frequency from which a learner
//! is better at every faster point, or none.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use controllers::wiping::Method;
use scenario::Override;

use crate::stats::{self, Paired, Verdict};
use crate::sweep::{self, Cell, CellStatus, Plan, StudyError, Table};

/// The ribs' wavelengths (m), longest first.
pub const WAVELENGTHS_M: [f64; 6] = [0.2, 0.1, 0.05, 0.035, 0.025, 0.018];
/// The pattern's period (s).
pub const PERIOD_S: f64 = 1.0;
/// The pattern's RMS radius (m), the shipped one.
pub const AMPLITUDE_M: f64 = 0.025;
/// Seeds per point.
pub const SEEDS: usize = 10;
/// The scenario every cell runs.
pub const SCENARIO: &str = "wipe_ribs_unknown";
/// The methods that do not learn across executions: the comparators.
pub const NOT_LEARNING: [Method; 3] = [Method::Ccdmp, Method::ImpedancePi, Method::WorldDmpForce];

/// The pad's speed (m/s) of the circle pattern.
pub fn pad_speed() -> f64 {
    crate::bandwidth::pattern_speed(AMPLITUDE_M, PERIOD_S)
}

/// The relief's frequency under the pad (Hz) at wavelength `lambda` (m).
pub fn relief_hz(lambda: f64) -> f64 {
    pad_speed() / lambda
}

fn case(lambda: f64) -> String {
    format!("ribs_{:.1}cm", lambda * 100.0)
}

/// The plan: every method (its tuned configuration) x wavelength x seeds 1-[`SEEDS`].
pub fn plan() -> Result<Plan, StudyError> {
    plan_with(&crate::tune::every_tuned_overrides()?, &[], SEEDS)
}

/// The plan of `methods` (each with its tuned overrides, the fields the scenario file
/// sets left to it), then `base` (the command line's), over seeds 1-`seeds`: the report's
/// crossover stage and `bench crossover`.
pub fn plan_with(
    methods: &[(Method, Vec<Override>)],
    base: &[Override],
    seeds: usize,
) -> Result<Plan, StudyError> {
    let file = scenario::resolve(SCENARIO);
    let float = |k: &str, v: f64| (k.to_string(), toml::Value::Float(v));
    let mut cells = Vec::new();
    for (method, tuned) in methods {
        let method = *method;
        let tuned = crate::tune::under_file(tuned, &file)?;
        for &lambda in &WAVELENGTHS_M {
            for seed in 1..=seeds {
                let mut overrides: Vec<Override> = tuned.clone();
                overrides.extend(base.iter().cloned());
                overrides.extend([
                    float("wiping.period_s", PERIOD_S),
                    float("wiping.hover_m", 0.01),
                    float("surface.relief_length_m", lambda),
                    (
                        "wiping.method".into(),
                        toml::Value::String(method.to_string()),
                    ),
                    ("sensing.seed".into(), toml::Value::Integer(seed as i64)),
                    (
                        "randomize.preset".into(),
                        toml::Value::String("standard".into()),
                    ),
                ]);
                cells.push(Cell {
                    index: cells.len(),
                    id: format!("{method}__{}__s{seed}", case(lambda)),
                    scenario: SCENARIO.into(),
                    file: file.clone(),
                    params: vec![
                        ("method".into(), method.to_string()),
                        ("case".into(), case(lambda)),
                        ("seed".into(), seed.to_string()),
                    ],
                    overrides,
                });
            }
        }
    }
    Ok(Plan {
        name: "crossover".into(),
        description: "every method on unknown ribs of six wavelengths, over seeds".into(),
        param_columns: vec!["method".into(), "case".into(), "seed".into()],
        cells,
        shard_by: Some("seed".into()),
    })
}

/// Per (method, case): seed -> value of `column`. A run its method stopped scores
/// [`crate::tune::PENALTY_N`]; a cell that could not run at all (status `error`, no
/// result of its method) is left out, as the report leaves it out.
fn by_seed(t: &Table, column: &str) -> BTreeMap<(String, String), BTreeMap<usize, f64>> {
    let mut out: BTreeMap<(String, String), BTreeMap<usize, f64>> = BTreeMap::new();
    for r in 0..t.rows.len() {
        let (Some(m), Some(c), Some(k)) = (
            t.get(r, "method"),
            t.get(r, "case"),
            t.get(r, "seed").and_then(|k| k.parse().ok()),
        ) else {
            continue;
        };
        if t.status(r) == CellStatus::Error {
            continue;
        }
        let stopped = t.get(r, "stopped_reason").is_some_and(|s| !s.is_empty());
        let v = t
            .get(r, column)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && t.status(r) == CellStatus::Ok && !stopped)
            .unwrap_or(crate::tune::PENALTY_N);
        out.entry((m.to_string(), c.to_string()))
            .or_default()
            .insert(k, v);
    }
    out
}

/// One learner at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Cmp {
    /// The learning method.
    pub method: Method,
    /// Its learned first period (N).
    pub learned: stats::Estimate,
    /// Its learned / cold ratio.
    pub ratio: stats::Estimate,
    /// The best non-learner's learned first period minus its own, per seed.
    pub better: Paired,
    /// Half the best non-learner's minus its own (claim 2's margin).
    pub claim: Paired,
}

/// One wavelength.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// λ (m).
    pub wavelength_m: f64,
    /// v / λ (Hz).
    pub relief_hz: f64,
    /// The best non-learner and its learned first period.
    pub best: (Method, stats::Estimate),
    /// Every non-learner's learned first period.
    pub not_learning: Vec<(Method, stats::Estimate)>,
    /// Every learner against it.
    pub learners: Vec<Cmp>,
}

fn paired_margin(
    a: &BTreeMap<usize, f64>,
    b: &BTreeMap<usize, f64>,
    f: impl Fn(f64, f64) -> f64,
) -> Option<Paired> {
    let m: Vec<f64> = a
        .iter()
        .filter_map(|(k, &x)| b.get(k).map(|&y| f(x, y)))
        .collect();
    stats::paired(&m)
}

/// The points, from a crossover sweep's summary.
pub fn points(t: &Table) -> Vec<Point> {
    let learned = by_seed(t, "learned_first_period_rmse");
    let cold = by_seed(t, "first_period_rmse");
    let empty = BTreeMap::new();
    let get = |map: &BTreeMap<(String, String), BTreeMap<usize, f64>>, m: Method, c: &str| {
        map.get(&(m.to_string(), c.to_string()))
            .unwrap_or(&empty)
            .clone()
    };
    let values = |s: &BTreeMap<usize, f64>| s.values().copied().collect::<Vec<f64>>();
    let mut out = Vec::new();
    for &lambda in &WAVELENGTHS_M {
        let c = case(lambda);
        let not_learning: Vec<(Method, stats::Estimate)> = NOT_LEARNING
            .iter()
            .filter_map(|&m| Some((m, stats::mean_ci(&values(&get(&learned, m, &c)))?)))
            .collect();
        let Some(&best) = not_learning
            .iter()
            .min_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        else {
            continue;
        };
        let best_seeds = get(&learned, best.0, &c);
        let learners = Method::ALL
            .iter()
            .filter(|m| m.learns())
            .filter_map(|&m| {
                let mine = get(&learned, m, &c);
                let cold = get(&cold, m, &c);
                let ratio: Vec<f64> = mine
                    .iter()
                    .filter_map(|(k, &x)| cold.get(k).map(|&y| x / y))
                    .collect();
                Some(Cmp {
                    method: m,
                    learned: stats::mean_ci(&values(&mine))?,
                    ratio: stats::mean_ci(&ratio)?,
                    better: paired_margin(&mine, &best_seeds, |x, y| y - x)?,
                    claim: paired_margin(&mine, &best_seeds, |x, y| 0.5 * y - x)?,
                })
            })
            .collect();
        out.push(Point {
            wavelength_m: lambda,
            relief_hz: relief_hz(lambda),
            best,
            not_learning,
            learners,
        });
    }
    out
}

/// The lowest relief frequency (Hz) from which `method` is better than the best
/// non-learner at that point and every faster one; `None` when there is none.
pub fn crossover(points: &[Point], method: Method) -> Option<f64> {
    let mut sorted: Vec<&Point> = points.iter().collect();
    sorted.sort_by(|a, b| a.relief_hz.total_cmp(&b.relief_hz));
    let wins = |p: &Point| {
        p.learners
            .iter()
            .any(|c| c.method == method && c.better.verdict == Verdict::Holds)
    };
    let mut from = None;
    for p in sorted.iter().rev() {
        if wins(p) {
            from = Some(p.relief_hz);
        } else {
            break;
        }
    }
    from
}

fn ci(e: &stats::Estimate) -> String {
    format!("{:.3} [{:.3}, {:.3}]", e.mean, e.lo, e.hi)
}

fn verdict(p: &Paired) -> String {
    format!(
        "{} ({:+.3} [{:+.3}, {:+.3}] N)",
        p.verdict, p.margin.mean, p.margin.lo, p.margin.hi
    )
}

/// The crossover table in Markdown; `seeds` per point.
pub fn markdown(points: &[Point], seeds: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "`{SCENARIO}`'s unknown ribs (crests 4 mm high, realised by the rig under the pad's centre) at six wavelengths, wiped at a {PERIOD_S} s period (the pad at {:.3} m/s), so the relief passes under the pad at v / λ from {:.1} to {:.1} Hz; every method at its tuned configuration, seeds 1-{seeds} with the standard randomised world, 4 executions. Learned first period: MuJoCo's force, the first counted period of executions 2-4, mean [95 % interval] over seeds (a stopped run scores {} N). The feedback loops' −3 dB frequencies are 4.8-6.2 Hz and they amplify relief at 8-10 Hz (`docs/bandwidth.md`).\n",
        pad_speed(),
        relief_hz(WAVELENGTHS_M[0]),
        relief_hz(WAVELENGTHS_M[WAVELENGTHS_M.len() - 1]),
        crate::tune::PENALTY_N
    );
    s.push_str("## Methods that do not learn across executions\n\n| λ (cm) | v / λ (Hz) |");
    for m in NOT_LEARNING {
        let _ = write!(s, " `{m}` |");
    }
    s.push_str(" best |\n|---|---|");
    for _ in NOT_LEARNING {
        s.push_str("---|");
    }
    s.push_str("---|\n");
    for p in points {
        let _ = write!(s, "| {:.1} | {:.2} |", p.wavelength_m * 100.0, p.relief_hz);
        for m in NOT_LEARNING {
            match p.not_learning.iter().find(|(n, _)| *n == m) {
                Some((_, e)) => {
                    let _ = write!(s, " {} |", ci(e));
                }
                None => s.push_str(" - |"),
            }
        }
        let _ = writeln!(s, " `{}` |", p.best.0);
    }
    s.push_str("\n## Each learning method against the best that does not learn\n\nBetter: the best non-learner's learned first period minus the learner's, paired by seed (holds: the learner is lower). Claim 2: half the best non-learner's minus the learner's (the report's margin).\n\n| method | λ (cm) | v / λ (Hz) | learned first period (N) | learned / cold | better | claim 2 |\n|---|---|---|---|---|---|---|\n");
    let learners: Vec<Method> = Method::ALL.iter().copied().filter(|m| m.learns()).collect();
    for &m in &learners {
        for p in points {
            if let Some(c) = p.learners.iter().find(|c| c.method == m) {
                let _ = writeln!(
                    s,
                    "| `{m}` | {:.1} | {:.2} | {} | {} | {} | {} |",
                    p.wavelength_m * 100.0,
                    p.relief_hz,
                    ci(&c.learned),
                    ci(&c.ratio),
                    verdict(&c.better),
                    verdict(&c.claim)
                );
            }
        }
    }
    s.push_str(&summary(points, &learners));
    s
}

/// The crossover's summary: the crossing, or that there is none, then where each learner
/// is better and where claim 2's margin holds.
fn summary(points: &[Point], learners: &[Method]) -> String {
    let mut s = String::new();
    s.push_str("\n## The crossover\n\n");
    let from: Vec<(Method, f64)> = learners
        .iter()
        .filter_map(|&m| crossover(points, m).map(|f| (m, f)))
        .collect();
    if from.is_empty() {
        let _ = writeln!(
            s,
            "**No crossover speed in this range**: no learning method is better than the best non-learner at every point from some frequency on, up to {:.1} Hz.\n",
            points.iter().map(|p| p.relief_hz).fold(0.0, f64::max)
        );
    } else {
        for (m, f) in &from {
            let _ = writeln!(s, "**`{m}` crosses over at {f:.2} Hz**: better than the best non-learner from there on.");
        }
        s.push('\n');
    }
    for &m in learners {
        let at = |claim: bool| -> Vec<String> {
            points
                .iter()
                .filter(|p| {
                    p.learners.iter().any(|c| {
                        c.method == m
                            && if claim { &c.claim } else { &c.better }.verdict == Verdict::Holds
                    })
                })
                .map(|p| format!("{:.2}", p.relief_hz))
                .collect()
        };
        let list = |v: Vec<String>| {
            if v.is_empty() {
                "nowhere".to_string()
            } else {
                format!("at {} Hz", v.join(", "))
            }
        };
        let tail = match crossover(points, m) {
            Some(f) => format!("from {f:.2} Hz on at every faster point"),
            None => "not at the fastest point".into(),
        };
        let _ = writeln!(
            s,
            "- `{m}`: better than the best non-learner {} ({tail}); claim 2's margin holds {}.",
            list(at(false)),
            list(at(true))
        );
    }
    s
}

/// The figure: learned first period against the relief's frequency, a line per method
/// (learners thick, non-learners thin), the interval as a bar at each point.
pub fn plot(points: &[Point], file: &Path) -> Result<(), StudyError> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| StudyError::io(file, e.to_string());
    if points.is_empty() {
        return Err(StudyError::Argument(format!(
            "{}: no point to draw (no method that does not learn ran, or no cell finished)",
            file.display()
        )));
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let hz: Vec<f64> = points.iter().map(|p| p.relief_hz).collect();
        let (x0, x1) = (
            hz.iter().copied().fold(f64::INFINITY, f64::min) * 0.8,
            hz.iter().copied().fold(0.0, f64::max) * 1.25,
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Learned first period against the relief's frequency under the pad",
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), (0.02f64..6.0).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("v / λ (Hz); feedback −3 dB at 4.8-6.2 Hz (shaded)")
            .y_desc("learned first-period RMSE (N)")
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(4.8, 0.02), (6.2, 6.0)],
                RGBColor(220, 220, 220).mix(0.5).filled(),
            )))
            .map_err(|e| err(&e))?;
        for (i, &m) in Method::ALL
            .iter()
            .filter(|m| **m != Method::FixedOffset)
            .enumerate()
        {
            let color = Palette99::pick(i).to_rgba();
            let series: Vec<(f64, stats::Estimate)> = points
                .iter()
                .filter_map(|p| {
                    let e = if m.learns() {
                        p.learners.iter().find(|c| c.method == m).map(|c| c.learned)
                    } else {
                        p.not_learning
                            .iter()
                            .find(|(n, _)| *n == m)
                            .map(|(_, e)| *e)
                    }?;
                    Some((p.relief_hz, e))
                })
                .collect();
            let width = if m.learns() { 2 } else { 1 };
            chart
                .draw_series(LineSeries::new(
                    series.iter().map(|(x, e)| (*x, e.mean.max(0.02))),
                    color.stroke_width(width),
                ))
                .map_err(|e| err(&e))?
                .label(format!(
                    "{m}{}",
                    if m.learns() { "" } else { " (no learning)" }
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width))
                });
            chart
                .draw_series(series.iter().map(|(x, e)| {
                    PathElement::new(
                        vec![(*x, e.lo.max(0.02)), (*x, e.hi.max(0.02))],
                        color.stroke_width(1),
                    )
                }))
                .map_err(|e| err(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    sweep::table::write_atomic(file, svg.as_bytes())
}

/// Runs the study into `out`: the cells, `crossover.md` and `crossover.svg`.
pub fn run(out: &Path, how: &crate::study::How) -> Result<(String, Vec<PathBuf>), StudyError> {
    crate::study::conduct(&Crossover, out, how)
}

struct Crossover;

impl crate::study::Study for Crossover {
    type Outcome = (String, Vec<PathBuf>);
    const KIND: &'static str = "crossover";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<Self::Outcome, StudyError> {
        let report = sweeps.run("", &plan()?)?;
        if sweeps.options().shard.is_some() {
            return Ok((String::new(), vec![report.summary_file]));
        }
        let points = points(&report.table);
        let md = format!(
            "# Where learning pays: the crossover\n\n`bench crossover`: {}",
            markdown(&points, SEEDS)
        );
        let file = out.join("crossover.md");
        sweep::table::write_atomic(&file, md.as_bytes())?;
        let svg = out.join("crossover.svg");
        plot(&points, &svg)?;
        Ok((md, vec![report.summary_file, file, svg]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: &[(&str, &str, usize, f64, f64)]) -> Table {
        Table {
            header: [
                "method",
                "case",
                "seed",
                "status",
                "stopped_reason",
                "first_period_rmse",
                "learned_first_period_rmse",
            ]
            .map(String::from)
            .to_vec(),
            rows: rows
                .iter()
                .map(|(m, c, k, cold, learned)| {
                    vec![
                        m.to_string(),
                        c.to_string(),
                        k.to_string(),
                        "ok".into(),
                        String::new(),
                        cold.to_string(),
                        learned.to_string(),
                    ]
                })
                .collect(),
        }
    }

    /// A learner below the best non-learner on every seed at the two fastest points, and
    /// above it at the slower ones, crosses over at the slower of the two; the best
    /// non-learner is chosen per point.
    #[test]
    fn the_crossover_is_the_lowest_frequency_of_the_winning_tail() {
        let mut rows = Vec::new();
        for (i, &lambda) in WAVELENGTHS_M.iter().enumerate() {
            let c = case(lambda);
            for k in 1..=4 {
                let jitter = 0.01 * k as f64;
                let fast = i >= WAVELENGTHS_M.len() - 2;
                let learner = if fast { 0.3 } else { 0.9 } + jitter;
                rows.push(("ccdmp_lwpr", c.clone(), k, 1.0, learner));
                // impedance_pi is best at the slow points, world_dmp_force at the fast ones.
                rows.push((
                    "impedance_pi",
                    c.clone(),
                    k,
                    1.0,
                    if fast { 0.8 } else { 0.5 } + jitter,
                ));
                rows.push((
                    "world_dmp_force",
                    c.clone(),
                    k,
                    1.0,
                    if fast { 0.6 } else { 0.7 } + jitter,
                ));
                rows.push(("ccdmp", c.clone(), k, 1.0, 2.0));
            }
        }
        let rows: Vec<(&str, &str, usize, f64, f64)> = rows
            .iter()
            .map(|(m, c, k, a, b)| (*m, c.as_str(), *k, *a, *b))
            .collect();
        let p = points(&table(&rows));
        assert_eq!(p.len(), WAVELENGTHS_M.len());
        assert_eq!(p[0].best.0, Method::ImpedancePi);
        assert_eq!(p[5].best.0, Method::WorldDmpForce);
        let at = crossover(&p, Method::CcdmpLwpr).unwrap();
        assert!((at - relief_hz(WAVELENGTHS_M[4])).abs() < 1e-12, "{at}");
        let fastest = p[5]
            .learners
            .iter()
            .find(|c| c.method == Method::CcdmpLwpr)
            .unwrap();
        assert_eq!(fastest.better.verdict, Verdict::Holds);
        // 0.5 x 0.6 = 0.3 against 0.3: claim 2's margin is about zero, not separable.
        assert_ne!(fastest.claim.verdict, Verdict::Holds);
        assert!((fastest.ratio.mean - 0.325).abs() < 1e-9);
        assert_eq!(crossover(&p, Method::PhaseIlc), None);
    }
}
