//! `bench report`: every wiping method on every shipped wiping scenario and on the transfer
//! cases, in parallel, reusing finished cells like a sweep; then `report.md` (the
//! method-by-case table, the transfer table and the paper's claims with verdicts computed
//! from the numbers), `summary.csv` (one row per method and case) and SVG plots.
//!
//! **Transfer cases** (`transfer_*`): learn on a source scenario (its cell in the first
//! stage), then run one execution starting from what was learned (the saved LWPR model of
//! the LWPR methods, the phase table of `phase_ilc`; the other methods learn nothing and
//! start cold) on a changed task. On `wipe_incline_10deg_unknown`: (a) the setting-point
//! path reversed, (b) shifted 2 cm sideways (along the incline's level lines, so its height
//! profile is unchanged), (c) shifted 2 cm along the slope (into heights never visited),
//! (d) the period 1.5 times faster, (e) the amplitude 1.5 times larger. On
//! `wipe_dome_unknown`, a surface that varies in both directions: (f) the path shifted 2 cm
//! sideways, (g) 2 cm along it, (h) reversed. The same case is also run cold (`*_cold`, no
//! learned state) for the ratio.
//!
//! Every method runs with its tuned configuration (`scenarios/tuned/METHOD.toml`, written
//! by `cargo xtask tune`), then the command line's `--set`s, then the case's own fields.
//!
//! Every cell runs under the realistic sensing the scenarios ship with; a third stage
//! repeats every method on every scenario under ideal sensing (`*_ideal` cases), the
//! reference column.

use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::wiping::Method;

use crate::scenario::{self, Override};
use crate::sweep::{self, Cell, CellStatus, Options, Plan, SweepError, Table};

/// The scenarios transfer cases learn on.
pub const TRANSFER_SOURCES: [&str; 2] = ["wipe_incline_10deg_unknown", "wipe_dome_unknown"];

pub use crate::report_text::IDEAL_SUFFIX;

/// The transfer cases of the source scenario `source` whose `[wiping]` table is `w`: each
/// case's name and the overrides that change the task.
fn transfer_cases(source: &str, w: &scenario::WipingConfig) -> Vec<(String, Vec<Override>)> {
    let arr = |a: [f64; 2]| toml::Value::Array(a.iter().map(|&v| toml::Value::Float(v)).collect());
    let (s, e) = (w.path_start_m, w.path_end_m);
    let path = |name: &str, start: [f64; 2], end: [f64; 2]| {
        (
            name.to_string(),
            vec![
                ("wiping.path_start_m".into(), arr(start)),
                ("wiping.path_end_m".into(), arr(end)),
            ],
        )
    };
    let reversed = |name: &str| path(name, e, s);
    let sideways = |name: &str| path(name, [s[0], s[1] + 0.02], [e[0], e[1] + 0.02]);
    if source == TRANSFER_SOURCES[1] {
        return vec![
            sideways("transfer_dome_shifted"),
            path(
                "transfer_dome_shifted_along",
                [s[0] + 0.02, s[1]],
                [e[0] + 0.02, e[1]],
            ),
            reversed("transfer_dome_reversed"),
        ];
    }
    vec![
        reversed("transfer_reversed"),
        sideways("transfer_shifted"),
        path(
            "transfer_shifted_along",
            [s[0] - 0.02, s[1]],
            [e[0] - 0.02, e[1]],
        ),
        (
            "transfer_faster".into(),
            vec![(
                "wiping.period_s".into(),
                toml::Value::Float(w.period_s / 1.5),
            )],
        ),
        (
            "transfer_larger".into(),
            vec![(
                "wiping.amplitude_m".into(),
                toml::Value::Float(w.amplitude_m * 1.5),
            )],
        ),
    ]
}

/// Every method's tuned configuration.
pub fn method_overrides() -> Result<Vec<(Method, Vec<Override>)>, SweepError> {
    Method::ALL
        .iter()
        .map(|&m| Ok((m, crate::tune::tuned_overrides(m)?)))
        .collect()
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

/// A cell of `method` whose tuned configuration is `tuned`: the tuned fields the scenario
/// file does not set, then the command line's `base`, then the method.
fn cell(
    index: usize,
    (method, tuned, base): (Method, &[Override], &[Override]),
    case: &str,
    scenario: &str,
    file: &Path,
) -> Result<Cell, SweepError> {
    let mut overrides = crate::tune::under_file(tuned, file)?;
    overrides.extend(base.iter().cloned());
    overrides.push((
        "wiping.method".into(),
        toml::Value::String(method.to_string()),
    ));
    Ok(Cell {
        index,
        id: format!("{method}__{case}"),
        scenario: scenario.to_string(),
        file: file.to_path_buf(),
        params: vec![
            ("method".into(), method.to_string()),
            ("case".into(), case.to_string()),
        ],
        overrides,
    })
}

/// Stage 1: every method (with its tuned configuration from `methods`, then `base`) on
/// every shipped wiping scenario; with `ideal`, the same under ideal sensing (cases
/// `NAME_ideal`, stage 3).
pub fn scenario_plan(
    scenarios: &[(String, PathBuf)],
    (methods, base): (&[(Method, Vec<Override>)], &[Override]),
    ideal: bool,
) -> Result<Plan, SweepError> {
    let mut cells = Vec::new();
    for (name, file) in scenarios {
        for (m, first) in methods {
            let case = if ideal {
                format!("{name}{IDEAL_SUFFIX}")
            } else {
                name.clone()
            };
            let mut c = cell(cells.len(), (*m, first, base), &case, name, file)?;
            if ideal {
                c.overrides
                    .push(("sensing.preset".into(), toml::Value::String("ideal".into())));
            }
            cells.push(c);
        }
    }
    Ok(Plan {
        name: if ideal { "report-ideal" } else { "report" }.into(),
        description: "every wiping method on every shipped wiping scenario".into(),
        param_columns: vec!["method".into(), "case".into()],
        cells,
    })
}

/// Stage 2: the transfer cases, warm (from stage 1's learned state in `cells_dir`) and
/// cold, of each source `(name, file, [wiping] table)`.
pub fn transfer_plan(
    sources: &[(String, PathBuf, scenario::WipingConfig)],
    (methods, base): (&[(Method, Vec<Override>)], &[Override]),
    cells_dir: &Path,
) -> Result<Plan, SweepError> {
    let mut cells = Vec::new();
    for (source, file, w) in sources {
        for (case, overrides) in transfer_cases(source, w) {
            for (m, first) in methods {
                for warm in [true, false] {
                    let name = if warm {
                        case.clone()
                    } else {
                        format!("{case}_cold")
                    };
                    let mut c = cell(cells.len(), (*m, first, base), &name, source, file)?;
                    c.overrides.extend(overrides.iter().cloned());
                    c.overrides
                        .push(("wiping.executions".into(), toml::Value::Integer(1)));
                    let model = cells_dir
                        .join(format!("{m}__{source}"))
                        .join("coupling_model.json");
                    if warm && m.learns() {
                        c.overrides.push((
                            "wiping.coupling_model_in".into(),
                            toml::Value::String(model.to_string_lossy().into_owned()),
                        ));
                    }
                    cells.push(c);
                }
            }
        }
    }
    Ok(Plan {
        name: "report-transfer".into(),
        description: "transfer cases".into(),
        param_columns: vec!["method".into(), "case".into()],
        cells,
    })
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
    let mut sources = Vec::new();
    for name in TRANSFER_SOURCES {
        let file = scenarios
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, f)| f.clone())
            .ok_or_else(|| SweepError::Io {
                path: scenario::project_root().join("scenarios"),
                message: format!("the transfer source scenario {name} is missing"),
            })?;
        let w = scenario::load_with_overrides(&file, base)?
            .scenario
            .wiping()
            .cloned()
            .ok_or_else(|| SweepError::Io {
                path: file.clone(),
                message: "a transfer source must be a wiping scenario".into(),
            })?;
        sources.push((name.to_string(), file, w));
    }
    let methods = method_overrides()?;
    let (out, _lock) =
        crate::output::folder::claim(out, "report", crate::output::folder::Replace::forced(force))?;
    let out = out.as_path();
    let mut opts = Options::new(out.join("stage-scenarios"));
    // The report holds its folder; its stages are its own.
    opts.replace = crate::output::folder::Replace::Any;
    opts.force = force;
    opts.jobs = jobs;
    opts.progress = true;
    let first = sweep::run(&scenario_plan(&scenarios, (&methods, base), false)?, &opts)?;
    let cells_dir = opts.out.join("cells");
    opts.out = out.join("stage-transfer");
    let second = sweep::run(
        &transfer_plan(&sources, (&methods, base), &cells_dir)?,
        &opts,
    )?;
    opts.out = out.join("stage-ideal");
    let third = sweep::run(&scenario_plan(&scenarios, (&methods, base), true)?, &opts)?;
    let table = joined(&[&first.table, &second.table, &third.table]);
    let summary = out.join("summary.csv");
    table.write_atomic(&summary)?;
    let tuned = Method::ALL
        .iter()
        .map(|&m| Ok((m, crate::tune::load_tuned(m)?)))
        .collect::<Result<Vec<_>, SweepError>>()?;
    let markdown = crate::report_text::markdown(&table, &tuned, start.elapsed().as_secs_f64());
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
