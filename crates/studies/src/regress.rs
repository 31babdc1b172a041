//! The regression gate: run the suite (a sweep spec, `results/baseline/suite.toml`),
//! compare each cell's metrics with the committed `results/baseline/summary.csv` under the
//! tolerances of `results/baseline/tolerances.toml`, and say what got worse.
//!
//! `tolerances.toml` has one table per metric column, and names the columns it does not
//! gate:
//!
//! ```toml
//! not_gated = ["steps"]         # every other metric column must have a table
//!
//! [force_rmse]
//! sigmas = 3.0                  # allowed change: 3 seed-to-seed standard deviations ...
//! abs = 0.002                   # ... but at least this much, N ...
//! rel = 0.02                    # ... or this much relative to the baseline value
//! direction = "lower_is_better" # or "higher_is_better", or "equal" (either way is a change)
//! ```
//!
//! The standard deviations are those of each (cell, metric) across sensor seeds, measured
//! by `cargo xtask regress --update` (over the tolerances' `seeds`, when there are at least
//! two) into `results/baseline/spread.csv`; a value with no
//! measured spread is gated by its floor (`abs`, `rel`) alone. A table that names no
//! metric of the runner's summary (a typo), a metric column that has neither a table nor a
//! place in `not_gated`, or an unknown field is an error naming the file: the gate cannot
//! be switched off by accident.
//!
//! A gated metric worse than its baseline beyond tolerance, a cell that now fails
//! (status not `ok`), a baseline cell that is gone and a baseline metric that is missing
//! now are failures. Every gated value that moved is printed with its change and its
//! tolerance. Ungated metrics, new cells and new metrics are reported only. Wall-clock
//! columns are never compared (nor written to the baseline).

pub mod junit;
pub mod sensitivity;
pub mod spread;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::sweep::{
    table::is_wall_clock, StudyError, Table, ToleranceError, LEAD_COLUMNS, TAIL_COLUMNS,
};

/// Which way a metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Smaller is better (errors, RMSEs): only an increase beyond tolerance fails.
    LowerIsBetter,
    /// Larger is better: only a decrease beyond tolerance fails.
    HigherIsBetter,
    /// Any change beyond tolerance fails.
    Equal,
}

/// The tolerance of one metric.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Allowed change in seed-to-seed standard deviations of the (cell, metric) value
    /// (`spread.csv`).
    #[serde(default)]
    pub sigmas: Option<f64>,
    /// Allowed absolute change (a floor).
    #[serde(default)]
    pub abs: Option<f64>,
    /// Allowed change relative to the baseline's magnitude (a floor).
    #[serde(default)]
    pub rel: Option<f64>,
    /// Which way is better.
    pub direction: Direction,
}

impl Tolerance {
    /// The allowed change around `baseline`, a mean over `seeds` sensor seeds whose
    /// seed-to-seed standard deviation is `sd` (when measured): the largest of
    /// `sigmas * sd / sqrt(seeds)` (the mean's standard error), `abs` and `rel * |baseline|`.
    pub fn allowed(&self, baseline: f64, sd: Option<f64>, seeds: u64) -> f64 {
        let spread = match (self.sigmas, sd) {
            (Some(k), Some(sd)) if sd.is_finite() => k * sd / (seeds.max(1) as f64).sqrt(),
            _ => 0.0,
        };
        self.abs
            .unwrap_or(0.0)
            .max(self.rel.unwrap_or(0.0) * baseline.abs())
            .max(spread)
    }
}

/// The gate's tolerances: one per gated metric, and the metrics deliberately not gated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tolerances {
    /// The sensor seeds (1..=seeds) the suite runs at; the gate compares the means.
    pub seeds: u64,
    /// Metric column -> tolerance.
    pub metrics: BTreeMap<String, Tolerance>,
    /// Metric columns the gate reports but never fails on.
    pub not_gated: Vec<String>,
}

impl Tolerances {
    /// The tolerance of `metric`, if it is gated.
    pub fn get(&self, metric: &str) -> Option<&Tolerance> {
        self.metrics.get(metric)
    }
}

/// The metric columns of the runner's summary: every column but its text ones (scenario,
/// method, stop reason) and wall-clock ones.
pub fn metric_columns() -> Vec<String> {
    harness::metrics::Summary::columns()
        .into_iter()
        .filter(|c| {
            !harness::metrics::Summary::TEXT_COLUMNS.contains(&c.as_str()) && !is_wall_clock(c)
        })
        .collect()
}

/// Reads `tolerances.toml`. Errors name the file and field: a table that is not a metric of
/// the runner's summary, a metric with neither a table nor a place in `not_gated`, an
/// unknown field, a negative or non-finite number.
pub fn load_tolerances(file: &Path) -> Result<Tolerances, StudyError> {
    let text = std::fs::read_to_string(file).map_err(|e| StudyError::io(file, e))?;
    parse_tolerances(&text).map_err(|e| StudyError::Tolerances {
        file: file.to_path_buf(),
        source: Box::new(e),
    })
}

/// Parses the text of `tolerances.toml` (see [`load_tolerances`]).
pub fn parse_tolerances(text: &str) -> Result<Tolerances, ToleranceError> {
    let mut doc: toml::Table = toml::from_str(text).map_err(ToleranceError::Toml)?;
    let known = metric_columns();
    let seeds = match doc.remove("seeds") {
        None => 1,
        Some(toml::Value::Integer(n)) if (1..=100).contains(&n) => n as u64,
        Some(v) => return Err(ToleranceError::Seeds(v)),
    };
    let not_gated: Vec<String> = match doc.remove("not_gated") {
        None => Vec::new(),
        Some(v) => Vec::<String>::deserialize(v).map_err(ToleranceError::NotGated)?,
    };
    let unknown = |name: &str, in_not_gated: bool| ToleranceError::NotAMetric {
        name: name.to_string(),
        in_not_gated,
        closest: scenario::invalid::did_you_mean(name, &known).map(str::to_string),
        known: known.clone(),
    };
    let mut metrics = BTreeMap::new();
    for (name, value) in doc {
        if !known.contains(&name) {
            return Err(unknown(&name, false));
        }
        let tol = Tolerance::deserialize(value).map_err(|source| ToleranceError::Table {
            metric: name.clone(),
            source,
        })?;
        for (field, v) in [("sigmas", tol.sigmas), ("abs", tol.abs), ("rel", tol.rel)] {
            if v.is_some_and(|v| !(v >= 0.0 && v.is_finite())) {
                return Err(ToleranceError::Negative {
                    metric: name,
                    field,
                });
            }
        }
        metrics.insert(name, tol);
    }
    for name in &not_gated {
        if !known.contains(name) {
            return Err(unknown(name, true));
        }
        if metrics.contains_key(name) {
            return Err(ToleranceError::GatedAndNot(name.clone()));
        }
    }
    let silent: Vec<String> = known
        .iter()
        .filter(|k| !metrics.contains_key(*k) && !not_gated.contains(k))
        .cloned()
        .collect();
    if !silent.is_empty() {
        return Err(ToleranceError::Silent(silent));
    }
    Ok(Tolerances {
        seeds,
        metrics,
        not_gated,
    })
}

/// The seed-to-seed standard deviation of each (cell, metric) value (`spread.csv`).
pub type Spread = BTreeMap<(String, String), f64>;

/// The columns of `spread.csv`.
pub const SPREAD_COLUMNS: [&str; 4] = ["cell", "metric", "sd", "seeds"];

/// Reads `spread.csv`, or an empty spread when the file does not exist. Errors name the
/// file, the row and the column.
pub fn load_spread(file: &Path) -> Result<Spread, StudyError> {
    if !file.exists() {
        return Ok(Spread::new());
    }
    let t = Table::read(file)?;
    if t.header != SPREAD_COLUMNS {
        return Err(StudyError::spec(
            file,
            format!("expected the columns {}", SPREAD_COLUMNS.join(",")),
        ));
    }
    let known = metric_columns();
    let mut spread = Spread::new();
    for (i, row) in t.rows.iter().enumerate() {
        let line = i + 2;
        if !known.contains(&row[1]) {
            return Err(StudyError::spec(
                file,
                format!(
                    "line {line}: `{}` is not a metric of the runner's summary",
                    row[1]
                ),
            ));
        }
        let sd: f64 = row[2]
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                StudyError::spec(
                    file,
                    format!(
                        "line {line}: column `sd` holds `{}`, not a number >= 0",
                        row[2]
                    ),
                )
            })?;
        spread.insert((row[0].clone(), row[1].clone()), sd);
    }
    Ok(spread)
}

/// What the gate found for one cell and metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Worse than the baseline beyond tolerance (a failure).
    Worse,
    /// The cell fails now (a failure).
    Fails,
    /// In the baseline, missing now (a failure).
    Missing,
    /// Better than the baseline beyond tolerance.
    Better,
    /// Moved, within its tolerance (reported, never a failure).
    Within,
    /// Changed, but the metric has no tolerance (reported only).
    Changed,
    /// New cell or metric (reported only).
    New,
}

impl Verdict {
    /// Whether this finding fails the gate.
    pub fn fails(self) -> bool {
        matches!(self, Verdict::Worse | Verdict::Fails | Verdict::Missing)
    }
}

/// One line of the gate's table.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Cell id.
    pub cell: String,
    /// Metric column (or `status`).
    pub metric: String,
    /// Baseline value.
    pub baseline: String,
    /// Value now.
    pub now: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The change relative to the baseline's magnitude, when both are numbers.
    pub change: Option<f64>,
    /// The allowed change (absolute), when the metric is gated.
    pub allowed: Option<f64>,
}

impl Finding {
    /// A finding with no change or tolerance to show.
    fn plain(cell: &str, metric: &str, baseline: &str, now: &str, verdict: Verdict) -> Finding {
        Finding {
            cell: cell.to_string(),
            metric: metric.to_string(),
            baseline: baseline.to_string(),
            now: now.to_string(),
            verdict,
            change: None,
            allowed: None,
        }
    }

    /// How much of its tolerance the change used (1 = at the limit), when gated.
    pub fn used(&self) -> Option<f64> {
        let (b, n) = (
            self.baseline.parse::<f64>().ok()?,
            self.now.parse::<f64>().ok()?,
        );
        let allowed = self.allowed?;
        let delta = (n - b).abs();
        Some(if allowed > 0.0 {
            delta / allowed
        } else if delta > 0.0 {
            f64::INFINITY
        } else {
            0.0
        })
    }
}

/// The gate's result.
#[derive(Debug, Clone)]
pub struct GateVerdict {
    /// Every change found.
    pub findings: Vec<Finding>,
    /// Cells compared.
    pub cells: usize,
    /// (cell, metric) pairs compared under a tolerance.
    pub gated: usize,
}

impl GateVerdict {
    /// Number of failing findings.
    pub fn failures(&self) -> usize {
        self.findings.iter().filter(|f| f.verdict.fails()).count()
    }
}

fn is_identity_column(c: &str) -> bool {
    LEAD_COLUMNS.contains(&c) || TAIL_COLUMNS.contains(&c)
}

/// Compares `now` with `baseline` (both sweep summaries) under `tolerances`, each value's
/// tolerance widened by its measured seed-to-seed `spread`.
pub fn compare(
    baseline: &Table,
    now: &Table,
    tolerances: &Tolerances,
    spread: &Spread,
) -> GateVerdict {
    let mut findings = Vec::new();
    let mut gated = 0;
    let index = |t: &Table| -> BTreeMap<String, usize> {
        (0..t.rows.len())
            .map(|r| (t.get(r, "cell").unwrap_or("").to_string(), r))
            .collect()
    };
    let (bi, ni) = (index(baseline), index(now));
    let columns: Vec<&String> = baseline
        .header
        .iter()
        .filter(|c| !is_identity_column(c) && !is_wall_clock(c))
        .collect();
    for (cell, &br) in &bi {
        let Some(&nr) = ni.get(cell) else {
            findings.push(Finding::plain(
                cell,
                "(cell)",
                "present",
                "missing",
                Verdict::Missing,
            ));
            continue;
        };
        let status = now.status(nr);
        if status != crate::sweep::CellStatus::Ok {
            let was = baseline.get(br, "status").unwrap_or("");
            let is = format!("{status}: {}", now.get(nr, "error").unwrap_or(""));
            findings.push(Finding::plain(cell, "status", was, &is, Verdict::Fails));
            continue;
        }
        for col in &columns {
            let b = baseline.get(br, col).unwrap_or("");
            let Some(n) = now.get(nr, col) else {
                findings.push(Finding::plain(
                    cell,
                    col,
                    b,
                    "(column missing)",
                    Verdict::Missing,
                ));
                continue;
            };
            let mut finding = Finding::plain(cell, col, b, n, Verdict::Changed);
            finding.change = relative_change(b, n);
            match tolerances.get(col.as_str()) {
                Some(tol) => {
                    gated += 1;
                    let sd = spread.get(&(cell.clone(), col.to_string())).copied();
                    let (verdict, allowed) = judge(b, n, tol, sd, tolerances.seeds);
                    finding.allowed = allowed;
                    match verdict {
                        Some(v) => finding.verdict = v,
                        None => continue,
                    }
                }
                None if b == n => continue,
                None => {}
            }
            findings.push(finding);
        }
    }
    for col in &now.header {
        if !is_identity_column(col) && !is_wall_clock(col) && baseline.column(col).is_none() {
            findings.push(Finding::plain(
                "(all cells)",
                col,
                "(new metric)",
                "",
                Verdict::New,
            ));
        }
    }
    for cell in ni.keys().filter(|c| !bi.contains_key(*c)) {
        findings.push(Finding::plain(
            cell,
            "(cell)",
            "(new cell)",
            "present",
            Verdict::New,
        ));
    }
    GateVerdict {
        findings,
        cells: bi.len(),
        gated,
    }
}

/// `(now - baseline) / |baseline|`, when both are numbers and the baseline is not zero.
fn relative_change(b: &str, n: &str) -> Option<f64> {
    let (b, n) = (b.parse::<f64>().ok()?, n.parse::<f64>().ok()?);
    (b != 0.0 && b.is_finite() && n.is_finite()).then(|| (n - b) / b.abs())
}

/// Judges one gated value: its verdict (None when it did not move) and its allowed change.
fn judge(
    b: &str,
    n: &str,
    tol: &Tolerance,
    sd: Option<f64>,
    seeds: u64,
) -> (Option<Verdict>, Option<f64>) {
    let (Ok(bv), Ok(nv)) = (b.parse::<f64>(), n.parse::<f64>()) else {
        return ((b != n).then_some(Verdict::Worse), None);
    };
    if bv.is_nan() || nv.is_nan() {
        return ((bv.is_nan() != nv.is_nan()).then_some(Verdict::Worse), None);
    }
    let allowed = tol.allowed(bv, sd, seeds);
    let delta = nv - bv;
    let verdict = match tol.direction {
        _ if delta == 0.0 => None,
        Direction::LowerIsBetter if delta > allowed => Some(Verdict::Worse),
        Direction::LowerIsBetter if delta < -allowed => Some(Verdict::Better),
        Direction::HigherIsBetter if delta < -allowed => Some(Verdict::Worse),
        Direction::HigherIsBetter if delta > allowed => Some(Verdict::Better),
        Direction::Equal if delta.abs() > allowed => Some(Verdict::Worse),
        _ => Some(Verdict::Within),
    };
    (verdict, Some(allowed))
}

/// A number with 4 significant digits (the gate's table), or the text as it is.
fn short(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() && x != 0.0 => {
            let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
            format!("{x:.digits$}")
        }
        _ => v.to_string(),
    }
}

/// Renders the findings as a Markdown table (empty string when there are none): failures
/// first, then the gated values by how much of their tolerance they used, then the rest.
pub fn render(outcome: &GateVerdict) -> String {
    if outcome.findings.is_empty() {
        return String::new();
    }
    let mut rows: Vec<&Finding> = outcome.findings.iter().collect();
    rows.sort_by(|a, b| {
        let key = |f: &Finding| (!f.verdict.fails(), f.allowed.is_none());
        key(a)
            .cmp(&key(b))
            .then(b.used().unwrap_or(0.0).total_cmp(&a.used().unwrap_or(0.0)))
    });
    let mut s = String::from(
        "| cell | metric | baseline | now | change | tolerance | used | verdict |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for f in rows {
        let v = match f.verdict {
            Verdict::Worse => "WORSE (fail)",
            Verdict::Fails => "FAILS (fail)",
            Verdict::Missing => "MISSING (fail)",
            Verdict::Better => "better",
            Verdict::Within => "within",
            Verdict::Changed => "changed (not gated)",
            Verdict::New => "new",
        };
        let change = f
            .change
            .map(|c| format!("{:+.1} %", 100.0 * c))
            .unwrap_or_default();
        let tolerance = f
            .allowed
            .map(|a| {
                let b = f.baseline.parse::<f64>().unwrap_or(0.0).abs();
                if b > 0.0 {
                    format!("±{} ({:.1} %)", short(&a.to_string()), 100.0 * a / b)
                } else {
                    format!("±{}", short(&a.to_string()))
                }
            })
            .unwrap_or_default();
        let used = f
            .used()
            .map(|u| format!("{:.0} %", 100.0 * u))
            .unwrap_or_default();
        s.push_str(&format!(
            "| {} | {} | {} | {} | {change} | {tolerance} | {used} | {v} |\n",
            f.cell,
            f.metric,
            short(&f.baseline),
            short(&f.now)
        ));
    }
    s
}

/// Where the gate reads and writes.
#[derive(Debug, Clone)]
pub struct Paths {
    /// Baseline folder (`summary.csv`, `tolerances.toml`).
    pub baseline: PathBuf,
    /// Suite (a sweep spec).
    pub suite: PathBuf,
    /// Where the suite's cells are written.
    pub out: PathBuf,
    /// Which existing `out` may be written into (`--force`: one this project did not write).
    pub replace: harness::output::folder::Replace,
}

impl Paths {
    /// The committed baseline `results/baseline/`, its `suite.toml`, cells in
    /// `results/regress/`; `baseline`/`suite`/`out` replace them when given.
    pub fn resolve(
        baseline: Option<PathBuf>,
        suite: Option<PathBuf>,
        out: Option<PathBuf>,
    ) -> Paths {
        let root = scenario::project_root();
        let baseline = baseline.unwrap_or_else(|| root.join("results").join("baseline"));
        Paths {
            suite: suite.unwrap_or_else(|| baseline.join("suite.toml")),
            out: out.unwrap_or_else(|| root.join("results").join("regress")),
            baseline,
            replace: harness::output::folder::Replace::IfMarked,
        }
    }
}

/// What a suite run at several seeds gave.
#[derive(Debug, Clone)]
pub struct SeededRuns {
    /// Each seed's summary (wall clock dropped), seed 1 first.
    pub tables: Vec<Table>,
    /// The failed cells: id and `seed S: reason`.
    pub failed: Vec<(String, String)>,
    /// Wall-clock time of all the runs (s).
    pub wall_s: f64,
}

/// The suite's cells run at sensor seeds 1..=`seeds` (cells in `OUT/FOLDER/seed-S/`, the
/// study's folder itself where `folder` is empty).
pub fn run_seeds(
    plan: &crate::sweep::Plan,
    sweeps: &mut crate::study::Sweeps,
    folder: &str,
    seeds: u64,
) -> Result<SeededRuns, StudyError> {
    let mut tables = Vec::new();
    let mut failed = Vec::new();
    let mut wall_s = 0.0;
    for seed in 1..=seeds {
        let seeded = plan
            .clone()
            .with_base_overrides(&[("sensing.seed".into(), toml::Value::Integer(seed as i64))]);
        let sub = if folder.is_empty() {
            format!("seed-{seed}")
        } else {
            format!("{folder}/seed-{seed}")
        };
        let report = sweeps.run(&sub, &seeded)?;
        wall_s += report.wall_s;
        failed.extend(
            report
                .failed
                .into_iter()
                .map(|(id, why)| (id, format!("seed {seed}: {why}"))),
        );
        tables.push(report.table.without_columns(is_wall_clock));
    }
    Ok(SeededRuns {
        tables,
        failed,
        wall_s,
    })
}

/// The per-cell mean over the seeds' summaries: metric columns averaged (NaN when any
/// seed's value is not a number), the other columns from seed 1, and a cell that failed
/// in any seed marked with that seed's status and reason.
pub fn mean_table(tables: &[Table]) -> Table {
    let Some(first) = tables.first() else {
        return Table::default();
    };
    let metrics = metric_columns();
    let mut out = first.clone();
    for (r, row) in out.rows.iter_mut().enumerate() {
        let cell = first.get(r, "cell").unwrap_or("");
        let rows: Vec<(&Table, usize)> = tables
            .iter()
            .filter_map(|t| {
                (0..t.rows.len())
                    .find(|&i| t.get(i, "cell") == Some(cell))
                    .map(|i| (t, i))
            })
            .collect();
        for (c, name) in first.header.iter().enumerate() {
            if name == "status" || name == "error" {
                if let Some((t, i)) = rows
                    .iter()
                    .find(|(t, i)| t.status(*i) != crate::sweep::CellStatus::Ok)
                {
                    row[c] = t.get(*i, name).unwrap_or("").to_string();
                }
                continue;
            }
            if !metrics.contains(name) {
                continue;
            }
            let values: Vec<f64> = rows
                .iter()
                .map(|(t, i)| {
                    t.get(*i, name)
                        .and_then(|v| v.parse().ok())
                        .unwrap_or(f64::NAN)
                })
                .collect();
            if values.len() == tables.len() {
                row[c] = (values.iter().sum::<f64>() / values.len() as f64).to_string();
            } else {
                row[c] = "NaN".into();
            }
        }
    }
    out
}

/// Runs the suite at the tolerances' seeds and compares the means with the baseline
/// (`update`: rewrites the baseline's `summary.csv` and `spread.csv` from the runs instead,
/// refused when a cell fails). Returns the outcome and a printable account; the gate passes
/// when `outcome.failures() == 0`.
pub fn run(
    paths: &Paths,
    update: bool,
    jobs: Option<usize>,
    progress: bool,
) -> Result<(GateVerdict, String), StudyError> {
    let spread_file = paths.baseline.join("spread.csv");
    let baseline_file = paths.baseline.join("summary.csv");
    // Everything the gate reads is read before its folder is claimed.
    let gate = Gate {
        plan: crate::sweep::spec::load(&paths.suite)?,
        tolerances: load_tolerances(&paths.baseline.join("tolerances.toml"))?,
        spread: load_spread(&spread_file)?,
        baseline: if update {
            None
        } else {
            Some(Table::read(&baseline_file).map_err(|e| {
                StudyError::io(
                    &baseline_file,
                    format!("{e} (no baseline yet? create it with `cargo xtask regress --update`)"),
                )
            })?)
        },
        spread_file,
        baseline_file,
    };
    let how = crate::study::How {
        replace: paths.replace,
        shard: None,
        // Every cell, always fresh.
        force: true,
        jobs,
        progress,
        // The gate reads the cells' summaries; a failing cell's records are written by
        // running it again (`Gate::records_of_failures`).
        timeseries: false,
        keep_records: Vec::new(),
    };
    crate::study::conduct(&gate, &paths.out, &how)
}

/// The regression gate as a study: the suite at the tolerances' seeds, judged against the
/// baseline (or, `baseline` `None`, written as the new baseline).
struct Gate {
    plan: crate::sweep::Plan,
    tolerances: Tolerances,
    spread: Spread,
    spread_file: PathBuf,
    baseline_file: PathBuf,
    baseline: Option<Table>,
}

impl crate::study::Study for Gate {
    type Outcome = (GateVerdict, String);
    const KIND: &'static str = "regress";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<Self::Outcome, StudyError> {
        let runs = run_seeds(&self.plan, sweeps, "", self.tolerances.seeds)?;
        match &self.baseline {
            None => self.update(&runs),
            Some(baseline) => self.judge(out, baseline, &runs, sweeps),
        }
    }
}

/// The folder under the gate's where its failing cells are run again with their records.
pub const RECORDS_FOLDER: &str = "records";

impl Gate {
    /// Writes the runs' means as the new baseline (and their spread), refused when a cell
    /// failed.
    fn update(&self, runs: &SeededRuns) -> Result<(GateVerdict, String), StudyError> {
        let (tolerances, baseline_file, spread_file) =
            (&self.tolerances, &self.baseline_file, &self.spread_file);
        let (tables, failed) = (&runs.tables, &runs.failed);
        let now = mean_table(tables);
        if !failed.is_empty() {
            let list: Vec<String> = failed
                .iter()
                .map(|(id, why)| format!("{id}: {why}"))
                .collect();
            return Err(StudyError::NotUpdated {
                baseline: baseline_file.clone(),
                failed: list,
            });
        }
        now.write_atomic(baseline_file)?;
        let mut text = format!(
            "baseline updated: {} ({} cells, {} columns, means over sensor seeds 1..={})\n",
            baseline_file.display(),
            now.rows.len(),
            now.header.len(),
            tolerances.seeds
        );
        if tolerances.seeds >= 2 {
            text.push_str(&spread::write(tables, &now, spread_file)?);
        } else if spread_file.exists() {
            // One seed measures no spread; an older one would no longer match the baseline.
            std::fs::remove_file(spread_file).map_err(|e| StudyError::io(spread_file, e))?;
            text.push_str(&format!(
                "removed {}: one seed measures no spread (tolerances are the floors alone)\n",
                spread_file.display()
            ));
        }
        let outcome = GateVerdict {
            findings: Vec::new(),
            cells: now.rows.len(),
            gated: 0,
        };
        Ok((outcome, text))
    }

    /// Compares the runs' means with `baseline` and writes `regress.md` and the JUnit file.
    fn judge(
        &self,
        out: &Path,
        baseline: &Table,
        runs: &SeededRuns,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<(GateVerdict, String), StudyError> {
        let now = mean_table(&runs.tables);
        let outcome = compare(baseline, &now, &self.tolerances, &self.spread);
        let mut text = render(&outcome);
        text.push_str(&self.records_of_failures(out, &outcome, sweeps)?);
        text.push_str(&format!(
            "regress: {} cells, {} gated values (means over sensor seeds 1..={}), {} failure(s) against {} ({:.1} s)\n",
            outcome.cells,
            outcome.gated,
            self.tolerances.seeds,
            outcome.failures(),
            self.baseline_file.display(),
            runs.wall_s
        ));
        // For CI: the table as Markdown, the findings as JUnit XML.
        for (name, body) in [
            ("regress.md", text.clone()),
            ("regress.junit.xml", junit::render(&outcome)),
        ] {
            crate::sweep::table::write_atomic(&out.join(name), body.as_bytes())?;
        }
        Ok((outcome, text))
    }

    /// Runs the cells the gate failed on again, at every seed, with their full records
    /// (time series, plot, frames) into `OUT/records/seed-S/cells/CELL/`: the gate's cells
    /// keep only what it reads (their summaries), and a run is deterministic
    /// (`harness/tests/wiping.rs::wiping_is_deterministic`), so the rerun is the run the
    /// gate judged. Returns the line saying where they are (empty when nothing failed).
    fn records_of_failures(
        &self,
        out: &Path,
        outcome: &GateVerdict,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<String, StudyError> {
        let failing: std::collections::BTreeSet<&str> = outcome
            .findings
            .iter()
            .filter(|f| f.verdict.fails())
            .map(|f| f.cell.as_str())
            .collect();
        let mut plan = self.plan.clone();
        plan.cells.retain(|c| failing.contains(c.id.as_str()));
        if plan.cells.is_empty() {
            return Ok(String::new());
        }
        sweeps.keep_records(plan.cells.iter().map(|c| c.id.clone()).collect());
        run_seeds(&plan, sweeps, RECORDS_FOLDER, self.tolerances.seeds)?;
        Ok(format!(
            "the {} failing cell(s) run again with their full records (time series, plot, frames): {}\n",
            plan.cells.len(),
            out.join(RECORDS_FOLDER).join("seed-S/cells/CELL").display()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tolerances text gating `force_rmse` and listing every other metric as not gated.
    fn minimal(extra: &str) -> String {
        let others: Vec<String> = metric_columns()
            .into_iter()
            .filter(|m| m != "force_rmse")
            .map(|m| format!("\"{m}\""))
            .collect();
        format!(
            "seeds = 4\nnot_gated = [{}]\n[force_rmse]\nsigmas = 3.0\nabs = 0.001\ndirection = \"lower_is_better\"\n{extra}",
            others.join(", ")
        )
    }

    #[test]
    fn a_misspelt_metric_table_is_an_error_with_a_suggestion() {
        let text = minimal("").replace("[force_rmse]", "[force_rmes]");
        let err = parse_tolerances(&text).unwrap_err();
        assert!(
            matches!(&err, ToleranceError::NotAMetric { name, closest: Some(c), in_not_gated: false, .. }
                if name == "force_rmes" && c == "force_rmse"),
            "{err}"
        );
        let err = err.to_string();
        assert!(
            err.contains("`force_rmes`") && err.contains("did you mean `force_rmse`"),
            "{err}"
        );
    }

    #[test]
    fn a_metric_neither_gated_nor_listed_is_an_error() {
        let text = minimal("").replace("\"converged_rmse\", ", "");
        let err = parse_tolerances(&text).unwrap_err();
        assert!(
            matches!(&err, ToleranceError::Silent(m) if m == &["converged_rmse"]),
            "{err}"
        );
        let err = err.to_string();
        assert!(
            err.contains("converged_rmse") && err.contains("not_gated"),
            "{err}"
        );
        assert!(parse_tolerances(&minimal("")).is_ok());
    }

    /// The tolerance errors read word for word as they always did.
    #[test]
    fn tolerance_errors_read_as_before() {
        let known = metric_columns().join(", ");
        let text = minimal("").replace("[force_rmse]", "[force_rmes]");
        assert_eq!(
            parse_tolerances(&text).unwrap_err().to_string(),
            format!(
                "table `force_rmes` is not a metric of the runner's summary; did you mean \
                 `force_rmse`? (metrics: {known})"
            )
        );
        let text = minimal("").replace("\"steps\"", "\"zzzzzzzzzz\"");
        assert_eq!(
            parse_tolerances(&text).unwrap_err().to_string(),
            format!(
                "`not_gated` entry `zzzzzzzzzz` is not a metric of the runner's summary \
                 (metrics: {known})"
            )
        );
        let text = minimal("").replace("\"converged_rmse\", ", "");
        assert_eq!(
            parse_tolerances(&text).unwrap_err().to_string(),
            "metric(s) converged_rmse have no tolerance table and are not listed in \
             `not_gated`: gate them or say they are not gated"
        );
        let text = minimal("").replace("seeds = 4", "seeds = 0");
        assert_eq!(
            parse_tolerances(&text).unwrap_err().to_string(),
            "field `seeds` must be a whole number within 1..=100 (got 0)"
        );
        let err = parse_tolerances("x = ").unwrap_err();
        let toml = toml::from_str::<toml::Table>("x = ")
            .unwrap_err()
            .to_string();
        assert_eq!(err.to_string(), toml.trim_end());
    }

    #[test]
    fn unknown_fields_bad_numbers_and_bad_seeds_are_errors_naming_them() {
        let err = parse_tolerances(&minimal("relative = 0.1\n")).unwrap_err();
        assert!(matches!(&err, ToleranceError::Table { metric, .. } if metric == "force_rmse"));
        let err = err.to_string();
        assert!(
            err.contains("[force_rmse]") && err.contains("relative"),
            "{err}"
        );
        let err = parse_tolerances(&minimal("rel = -0.1\n")).unwrap_err();
        assert!(
            matches!(&err, ToleranceError::Negative { metric, field: "rel" } if metric == "force_rmse"),
            "{err}"
        );
        assert!(err.to_string().contains("force_rmse.rel"), "{err}");
        let err = parse_tolerances(&minimal("").replace("seeds = 4", "seeds = 0")).unwrap_err();
        assert!(matches!(err, ToleranceError::Seeds(_)), "{err}");
        assert!(err.to_string().contains("seeds"), "{err}");
        let err = parse_tolerances(&minimal("").replace("\"steps\"", "\"stepz\"")).unwrap_err();
        assert!(
            matches!(
                &err,
                ToleranceError::NotAMetric {
                    in_not_gated: true,
                    ..
                }
            ),
            "{err}"
        );
        let err = err.to_string();
        assert!(
            err.contains("stepz") && err.contains("did you mean `steps`"),
            "{err}"
        );
    }

    #[test]
    fn the_allowed_change_is_the_largest_of_the_standard_error_and_the_floors() {
        let tol = Tolerance {
            sigmas: Some(3.0),
            abs: Some(0.001),
            rel: Some(0.01),
            direction: Direction::LowerIsBetter,
        };
        // 3 * 0.04 / sqrt(4) = 0.06 beats 0.001 and 1 % of 1.0.
        assert!((tol.allowed(1.0, Some(0.04), 4) - 0.06).abs() < 1e-12);
        // No measured spread: the floors alone.
        assert!((tol.allowed(1.0, None, 4) - 0.01).abs() < 1e-12);
        assert!((tol.allowed(0.0, None, 4) - 0.001).abs() < 1e-12);
    }

    #[test]
    fn every_gated_value_that_moved_is_reported_with_its_change_and_tolerance() {
        let tolerances = parse_tolerances(&minimal("")).unwrap();
        let table = |v: &str| Table {
            header: ["cell", "force_rmse", "status", "error"]
                .map(String::from)
                .to_vec(),
            rows: vec![["a", v, "ok", ""].map(String::from).to_vec()],
        };
        let spread: Spread = [(("a".to_string(), "force_rmse".to_string()), 0.02)].into();
        // Allowed: 3 * 0.02 / 2 = 0.03. A move of 0.02 is within, reported; 0.04 fails.
        let within = compare(&table("0.50"), &table("0.52"), &tolerances, &spread);
        assert_eq!(within.failures(), 0);
        let f = &within.findings[0];
        assert_eq!(f.verdict, Verdict::Within);
        assert!((f.allowed.unwrap() - 0.03).abs() < 1e-12);
        assert!((f.change.unwrap() - 0.04).abs() < 1e-12);
        let text = render(&within);
        assert!(text.contains("+4.0 %") && text.contains("67 %"), "{text}");
        let worse = compare(&table("0.50"), &table("0.54"), &tolerances, &spread);
        assert_eq!(worse.failures(), 1);
        assert!(
            compare(&table("0.50"), &table("0.50"), &tolerances, &spread)
                .findings
                .is_empty()
        );
    }

    #[test]
    fn the_mean_table_averages_metrics_and_keeps_a_failure() {
        let t = |v: &str, status: &str| Table {
            header: ["cell", "force_rmse", "status", "error"]
                .map(String::from)
                .to_vec(),
            rows: vec![["a", v, status, ""].map(String::from).to_vec()],
        };
        let m = mean_table(&[t("1.0", "ok"), t("2.0", "ok")]);
        assert_eq!(m.get(0, "force_rmse"), Some("1.5"));
        let m = mean_table(&[t("1.0", "ok"), t("NaN", "failed")]);
        assert_eq!(m.get(0, "force_rmse"), Some("NaN"));
        assert_eq!(m.get(0, "status"), Some("failed"));
    }
}
