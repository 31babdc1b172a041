//! `bench report`: every wiping method on every shipped wiping scenario and on the transfer
//! cases, over seeds, in stages that run as sweeps (each resumes, reuses finished cells and
//! shards like any sweep); then `report.md` (the method-by-case table with 95 % bootstrap
//! intervals, the transfer table, the paper's claims with paired verdicts, the stress
//! tables), `summary.csv` (one row per method, case and seed), `aggregate.csv` (one row per
//! method and case) and an SVG plot.
//!
//! **Seeds.** Every case runs `seeds` times (default [`DEFAULT_SEEDS`]); seed K is the
//! sensing seed K and the world drawn from `[randomize] preset = "standard"` with seed K
//! (see [`scenario::randomize`]): the surface's pose, friction, pad, start posture, the
//! simulated arm against the controller's model, joint friction, the tracker's calibration
//! and occlusions, the believed pose of an unknown surface, and each execution's phase of a
//! moving surface's motion.
//!
//! **Stages.** (1) `stage-scenarios`: every method on every shipped wiping scenario. (2)
//! `stage-transfer`: learn on a source scenario (its stage-1 cell of the same seed), then
//! run one execution starting from what was learned (the saved LWPR model of the LWPR
//! methods, the phase table of `phase_ilc`; the other methods learn nothing and start
//! cold) on a changed task. On `wipe_incline_10deg_unknown`: (a) the setting-point path
//! reversed, (b) shifted 2 cm sideways (along the incline's level lines, so its height
//! profile is unchanged), (c) shifted 2 cm along the slope (into heights never visited),
//! (d) the period 1.5 times faster, (e) the amplitude 1.5 times larger. On
//! `wipe_dome_unknown`, a surface that varies in both directions: (f) the path shifted 2 cm
//! sideways, (g) 2 cm along it, (h) reversed. The same case is also run cold (`*_cold`, no
//! learned state) for the ratio. (3) `stage-ideal`: the [`MAIN`] cases under ideal sensing
//! in the exact, nominal world (`*_ideal`, one run: nothing in it is random), the reference
//! column. (4-6) The stress stages on the [`MAIN`] cases, over the same seeds and worlds
//! ([`STRESSES`]): `*_physics` (MuJoCo's default frictional impedance at 10 kHz physics
//! under the 1 kHz controller, where it has converged), `*_sensing` (the tracker's bias and
//! occlusions at the top of their ranges and five times the wrist's drift), `*_robot` (the
//! model mismatch and joint friction at the top of their ranges).
//!
//! **Shards.** `--shard I/N` runs the seeds K with K mod N = I of every stage (a shard
//! holds a transfer case's source cell), into the same folder; the report run unsharded
//! afterwards finds every cell finished and writes the files (the README's Slurm path).
//!
//! Every method runs with its tuned configuration (`scenarios/tuned/METHOD.toml`, written
//! by `cargo xtask tune`), then the command line's `--set`s, then the case's own fields.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::wiping::Method;

use crate::sweep::{self, Cell, CellStatus, Plan, Shard, StudyError, Table};
use scenario::{self, Override};

/// The scenarios transfer cases learn on.
pub const TRANSFER_SOURCES: [&str; 2] = ["wipe_incline_10deg_unknown", "wipe_dome_unknown"];

/// Seeds per case unless `--seeds` says otherwise.
pub const DEFAULT_SEEDS: usize = 10;

pub use crate::report_text::{Stress, IDEAL_SUFFIX, MAIN, STRESSES};

/// How the report runs.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Seeds per case.
    pub seeds: usize,
    /// Only this shard's seeds (no files but the cells: the unsharded run writes them).
    pub shard: Option<Shard>,
    /// Redo finished cells.
    pub force: bool,
    /// Worker threads.
    pub jobs: Option<usize>,
    /// The command line's `--set`s, applied to every cell.
    pub base: Vec<Override>,
    /// Only these shipped scenarios (`--scenarios`; the transfer, ideal and stress stages
    /// keep those of theirs that are among them); `None`: all.
    pub scenarios: Option<Vec<String>>,
    /// Only these methods (`--methods`); `None`: all.
    pub methods: Option<Vec<Method>>,
    /// Folders of outside methods' runs (`--with`: `summary.csv` as the Python package's
    /// `evaluate` writes it, one row per method, case and seed), judged beside the
    /// methods, paired by seed ([`crate::report_text::outside_section`]).
    pub outside: Vec<PathBuf>,
    /// Cells (by id, `METHOD__CASE__sK`) that keep their full records (`--keep-records`):
    /// the time series, the plot and the render frames the other cells do not write.
    pub keep_records: Vec<String>,
}

impl Settings {
    /// Refuses settings the report cannot run before anything is written: no seeds, or a
    /// `--set` that some shipped wiping scenario would reject.
    pub fn check(&self) -> Result<(), StudyError> {
        if self.seeds == 0 {
            return Err(StudyError::Argument("--seeds must be at least 1".into()));
        }
        if !self.base.is_empty() {
            for (_, file) in shipped_wiping_scenarios()? {
                scenario::load_with_overrides(&file, &self.base)?;
            }
        }
        for dir in &self.outside {
            outside_rows(dir)?;
        }
        Ok(())
    }
}

/// The columns an outside method's `summary.csv` must hold.
const OUTSIDE_KEYS: [&str; 4] = ["method", "case", "seed", "converged_rmse"];

/// The rows of the outside runs in `dir` (`dir/summary.csv`), with a `status` (`failed`
/// where `stopped_reason` names a stop, its reason as the `error`), or an error naming the
/// file and what it lacks. A built-in method's name is refused: the report's own cells
/// hold it.
pub fn outside_rows(dir: &Path) -> Result<Table, StudyError> {
    let file = dir.join("summary.csv");
    let mut t = Table::read(&file)?;
    if let Some(missing) = OUTSIDE_KEYS.iter().find(|k| t.column(k).is_none()) {
        return Err(StudyError::spec(
            &file,
            format!(
                "an outside method's summary needs a `{missing}` column (as `evaluate` writes it)"
            ),
        ));
    }
    for r in 0..t.rows.len() {
        let name = t.get(r, "method").unwrap_or("");
        if Method::ALL.iter().any(|m| m.name() == name) {
            return Err(StudyError::spec(
                &file,
                format!(
                    "row {}: `{name}` is a method of the report; name the outside method otherwise",
                    r + 2
                ),
            ));
        }
    }
    let stopped = t.column("stopped_reason");
    t.header.push("status".into());
    t.header.push("error".into());
    for row in &mut t.rows {
        let reason = stopped
            .and_then(|c| row.get(c))
            .cloned()
            .unwrap_or_default();
        let status = if reason.is_empty() {
            CellStatus::Ok
        } else {
            CellStatus::Failed
        };
        row.push(status.as_str().into());
        row.push(reason);
    }
    Ok(t)
}

/// The overrides of seed `seed`: its sensing seed and its standard randomised world.
fn seeded(seed: usize) -> Vec<Override> {
    vec![
        ("sensing.seed".into(), toml::Value::Integer(seed as i64)),
        (
            "randomize.preset".into(),
            toml::Value::String("standard".into()),
        ),
    ]
}

/// The overrides of a stress stage.
pub fn stress_overrides(stress: &Stress) -> Vec<Override> {
    stress
        .sets
        .iter()
        .map(|s| scenario::parse_set(s).expect("the stress stages' overrides are TOML"))
        .collect()
}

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
pub fn method_overrides() -> Result<Vec<(Method, Vec<Override>)>, StudyError> {
    crate::tune::every_tuned_overrides()
}

/// The shipped wiping scenarios (`scenarios/wipe_*.toml`), sorted.
pub fn shipped_wiping_scenarios() -> Result<Vec<(String, PathBuf)>, StudyError> {
    shipped_scenarios("wipe_")
}

/// The shipped scenarios whose names start with `prefix`, sorted.
pub fn shipped_scenarios(prefix: &str) -> Result<Vec<(String, PathBuf)>, StudyError> {
    let dir = scenario::project_root().join("scenarios");
    let mut v: Vec<(String, PathBuf)> = std::fs::read_dir(&dir)
        .map_err(|e| StudyError::io(&dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let name = p.file_stem()?.to_str()?.to_string();
            (name.starts_with(prefix) && p.extension()? == "toml").then_some((name, p))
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
    (case, seed): (&str, Option<usize>),
    scenario: &str,
    file: &Path,
) -> Result<Cell, StudyError> {
    let mut overrides = crate::tune::under_file(tuned, file)?;
    overrides.extend(base.iter().cloned());
    overrides.push((
        "wiping.method".into(),
        toml::Value::String(method.to_string()),
    ));
    if let Some(k) = seed {
        overrides.extend(seeded(k));
    }
    let k = seed.unwrap_or(1);
    Ok(Cell {
        index,
        id: format!("{method}__{case}__s{k}"),
        scenario: scenario.to_string(),
        file: file.to_path_buf(),
        params: vec![
            ("method".into(), method.to_string()),
            ("case".into(), case.to_string()),
            ("seed".into(), k.to_string()),
        ],
        overrides,
    })
}

/// The scenario file and overrides of the report's cell of `method` on the shipped
/// scenario `scenario`, seed `seed`, under `stress` (a stress stage's) or none: what
/// `cargo xtask bench` profiles as a report cell.
pub fn cell_inputs(
    method: Method,
    scenario: &str,
    seed: usize,
    stress: Option<&Stress>,
) -> Result<(PathBuf, Vec<Override>), StudyError> {
    let file = scenario::resolve(scenario);
    let tuned = crate::tune::tuned_overrides(method)?;
    let mut c = cell(
        0,
        (method, &tuned, &[]),
        (scenario, Some(seed)),
        scenario,
        &file,
    )?;
    if let Some(stress) = stress {
        c.overrides.extend(stress_overrides(stress));
    }
    Ok((file, c.overrides))
}

/// The plan of one stage.
fn plan(name: &str, description: &str, cells: Vec<Cell>) -> Plan {
    Plan {
        name: name.into(),
        description: description.into(),
        param_columns: vec!["method".into(), "case".into(), "seed".into()],
        cells,
        shard_by: Some("seed".into()),
    }
}

/// Stage 1: every method (with its tuned configuration from `methods`, then `base`) on
/// every scenario of `scenarios`, seeds `1..=seeds`.
pub fn scenario_plan(
    scenarios: &[(String, PathBuf)],
    (methods, base): (&[(Method, Vec<Override>)], &[Override]),
    seeds: usize,
) -> Result<Plan, StudyError> {
    let mut cells = Vec::new();
    for (name, file) in scenarios {
        for (m, first) in methods {
            for k in 1..=seeds {
                let c = cell(cells.len(), (*m, first, base), (name, Some(k)), name, file)?;
                cells.push(c);
            }
        }
    }
    Ok(plan(
        "report",
        "every wiping method on every shipped wiping scenario, over seeds",
        cells,
    ))
}

/// Stage 3: the main cases under ideal sensing in the nominal world (one run each: nothing
/// in it is random).
pub fn ideal_plan(
    scenarios: &[(String, PathBuf)],
    (methods, base): (&[(Method, Vec<Override>)], &[Override]),
) -> Result<Plan, StudyError> {
    let mut cells = Vec::new();
    for (name, file) in scenarios.iter().filter(|(n, _)| MAIN.contains(&n.as_str())) {
        for (m, first) in methods {
            let case = format!("{name}{IDEAL_SUFFIX}");
            let mut c = cell(cells.len(), (*m, first, base), (&case, None), name, file)?;
            c.overrides
                .push(("sensing.preset".into(), toml::Value::String("ideal".into())));
            cells.push(c);
        }
    }
    Ok(plan(
        "report-ideal",
        "the main cases under ideal sensing, nominal world",
        cells,
    ))
}

/// A stress stage: the main cases over seeds with the stress's overrides.
pub fn stress_plan(
    scenarios: &[(String, PathBuf)],
    (methods, base): (&[(Method, Vec<Override>)], &[Override]),
    seeds: usize,
    stress: &Stress,
) -> Result<Plan, StudyError> {
    let mut cells = Vec::new();
    let extra = stress_overrides(stress);
    for (name, file) in scenarios.iter().filter(|(n, _)| MAIN.contains(&n.as_str())) {
        for (m, first) in methods {
            for k in 1..=seeds {
                let case = format!("{name}{}", stress.suffix);
                let mut c = cell(cells.len(), (*m, first, base), (&case, Some(k)), name, file)?;
                c.overrides.extend(extra.iter().cloned());
                cells.push(c);
            }
        }
    }
    Ok(plan(
        &format!("report-stress{}", stress.suffix.replace('_', "-")),
        stress.what,
        cells,
    ))
}

/// Stage 2: the transfer cases, warm (from stage 1's learned state in `cells_dir`) and
/// cold, of each source `(name, file, [wiping] table)`.
pub fn transfer_plan(
    sources: &[(String, PathBuf, scenario::WipingConfig)],
    (methods, base): (&[(Method, Vec<Override>)], &[Override]),
    cells_dir: &Path,
    seeds: usize,
) -> Result<Plan, StudyError> {
    let mut cells = Vec::new();
    for (source, file, w) in sources {
        for (case, overrides) in transfer_cases(source, w) {
            for (m, first) in methods {
                for (k, warm) in (1..=seeds).flat_map(|k| [(k, true), (k, false)]) {
                    let name = if warm {
                        case.clone()
                    } else {
                        format!("{case}_cold")
                    };
                    let mut c = cell(
                        cells.len(),
                        (*m, first, base),
                        (&name, Some(k)),
                        source,
                        file,
                    )?;
                    c.overrides.extend(overrides.iter().cloned());
                    c.overrides
                        .push(("wiping.executions".into(), toml::Value::Integer(1)));
                    let model = cells_dir
                        .join(format!("{m}__{source}__s{k}"))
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
    Ok(plan("report-transfer", "transfer cases, over seeds", cells))
}

/// What the report did.
pub struct ReportRun {
    /// `report.md` (empty for a shard).
    pub markdown: String,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Cells that could not run (status `error`): id and reason.
    pub failed: Vec<(String, String)>,
    /// Wall-clock time (s).
    pub wall_s: f64,
}

pub use crate::report_text::StageTime;

/// The transfer sources: name, file and `[wiping]` table.
fn transfer_sources(
    scenarios: &[(String, PathBuf)],
    base: &[Override],
) -> Result<Vec<(String, PathBuf, scenario::WipingConfig)>, StudyError> {
    let mut sources = Vec::new();
    for name in TRANSFER_SOURCES {
        let Some(file) = scenarios
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, f)| f.clone())
        else {
            continue;
        };
        let w = scenario::load_with_overrides(&file, base)?
            .scenario
            .wiping()
            .cloned()
            .ok_or_else(|| {
                StudyError::spec(&file, "a transfer source must be a wiping scenario")
            })?;
        sources.push((name.to_string(), file, w));
    }
    Ok(sources)
}

/// The shipped wiping scenarios, or those of them named in `only` (`--scenarios`).
/// The shipped wiping and hand-over scenarios the report runs (`--scenarios`: only those).
type Selected = (Vec<(String, PathBuf)>, Vec<(String, PathBuf)>);

fn selected_scenarios(only: Option<&[String]>) -> Result<Selected, StudyError> {
    let mut scenarios = shipped_wiping_scenarios()?;
    let mut handover = shipped_scenarios("handover_")?;
    if let Some(only) = only {
        if let Some(unknown) = only
            .iter()
            .find(|n| !scenarios.iter().chain(&handover).any(|(s, _)| s == *n))
        {
            return Err(StudyError::Argument(format!(
                "--scenarios: `{unknown}` is not a shipped wiping or hand-over scenario (scenarios/wipe_*.toml, scenarios/handover_*.toml)"
            )));
        }
        scenarios.retain(|(n, _)| only.contains(n));
        handover.retain(|(n, _)| only.contains(n));
    }
    Ok((scenarios, handover))
}

/// The hand-over stage: every hand-over method on every hand-over scenario, seeds
/// `1..=seeds` (each a sensing seed and a standard randomised world, as every stage's), at
/// each method's tuned settings (`tuned`, from `scenarios/tuned/handover/`: none where a
/// method has no tuned file), `base` (the `--set`s) over them.
pub fn handover_plan(
    scenarios: &[(String, PathBuf)],
    tuned: &[(controllers::handover::HandoverMethod, Vec<Override>)],
    base: &[Override],
    seeds: usize,
) -> Result<Plan, StudyError> {
    let mut cells = Vec::new();
    for (name, file) in scenarios {
        for m in controllers::handover::HandoverMethod::ALL {
            // As `--tuned` applies them: not over what the scenario file sets itself.
            let of_method = tuned
                .iter()
                .find(|(t, _)| *t == m)
                .map(|(_, o)| o.as_slice())
                .unwrap_or_default();
            let under = crate::tune::under_file(of_method, file)?;
            for k in 1..=seeds {
                let mut overrides = under.clone();
                overrides.extend_from_slice(base);
                overrides.push((
                    "handover.method".into(),
                    toml::Value::String(m.name().into()),
                ));
                overrides.extend(seeded(k));
                cells.push(Cell {
                    index: cells.len(),
                    id: format!("{}__{name}__s{k}", m.name()),
                    scenario: name.clone(),
                    file: file.clone(),
                    params: vec![
                        ("method".into(), m.name().into()),
                        ("case".into(), name.clone()),
                        ("seed".into(), k.to_string()),
                    ],
                    overrides,
                });
            }
        }
    }
    Ok(plan(
        "report-handover",
        "every hand-over method on every hand-over scenario, over seeds",
        cells,
    ))
}

/// Runs the report into `out` as `settings` say.
pub fn run(out: &Path, settings: &Settings) -> Result<ReportRun, StudyError> {
    let start = Instant::now();
    // Everything the report reads is read, and its arguments checked, before its folder
    // is claimed.
    settings.check()?;
    let (scenarios, handover) = selected_scenarios(settings.scenarios.as_deref())?;
    let sources = transfer_sources(&scenarios, &settings.base)?;
    let mut methods = method_overrides()?;
    let mut two_arm = crate::tune::every_tuned_overrides_of(crate::tune::TaskClass::TwoArm)?;
    if let Some(only) = &settings.methods {
        methods.retain(|(m, _)| only.contains(m));
        two_arm.retain(|(m, _)| only.contains(m));
    }
    let handover_tuned = controllers::handover::HandoverMethod::ALL
        .into_iter()
        .map(|m| Ok((m, crate::tune_handover::tuned_overrides(m)?)))
        .collect::<Result<Vec<_>, StudyError>>()?;
    let report = Report {
        settings,
        scenarios,
        sources,
        methods,
        two_arm,
        handover,
        handover_tuned,
        start,
    };
    report.check_kept(out)?;
    let how = crate::study::How {
        replace: harness::output::folder::Replace::forced(settings.force),
        shard: settings.shard,
        force: settings.force,
        jobs: settings.jobs,
        progress: true,
        // 10 seeds of every cell's time series would fill tens of gigabytes, and its plot
        // and frames 4 GB: the cells keep what the tables and the transfer stage read.
        timeseries: false,
        keep_records: settings.keep_records.clone(),
    };
    crate::study::conduct(&report, out, &how)
}

/// The report as a study: its stages over seeds, then its tables, text and figure.
struct Report<'a> {
    settings: &'a Settings,
    scenarios: Vec<(String, PathBuf)>,
    sources: Vec<(String, PathBuf, scenario::WipingConfig)>,
    methods: Vec<(Method, Vec<Override>)>,
    /// Every method's tuned configuration for the two-arm task (its own tuning set).
    two_arm: Vec<(Method, Vec<Override>)>,
    /// The hand-over scenarios.
    handover: Vec<(String, PathBuf)>,
    /// Each hand-over method's tuned settings (`scenarios/tuned/handover/`).
    handover_tuned: Vec<(controllers::handover::HandoverMethod, Vec<Override>)>,
    start: Instant,
}

impl crate::study::Study for Report<'_> {
    type Outcome = ReportRun;
    const KIND: &'static str = "report";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<ReportRun, StudyError> {
        let mut tables = Vec::new();
        let mut times: Vec<StageTime> = Vec::new();
        let mut crossover = None;
        for (folder, plan) in self.plans(out)? {
            let r = sweeps.run(&folder, &plan)?;
            times.push(StageTime {
                name: plan.name.clone(),
                cells: r.cells,
                ran: r.ran,
                wall_s: r.wall_s,
            });
            // The crossover's ribs are its own section's, not cases of the tables.
            if folder == CROSSOVER_STAGE {
                crossover = Some(r.table);
            } else {
                tables.push(r.table);
            }
        }
        for dir in &self.settings.outside {
            tables.push(outside_rows(dir)?);
        }
        let refs: Vec<&Table> = tables.iter().collect();
        let table = joined(&refs);
        if self.settings.shard.is_some() {
            // A shard's cells are in place; the unsharded report writes the files.
            let mut failed = could_not_run(&table);
            failed.extend(crossover.as_ref().map(could_not_run).unwrap_or_default());
            return Ok(ReportRun {
                markdown: String::new(),
                files: Vec::new(),
                failed,
                wall_s: self.start.elapsed().as_secs_f64(),
            });
        }
        let mut run = self.write(out, &table, &times)?;
        if let Some(t) = crossover {
            let points = crate::crossover::points(&t);
            let body = crate::crossover::markdown(&points, self.settings.seeds.max(1));
            let _ = write!(
                run.markdown,
                "\n## Where learning pays: the crossover\n\nThe report's crossover stage (`studies::crossover`, as `cargo xtask crossover` runs it, with this report's seeds and `--set`): {}",
                body.replace("\n## ", "\n### ")
            );
            if !points.is_empty() {
                let svg = out.join("crossover.svg");
                crate::crossover::plot(&points, &svg)?;
                run.files.push(svg);
            }
            let md = out.join("report.md");
            sweep::table::write_atomic(&md, run.markdown.as_bytes())?;
            run.failed.extend(could_not_run(&t));
        }
        Ok(run)
    }
}

/// The folder of the report's crossover stage (`studies::crossover`), run when the report
/// holds the slow ribs it varies.
const CROSSOVER_STAGE: &str = "stage-crossover";
/// The folder of the report's first stage: every method on every case, the cells the
/// transfer stage starts from.
const SCENARIOS_STAGE: &str = "stage-scenarios";
/// The folder of the report's hand-over stage (no `[wiping]` table in its cells).
const HANDOVER_STAGE: &str = "stage-handover";

impl Report<'_> {
    /// The stages' plans in their order, each with its folder under `out`.
    fn plans(&self, out: &Path) -> Result<Vec<(String, Plan)>, StudyError> {
        let (scenarios, seeds) = (&self.scenarios, self.settings.seeds.max(1));
        let methods = (self.methods.as_slice(), self.settings.base.as_slice());
        let cells_dir = out.join(SCENARIOS_STAGE).join("cells");
        // The two-arm task's cases run with the methods' two-arm tuning.
        let mut one_arm = Vec::new();
        let mut two_arm = Vec::new();
        for s in scenarios {
            match crate::tune::TaskClass::of_file(&s.1)? {
                crate::tune::TaskClass::OneArm => one_arm.push(s.clone()),
                crate::tune::TaskClass::TwoArm => two_arm.push(s.clone()),
            }
        }
        let mut main = scenario_plan(&one_arm, methods, seeds)?;
        let held = (self.two_arm.as_slice(), self.settings.base.as_slice());
        for mut c in scenario_plan(&two_arm, held, seeds)?.cells {
            c.index = main.cells.len();
            main.cells.push(c);
        }
        let mut v = vec![
            (SCENARIOS_STAGE.to_string(), main),
            (
                "stage-transfer".to_string(),
                transfer_plan(&self.sources, methods, &cells_dir, seeds)?,
            ),
            ("stage-ideal".to_string(), ideal_plan(scenarios, methods)?),
        ];
        for stress in &STRESSES {
            let folder = format!("stage-stress{}", stress.suffix.replace('_', "-"));
            v.push((folder, stress_plan(scenarios, methods, seeds, stress)?));
        }
        if scenarios
            .iter()
            .any(|(n, _)| n == crate::crossover::SCENARIO)
        {
            let plan = crate::crossover::plan_with(methods.0, methods.1, seeds)?;
            v.push((CROSSOVER_STAGE.to_string(), plan));
        }
        if !self.handover.is_empty() {
            let plan = handover_plan(
                &self.handover,
                &self.handover_tuned,
                &self.settings.base,
                seeds,
            )?;
            v.push((HANDOVER_STAGE.to_string(), plan));
        }
        self.keep_read_models(&mut v);
        Ok(v)
    }

    /// A learner's cell keeps its learned coupling model (`coupling_model.json`, about 18
    /// kB) only where a stage reads it, a transfer source's cell of stage 1, or where
    /// `--keep-records` names the cell: the other cells' models no table reads.
    /// A `--set wiping.save_coupling_model=...` of the user's is kept as given.
    fn keep_read_models(&self, plans: &mut [(String, Plan)]) {
        if self
            .settings
            .base
            .iter()
            .any(|(path, _)| path == "wiping.save_coupling_model")
        {
            return;
        }
        for (folder, plan) in plans.iter_mut() {
            if folder == HANDOVER_STAGE {
                continue; // no `[wiping]` table: nothing learned is saved
            }
            for c in &mut plan.cells {
                let source =
                    folder == SCENARIOS_STAGE && TRANSFER_SOURCES.contains(&c.scenario.as_str());
                if !source && !self.settings.keep_records.contains(&c.id) {
                    c.overrides.push((
                        "wiping.save_coupling_model".into(),
                        toml::Value::Boolean(false),
                    ));
                }
            }
        }
    }

    /// Refuses a `--keep-records` that names no cell of the report, before anything is
    /// written (a misspelt id would otherwise keep nothing, silently).
    fn check_kept(&self, out: &Path) -> Result<(), StudyError> {
        let plans = self.plans(out)?;
        let unknown = self.settings.keep_records.iter().find(|id| {
            !plans
                .iter()
                .any(|(_, p)| p.cells.iter().any(|c| &c.id == *id))
        });
        match unknown {
            Some(id) => Err(StudyError::Argument(format!(
                "--keep-records: `{id}` is no cell of this report (ids are METHOD__CASE__sK, \
                 e.g. ccdmp_lwpr__wipe_flat__s1)"
            ))),
            None => Ok(()),
        }
    }

    /// The report's files from its joined table: `summary.csv`, `aggregate.csv`,
    /// `report.md` and `converged_rmse.svg`.
    fn write(
        &self,
        out: &Path,
        table: &Table,
        times: &[StageTime],
    ) -> Result<ReportRun, StudyError> {
        let summary = out.join("summary.csv");
        table.write_atomic(&summary)?;
        let aggregate = out.join("aggregate.csv");
        crate::report_text::aggregate(table).write_atomic(&aggregate)?;
        let tuned = Method::ALL
            .iter()
            .map(|&m| Ok((m, crate::tune::load_tuned(m)?)))
            .collect::<Result<Vec<_>, StudyError>>()?;
        let run = crate::report_text::RunInfo {
            wall_s: self.start.elapsed().as_secs_f64(),
            seeds: self.settings.seeds.max(1),
            stages: times,
        };
        let mut markdown = crate::report_text::markdown(table, &tuned, &run);
        let cases = crate::report_text::RunsByCase::new(table);
        let two_arm = crate::report_two_arm::section(&cases);
        if !two_arm.is_empty() {
            markdown.push_str(&two_arm);
            let tuned = Method::ALL
                .iter()
                .map(|&m| {
                    let t = crate::tune::load_tuned_of(m, crate::tune::TaskClass::TwoArm)?;
                    Ok((m, t))
                })
                .collect::<Result<Vec<_>, StudyError>>()?;
            markdown.push_str(
                "
### The two-arm tuning (`cargo xtask tune --task two-arm`)
",
            );
            let table = crate::report_text::tuning_table(&tuned, crate::tune::TaskClass::TwoArm);
            markdown.push_str(&table.replacen("\n## Tuning\n\n", "\n", 1));
        }
        markdown.push_str(&crate::report_handover::section(
            &cases,
            &self.handover_tuned,
            &self.settings.base,
        ));
        markdown.push_str(&crate::report_outside::section(&cases));
        let md = out.join("report.md");
        sweep::table::write_atomic(&md, markdown.as_bytes())?;
        let svg = out.join("converged_rmse.svg");
        crate::report_text::plot(table, "converged_rmse", &svg)?;
        Ok(ReportRun {
            markdown,
            files: vec![summary, aggregate, md, svg],
            failed: could_not_run(table),
            wall_s: self.start.elapsed().as_secs_f64(),
        })
    }
}

/// Cells that could not run at all (status `error`): id and reason. A run stopped early
/// (`failed`, e.g. on the force limit) is a result of its method and is in the tables.
fn could_not_run(table: &Table) -> Vec<(String, String)> {
    (0..table.rows.len())
        .filter(|&r| table.status(r) == CellStatus::Error)
        .map(|r| {
            let id = format!(
                "{}__{}__s{}",
                table.get(r, "method").unwrap_or(""),
                table.get(r, "case").unwrap_or(""),
                table.get(r, "seed").unwrap_or("")
            );
            (id, table.get(r, "error").unwrap_or("").to_string())
        })
        .collect()
}

/// The stages' summaries as one table: `method`, `case`, `seed`, `scenario`, then the
/// runner's summary columns and the status.
fn joined(tables: &[&Table]) -> Table {
    let skip = ["cell_index", "cell", "method", "case", "seed", "scenario"];
    let mut header: Vec<String> = vec![
        "method".into(),
        "case".into(),
        "seed".into(),
        "scenario".into(),
    ];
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
