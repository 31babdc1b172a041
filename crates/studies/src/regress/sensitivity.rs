//! How sensitive the gate is: every cell of the suite run again, at the gate's seeds, with
//! its controller's gain cut (by 10, 25 and 50 % by default), each judged alone against its
//! baseline row under the shipped tolerances (`cargo xtask regress --sensitivity`). A gate that lets a
//! 25 % gain change through on some cell cannot be trusted to catch a regression there.

use std::collections::BTreeMap;

use controllers::wiping::Method;

use super::{compare, load_spread, load_tolerances, Finding, Paths};
use crate::sweep::{Cell, Plan, StudyError, Table};
use scenario::{self, Override, Task};

/// The gains a cell's controller is tuned by, as (field, value): the press loop's `kp` and
/// `ki`; the coupling gain `k_c` of eq. 6 for the methods that adapt through it; the depth
/// loop's gains of `world_dmp_force` and `impedance_pi`. Empty for a method with no force feedback gain.
pub fn gains(cell: &Cell) -> Result<Vec<(&'static str, f64)>, StudyError> {
    let ls = scenario::load_with_overrides(&cell.file, &cell.overrides)?;
    Ok(match ls.scenario.task() {
        Task::Press(p) => vec![("press.kp", p.kp), ("press.ki", p.ki)],
        Task::Wiping(w) => match w.method {
            Method::CcdmpLwpr
            | Method::CcdmpLwprDetail
            | Method::Ccdmp
            | Method::WorldDmpLwpr
            | Method::PhaseIlc => vec![("wiping.k_c", w.k_c)],
            Method::WorldDmpForce => vec![
                ("wiping.world_kp_m_per_n", w.world_kp_m_per_n),
                ("wiping.world_ki_m_per_ns", w.world_ki_m_per_ns),
            ],
            Method::ImpedancePi => vec![
                ("wiping.impedance_pi_kp_m_per_n", w.impedance_pi_kp_m_per_n),
                (
                    "wiping.impedance_pi_ki_m_per_ns",
                    w.impedance_pi_ki_m_per_ns,
                ),
            ],
            Method::FixedOffset => Vec::new(),
        },
        // The hand-over's reach has no force feedback gain.
        Task::Handover(_) => Vec::new(),
    })
}

/// The name of a cell's gains, for the table.
fn gain_label(gains: &[(&str, f64)]) -> String {
    let names: Vec<&str> = gains
        .iter()
        .map(|(f, _)| f.rsplit('.').next().unwrap_or(f))
        .collect();
    names.join(" & ")
}

/// One cell's result under one gain change.
#[derive(Debug, Clone)]
pub struct Probe {
    /// The suite cell.
    pub cell: String,
    /// The gain names.
    pub gain: String,
    /// The factor the gains were multiplied by.
    pub factor: f64,
    /// Whether the gate failed.
    pub fails: bool,
    /// The gated value that used most of its tolerance (or the failing one).
    pub worst: Option<Finding>,
}

/// Runs every suite cell with its gains times each of `factors` (cells in
/// `OUT/sensitivity/`), judges each alone against its baseline row, and returns the probes
/// and a Markdown account.
pub fn run(
    paths: &Paths,
    factors: &[f64],
    jobs: Option<usize>,
) -> Result<(Vec<Probe>, String), StudyError> {
    let suite = crate::sweep::spec::load(&paths.suite)?;
    let tolerances = load_tolerances(&paths.baseline.join("tolerances.toml"))?;
    let spread = load_spread(&paths.baseline.join("spread.csv"))?;
    let baseline_file = paths.baseline.join("summary.csv");
    let baseline = Table::read(&baseline_file)?;
    let mut cells = Vec::new();
    let mut labels: BTreeMap<String, (String, String, f64)> = BTreeMap::new();
    for cell in &suite.cells {
        let g = gains(cell)?;
        if g.is_empty() {
            continue;
        }
        for &factor in factors {
            let pct = (100.0 * (factor - 1.0)).round() as i64;
            let mut overrides = cell.overrides.clone();
            overrides.extend(
                g.iter()
                    .map(|(f, v)| -> Override { (f.to_string(), toml::Value::Float(v * factor)) }),
            );
            let id = format!("{}__gain{pct:+}", cell.id);
            labels.insert(id.clone(), (cell.id.clone(), gain_label(&g), factor));
            cells.push(Cell {
                index: cells.len(),
                id,
                scenario: cell.scenario.clone(),
                file: cell.file.clone(),
                params: Vec::new(),
                overrides,
            });
        }
    }
    let plan = Plan {
        name: "sensitivity".into(),
        description: "the suite with each cell's gains cut".into(),
        param_columns: Vec::new(),
        cells,
        shard_by: None,
    };
    let probe = Sensitivity {
        plan,
        labels,
        tolerances,
        spread,
        baseline,
        baseline_file,
    };
    let how = crate::study::How {
        replace: paths.replace,
        shard: None,
        force: false,
        jobs,
        progress: true,
        timeseries: true,
        keep_records: Vec::new(),
    };
    let probes = crate::study::conduct(&probe, &paths.out, &how)?;
    let text = markdown(&probes, factors);
    Ok((probes, text))
}

/// The sensitivity probe as a study: the suite's cells with cut gains, in the gate's folder
/// (`OUT/sensitivity/`), each judged alone against its baseline row.
struct Sensitivity {
    plan: Plan,
    /// Each probe cell's (suite cell, gain label, factor).
    labels: BTreeMap<String, (String, String, f64)>,
    tolerances: super::Tolerances,
    spread: super::Spread,
    baseline: Table,
    baseline_file: std::path::PathBuf,
}

impl crate::study::Study for Sensitivity {
    type Outcome = Vec<Probe>;
    const KIND: &'static str = "regress";

    fn conduct(
        &self,
        _out: &std::path::Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<Vec<Probe>, StudyError> {
        let runs = super::run_seeds(&self.plan, sweeps, "sensitivity", self.tolerances.seeds)?;
        self.judge(&super::mean_table(&runs.tables))
    }
}

impl Sensitivity {
    /// Each probe cell of `now` against its suite cell's baseline row.
    fn judge(&self, now: &Table) -> Result<Vec<Probe>, StudyError> {
        let (labels, baseline, baseline_file) = (&self.labels, &self.baseline, &self.baseline_file);
        let (tolerances, spread) = (&self.tolerances, &self.spread);
        let mut probes = Vec::new();
        for r in 0..now.rows.len() {
            let id = now.get(r, "cell").unwrap_or("");
            let Some((orig, gain, factor)) = labels.get(id) else {
                continue;
            };
            let Some(br) =
                (0..baseline.rows.len()).find(|&b| baseline.get(b, "cell") == Some(orig))
            else {
                return Err(StudyError::spec(
                    baseline_file,
                    format!("the suite's cell `{orig}` has no baseline row"),
                ));
            };
            let one = |t: &Table, row: usize| {
                let mut only = Table {
                    header: t.header.clone(),
                    rows: vec![t.rows[row].clone()],
                };
                if let Some(c) = only.column("cell") {
                    only.rows[0][c] = orig.clone();
                }
                only
            };
            let outcome = compare(&one(baseline, br), &one(now, r), tolerances, spread);
            let fails = outcome.failures() > 0;
            // The failing finding that moved most, or else the gated value nearest its limit.
            let worst = outcome
                .findings
                .iter()
                .filter(|f| !fails || f.verdict.fails())
                .max_by(|a, b| a.used().unwrap_or(0.0).total_cmp(&b.used().unwrap_or(0.0)))
                .cloned();
            probes.push(Probe {
                cell: orig.clone(),
                gain: gain.clone(),
                factor: *factor,
                fails,
                worst,
            });
        }
        Ok(probes)
    }
}

/// One probe as a table entry: FAIL or pass, with the value that moved most.
fn entry(p: &Probe) -> String {
    let verdict = if p.fails { "FAIL" } else { "pass" };
    match &p.worst {
        Some(f) => {
            let change = f
                .change
                .map(|c| format!(" {:+.1} %", 100.0 * c))
                .unwrap_or_default();
            let used = f
                .used()
                .filter(|u| u.is_finite())
                .map(|u| format!(", {:.0} % of tol.", 100.0 * u))
                .unwrap_or_default();
            format!("{verdict}: {}{change}{used}", f.metric)
        }
        None => format!("{verdict}: nothing moved"),
    }
}

/// The probes as a Markdown table (a row per cell, a column per factor) and a count.
pub fn markdown(probes: &[Probe], factors: &[f64]) -> String {
    let cols: Vec<String> = factors
        .iter()
        .map(|f| format!("{:+.0} %", 100.0 * (f - 1.0)))
        .collect();
    let mut s = crate::sweep::table::markdown_header(&["cell", "gain"], &cols);
    let cells = crate::sweep::table::distinct(probes.iter().map(|p| p.cell.clone()));
    for c in &cells {
        let row: Vec<&Probe> = probes.iter().filter(|p| &p.cell == c).collect();
        s.push_str(&format!(
            "| {c} | {} |",
            row.first().map_or("", |p| p.gain.as_str())
        ));
        for &f in factors {
            let e = row
                .iter()
                .find(|p| p.factor == f)
                .map(|p| entry(p))
                .unwrap_or_default();
            s.push_str(&format!(" {e} |"));
        }
        s.push('\n');
    }
    for (i, &f) in factors.iter().enumerate() {
        let at: Vec<&Probe> = probes.iter().filter(|p| p.factor == f).collect();
        let failed = at.iter().filter(|p| p.fails).count();
        s.push_str(&format!(
            "\n{}: {failed} of {} cells fail the gate",
            cols[i],
            at.len()
        ));
    }
    s.push('\n');
    s
}
