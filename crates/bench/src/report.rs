//! `bench report`: every wiping method on every shipped wiping scenario and on the transfer
//! cases, in parallel, reusing finished cells like a sweep; then `report.md` (the
//! method-by-case table, the transfer table and the paper's claims with verdicts computed
//! from the numbers), `summary.csv` (one row per method and case) and SVG plots.
//!
//! **Transfer cases** (`transfer_*`): learn on `wipe_incline_10deg_unknown` (its cell in
//! the first stage), then run one execution starting from what was learned (the saved
//! LWPR model of `ccdmp_lwpr`, the phase table of `phase_ilc`; the other methods learn
//! nothing and start cold) with (a) the setting-point path reversed, (b) the path shifted
//! 2 cm sideways, (c) the period 1.5 times faster, (d) the amplitude 1.5 times larger. The
//! same case is also run cold (`*_cold`, no learned state) for the ratio.
//!
//! Every cell runs under the realistic sensing the scenarios ship with; a third stage
//! repeats every method on every scenario under ideal sensing (`*_ideal` cases), the
//! reference column.

use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::wiping::Method;

use crate::scenario::{self, Override};
use crate::sweep::{self, Cell, CellStatus, Options, Plan, SweepError, Table};

/// The scenario transfer cases learn on.
pub const TRANSFER_SOURCE: &str = "wipe_incline_10deg_unknown";

pub use crate::report_text::IDEAL_SUFFIX;

/// One transfer case: its name and the overrides that change the task `w` (the source
/// scenario's `[wiping]` table).
fn transfer_cases(w: &scenario::WipingConfig) -> Vec<(&'static str, Vec<Override>)> {
    let arr = |a: [f64; 2]| toml::Value::Array(a.iter().map(|&v| toml::Value::Float(v)).collect());
    let (s, e) = (w.path_start_m, w.path_end_m);
    vec![
        (
            "transfer_reversed",
            vec![
                ("wiping.path_start_m".into(), arr(e)),
                ("wiping.path_end_m".into(), arr(s)),
            ],
        ),
        (
            "transfer_shifted",
            vec![
                ("wiping.path_start_m".into(), arr([s[0], s[1] + 0.02])),
                ("wiping.path_end_m".into(), arr([e[0], e[1] + 0.02])),
            ],
        ),
        (
            "transfer_faster",
            vec![(
                "wiping.period_s".into(),
                toml::Value::Float(w.period_s / 1.5),
            )],
        ),
        (
            "transfer_larger",
            vec![(
                "wiping.amplitude_m".into(),
                toml::Value::Float(w.amplitude_m * 1.5),
            )],
        ),
    ]
}

/// The shipped wiping scenarios (`scenarios/wipe_*.toml`), sorted.
pub fn shipped_wiping_scenarios() -> Result<Vec<(String, PathBuf)>, SweepError> {
    let dir = scenario::project_root().join("scenarios");
    let mut v: Vec<(String, PathBuf)> = std::fs::read_dir(&dir)
        .map_err(|e| SweepError::io(&dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let name = p.file_stem()?.to_str()?.to_string();
            (name.starts_with("wipe_") && p.extension()? == "toml").then_some((name, p))
        })
        .collect();
    v.sort();
    Ok(v)
}

fn cell(index: usize, method: Method, case: &str, scenario: &str, file: &Path) -> Cell {
    Cell {
        index,
        id: format!("{method}__{case}"),
        scenario: scenario.to_string(),
        file: file.to_path_buf(),
        params: vec![
            ("method".into(), method.to_string()),
            ("case".into(), case.to_string()),
        ],
        overrides: vec![(
            "wiping.method".into(),
            toml::Value::String(method.to_string()),
        )],
    }
}

/// Stage 1: every method on every shipped wiping scenario; with `ideal`, the same under
/// ideal sensing (cases `NAME_ideal`, stage 3).
pub fn scenario_plan(scenarios: &[(String, PathBuf)], ideal: bool) -> Plan {
    let mut cells = Vec::new();
    for (name, file) in scenarios {
        for m in Method::ALL {
            let case = if ideal {
                format!("{name}{IDEAL_SUFFIX}")
            } else {
                name.clone()
            };
            let mut c = cell(cells.len(), m, &case, name, file);
            if ideal {
                c.overrides
                    .push(("sensing.preset".into(), toml::Value::String("ideal".into())));
            }
            cells.push(c);
        }
    }
    Plan {
        name: if ideal { "report-ideal" } else { "report" }.into(),
        description: "every wiping method on every shipped wiping scenario".into(),
        param_columns: vec!["method".into(), "case".into()],
        cells,
    }
}

/// Stage 2: the transfer cases, warm (from stage 1's learned state) and cold, of the
/// source scenario `source` whose `[wiping]` table is `w`.
pub fn transfer_plan(source: &Path, w: &scenario::WipingConfig, cells_dir: &Path) -> Plan {
    let mut cells = Vec::new();
    for (case, overrides) in transfer_cases(w) {
        for m in Method::ALL {
            for warm in [true, false] {
                let name = if warm {
                    case.to_string()
                } else {
                    format!("{case}_cold")
                };
                let mut c = cell(cells.len(), m, &name, TRANSFER_SOURCE, source);
                c.overrides.extend(overrides.iter().cloned());
                c.overrides
                    .push(("wiping.executions".into(), toml::Value::Integer(1)));
                let model = cells_dir
                    .join(format!("{m}__{TRANSFER_SOURCE}"))
                    .join("coupling_model.json");
                if warm && matches!(m, Method::CcdmpLwpr | Method::PhaseIlc) {
                    c.overrides.push((
                        "wiping.coupling_model_in".into(),
                        toml::Value::String(model.to_string_lossy().into_owned()),
                    ));
                }
                cells.push(c);
            }
        }
    }
    Plan {
        name: "report-transfer".into(),
        description: "transfer cases".into(),
        param_columns: vec!["method".into(), "case".into()],
        cells,
    }
}

/// What the report did.
pub struct Outcome {
    /// `report.md`.
    pub markdown: String,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Cells that could not run (status `error`): id and reason.
    pub failed: Vec<(String, String)>,
    /// Wall-clock time (s).
    pub wall_s: f64,
}

/// Runs the report into `out`, with `base` (command-line `--set`s) applied to every cell.
pub fn run(
    out: &Path,
    force: bool,
    jobs: Option<usize>,
    base: &[scenario::Override],
) -> Result<Outcome, SweepError> {
    let start = Instant::now();
    let scenarios = shipped_wiping_scenarios()?;
    let source = scenarios
        .iter()
        .find(|(n, _)| n == TRANSFER_SOURCE)
        .map(|(_, f)| f.clone())
        .ok_or_else(|| SweepError::Io {
            path: scenario::project_root().join("scenarios"),
            message: format!("the transfer source scenario {TRANSFER_SOURCE} is missing"),
        })?;
    let (out, _lock) =
        crate::output::folder::claim(out, "report", crate::output::folder::Replace::forced(force))?;
    let out = out.as_path();
    let mut opts = Options::new(out.join("stage-scenarios"));
    // The report holds its folder; its stages are its own.
    opts.replace = crate::output::folder::Replace::Any;
    opts.force = force;
    opts.jobs = jobs;
    opts.progress = true;
    let source_wiping = scenario::load_with_overrides(&source, base)
        .map_err(|e| SweepError::Io {
            path: source.clone(),
            message: e.to_string(),
        })?
        .scenario
        .wiping()
        .cloned()
        .ok_or_else(|| SweepError::Io {
            path: source.clone(),
            message: "the transfer source is not a wiping scenario".into(),
        })?;
    let first = sweep::run(
        &scenario_plan(&scenarios, false).with_base_overrides(base),
        &opts,
    )?;
    let cells_dir = opts.out.join("cells");
    opts.out = out.join("stage-transfer");
    let second = sweep::run(
        &transfer_plan(&source, &source_wiping, &cells_dir).with_base_overrides(base),
        &opts,
    )?;
    opts.out = out.join("stage-ideal");
    let third = sweep::run(
        &scenario_plan(&scenarios, true).with_base_overrides(base),
        &opts,
    )?;
    let table = joined(&[&first.table, &second.table, &third.table]);
    let summary = out.join("summary.csv");
    table.write_atomic(&summary)?;
    let markdown = crate::report_text::markdown(&table, start.elapsed().as_secs_f64());
    let md = out.join("report.md");
    sweep::table::write_atomic(&md, markdown.as_bytes())?;
    let svg = out.join("converged_rmse.svg");
    crate::report_text::plot(&table, "converged_rmse", &svg)?;
    // Cells that could not run at all; a run stopped early (`failed`, e.g. on the force
    // limit) is a result of its method and reported in the tables.
    let failed = (0..table.rows.len())
        .filter(|&r| table.status(r) == CellStatus::Error)
        .map(|r| {
            let id = format!(
                "{}__{}",
                table.get(r, "method").unwrap_or(""),
                table.get(r, "case").unwrap_or("")
            );
            (id, table.get(r, "error").unwrap_or("").to_string())
        })
        .collect();
    Ok(Outcome {
        markdown,
        files: vec![summary, md, svg],
        failed,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The two stages' summaries as one table: `method`, `case`, `scenario`, then the
/// runner's summary columns and the status.
fn joined(tables: &[&Table]) -> Table {
    let skip = ["cell_index", "cell", "method", "case", "scenario"];
    let mut header: Vec<String> = vec!["method".into(), "case".into(), "scenario".into()];
    header.extend(
        tables[0]
            .header
            .iter()
            .filter(|h| !skip.contains(&h.as_str()))
            .cloned(),
    );
    let mut rows = Vec::new();
    for t in tables {
        for r in 0..t.rows.len() {
            rows.push(
                header
                    .iter()
                    .map(|h| t.get(r, h).unwrap_or("").to_string())
                    .collect(),
            );
        }
    }
    Table { header, rows }
}
