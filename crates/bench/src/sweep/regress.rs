//! The regression gate: run the suite (a sweep spec, `results/baseline/suite.toml`),
//! compare each cell's metrics with the committed `results/baseline/summary.csv` under the
//! tolerances of `results/baseline/tolerances.toml`, and say what got worse.
//!
//! `tolerances.toml` has one table per metric column:
//!
//! ```toml
//! [force_rmse]
//! abs = 0.005                   # allowed change, N (absolute) ...
//! rel = 0.25                    # ... or relative to the baseline value, whichever is larger
//! direction = "lower_is_better" # or "higher_is_better", or "equal" (either way is a change)
//! ```
//!
//! A gated metric worse than its baseline beyond tolerance, a cell that now fails
//! (status not `ok`), a baseline cell that is gone and a baseline metric that is missing
//! now are failures. Metrics without a tolerance, new cells and new metrics are reported
//! only. Wall-clock columns are never compared (nor written to the baseline).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{table::is_wall_clock, Options, SweepError, Table, LEAD_COLUMNS, TAIL_COLUMNS};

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
    /// Allowed absolute change.
    #[serde(default)]
    pub abs: Option<f64>,
    /// Allowed change relative to the baseline's magnitude.
    #[serde(default)]
    pub rel: Option<f64>,
    /// Which way is better.
    pub direction: Direction,
}

impl Tolerance {
    /// The allowed change around `baseline`: the larger of `abs` and `rel * |baseline|`.
    pub fn allowed(&self, baseline: f64) -> f64 {
        self.abs
            .unwrap_or(0.0)
            .max(self.rel.unwrap_or(0.0) * baseline.abs())
    }
}

/// Reads `tolerances.toml` (metric name -> tolerance). Errors name the file and field.
pub fn load_tolerances(file: &Path) -> Result<BTreeMap<String, Tolerance>, SweepError> {
    let text = std::fs::read_to_string(file).map_err(|e| SweepError::io(file, e))?;
    let t: BTreeMap<String, Tolerance> =
        toml::from_str(&text).map_err(|e| SweepError::spec(file, e.to_string().trim_end()))?;
    for (m, tol) in &t {
        for (name, v) in [("abs", tol.abs), ("rel", tol.rel)] {
            if v.is_some_and(|v| !(v >= 0.0 && v.is_finite())) {
                return Err(SweepError::spec(
                    file,
                    format!("field `{m}.{name}` must be zero or positive"),
                ));
            }
        }
    }
    Ok(t)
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
}

/// The gate's result.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every change found.
    pub findings: Vec<Finding>,
    /// Cells compared.
    pub cells: usize,
    /// (cell, metric) pairs compared under a tolerance.
    pub gated: usize,
}

impl Outcome {
    /// Number of failing findings.
    pub fn failures(&self) -> usize {
        self.findings.iter().filter(|f| f.verdict.fails()).count()
    }
}

fn is_identity_column(c: &str) -> bool {
    LEAD_COLUMNS.contains(&c) || TAIL_COLUMNS.contains(&c)
}

/// Compares `now` with `baseline` (both sweep summaries) under `tolerances`.
pub fn compare(baseline: &Table, now: &Table, tolerances: &BTreeMap<String, Tolerance>) -> Outcome {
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
            findings.push(Finding {
                cell: cell.clone(),
                metric: "(cell)".into(),
                baseline: "present".into(),
                now: "missing".into(),
                verdict: Verdict::Missing,
            });
            continue;
        };
        let status = now.status(nr);
        if status != super::CellStatus::Ok {
            findings.push(Finding {
                cell: cell.clone(),
                metric: "status".into(),
                baseline: baseline.get(br, "status").unwrap_or("").to_string(),
                now: format!("{status}: {}", now.get(nr, "error").unwrap_or("")),
                verdict: Verdict::Fails,
            });
            continue;
        }
        for col in &columns {
            let b = baseline.get(br, col).unwrap_or("");
            let Some(n) = now.get(nr, col) else {
                findings.push(Finding {
                    cell: cell.clone(),
                    metric: col.to_string(),
                    baseline: b.to_string(),
                    now: "(column missing)".into(),
                    verdict: Verdict::Missing,
                });
                continue;
            };
            let verdict = match tolerances.get(col.as_str()) {
                Some(tol) => {
                    gated += 1;
                    judge(b, n, tol)
                }
                None => (b != n).then_some(Verdict::Changed),
            };
            if let Some(verdict) = verdict {
                findings.push(Finding {
                    cell: cell.clone(),
                    metric: col.to_string(),
                    baseline: b.to_string(),
                    now: n.to_string(),
                    verdict,
                });
            }
        }
    }
    for col in &now.header {
        if !is_identity_column(col) && !is_wall_clock(col) && baseline.column(col).is_none() {
            findings.push(Finding {
                cell: "(all cells)".into(),
                metric: col.clone(),
                baseline: "(new metric)".into(),
                now: String::new(),
                verdict: Verdict::New,
            });
        }
    }
    for cell in ni.keys().filter(|c| !bi.contains_key(*c)) {
        findings.push(Finding {
            cell: cell.clone(),
            metric: "(cell)".into(),
            baseline: "(new cell)".into(),
            now: "present".into(),
            verdict: Verdict::New,
        });
    }
    Outcome {
        findings,
        cells: bi.len(),
        gated,
    }
}

/// Judges one gated value; None when within tolerance.
fn judge(b: &str, n: &str, tol: &Tolerance) -> Option<Verdict> {
    let (bv, nv) = match (b.parse::<f64>(), n.parse::<f64>()) {
        (Ok(x), Ok(y)) => (x, y),
        _ => return (b != n).then_some(Verdict::Worse),
    };
    if bv.is_nan() || nv.is_nan() {
        return (bv.is_nan() != nv.is_nan()).then_some(Verdict::Worse);
    }
    let allowed = tol.allowed(bv);
    let delta = nv - bv;
    match tol.direction {
        Direction::LowerIsBetter if delta > allowed => Some(Verdict::Worse),
        Direction::LowerIsBetter if delta < -allowed => Some(Verdict::Better),
        Direction::HigherIsBetter if delta < -allowed => Some(Verdict::Worse),
        Direction::HigherIsBetter if delta > allowed => Some(Verdict::Better),
        Direction::Equal if delta.abs() > allowed => Some(Verdict::Worse),
        _ => None,
    }
}

/// Renders the findings as a Markdown table (empty string when there are none).
pub fn render(outcome: &Outcome) -> String {
    if outcome.findings.is_empty() {
        return String::new();
    }
    let mut s =
        String::from("| cell | metric | baseline | now | verdict |\n|---|---|---|---|---|\n");
    for f in &outcome.findings {
        let v = match f.verdict {
            Verdict::Worse => "WORSE (fail)",
            Verdict::Fails => "FAILS (fail)",
            Verdict::Missing => "MISSING (fail)",
            Verdict::Better => "better",
            Verdict::Changed => "changed (not gated)",
            Verdict::New => "new",
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {v} |\n",
            f.cell, f.metric, f.baseline, f.now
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
}

impl Paths {
    /// The committed baseline `results/baseline/`, its `suite.toml`, cells in
    /// `results/regress/`; `baseline`/`suite`/`out` replace them when given.
    pub fn resolve(
        baseline: Option<PathBuf>,
        suite: Option<PathBuf>,
        out: Option<PathBuf>,
    ) -> Paths {
        let root = crate::scenario::project_root();
        let baseline = baseline.unwrap_or_else(|| root.join("results").join("baseline"));
        Paths {
            suite: suite.unwrap_or_else(|| baseline.join("suite.toml")),
            out: out.unwrap_or_else(|| root.join("results").join("regress")),
            baseline,
        }
    }
}

/// Runs the suite and compares it with the baseline (`update`: rewrites the baseline's
/// `summary.csv` instead, refused when a cell fails). Returns the outcome and a printable
/// account; the gate passes when `outcome.failures() == 0`.
pub fn run(
    paths: &Paths,
    update: bool,
    jobs: Option<usize>,
    progress: bool,
) -> Result<(Outcome, String), SweepError> {
    let plan = super::spec::load(&paths.suite)?;
    let tolerances = load_tolerances(&paths.baseline.join("tolerances.toml"))?;
    let baseline_file = paths.baseline.join("summary.csv");
    let baseline = if update {
        None
    } else {
        Some(Table::read(&baseline_file).map_err(|e| {
            SweepError::io(
                &baseline_file,
                format!("{e} (no baseline yet? create it with `cargo xtask regress --update`)"),
            )
        })?)
    };
    let mut opts = Options::new(&paths.out);
    opts.force = true;
    opts.jobs = jobs;
    opts.progress = progress;
    let report = super::run(&plan, &opts)?;
    let now = report.table.without_columns(is_wall_clock);
    if update {
        if !report.failed.is_empty() {
            let list: Vec<String> = report
                .failed
                .iter()
                .map(|(id, why)| format!("{id}: {why}"))
                .collect();
            return Err(SweepError::Io {
                path: baseline_file.clone(),
                message: format!("not updating: cells fail:\n  {}", list.join("\n  ")),
            });
        }
        now.write_atomic(&baseline_file)?;
        let text = format!(
            "baseline updated: {} ({} cells, {} columns)\n",
            baseline_file.display(),
            now.rows.len(),
            now.header.len()
        );
        let outcome = Outcome {
            findings: Vec::new(),
            cells: now.rows.len(),
            gated: 0,
        };
        return Ok((outcome, text));
    }
    let baseline = baseline.expect("read above");
    let outcome = compare(&baseline, &now, &tolerances);
    let mut text = render(&outcome);
    text.push_str(&format!(
        "regress: {} cells, {} gated values, {} failure(s) against {} ({:.1} s)\n",
        outcome.cells,
        outcome.gated,
        outcome.failures(),
        baseline_file.display(),
        report.wall_s
    ));
    Ok((outcome, text))
}
