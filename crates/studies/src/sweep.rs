//! Sweeps: a grid of scenario cells run in parallel, resumable, shardable.
//!
//! A [`Plan`] is a list of [`Cell`]s (a scenario file with dotted-path overrides), usually
//! read from a spec file by [`spec::load`]. [`run`] runs the cells that are not finished
//! yet on a rayon pool (each cell builds its own simulation inside its worker thread),
//! writes each cell's results folder `OUT/cells/CELL/` through
//! [`harness::run_loaded_and_write`] (atomic: a staging folder renamed into place) and then
//! rebuilds `OUT/summary.csv` (one row per cell) from the cells' own `summary.csv` files,
//! atomically. A cell is finished when `OUT/cells/CELL/summary.csv` exists and its
//! `inputs.toml` matches the running build ([`harness::provenance::build_fingerprint`]), the cell's scenario text
//! and overrides, so a sweep run again after an interruption only runs the missing cells,
//! and one run after the code changed runs them all.
//!
//! The summary columns are `cell_index`, `cell`, `scenario`, the varied parameters, every
//! column of the runner's summary (whatever they are: they are read back from the cells'
//! CSV files, never named here), then `status` (`ok`, `failed`: the run stopped early, or
//! `error`: the scenario was refused or the runner failed) and `error` (the reason).
//!
//! `--shard I/N` keeps the cells whose index is I modulo N and writes
//! `summary.shard-I-of-N.csv` instead; [`merge`] joins the shards' files.

pub mod merge;
pub mod spec;
pub mod table;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

pub use crate::error::{StudyError, SummaryError, ToleranceError};
use harness::output::folder::{self, Replace};
use scenario::{self, Override};
pub use table::Table;

/// The columns every sweep summary starts with.
pub const LEAD_COLUMNS: [&str; 3] = ["cell_index", "cell", "scenario"];
/// The columns every sweep summary ends with.
pub const TAIL_COLUMNS: [&str; 2] = ["status", "error"];

/// How a cell ended: the summary's `status` column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellStatus {
    /// The run completed.
    Ok,
    /// The run stopped early (force limit, unstable simulation, no contact): a result,
    /// with its reason in the `error` column.
    Failed,
    /// The cell could not run (its scenario was refused, or the runner failed).
    Error,
    /// The cell has no results (not run, e.g. in another shard).
    Missing,
}

impl CellStatus {
    /// The word written in the `status` column.
    pub fn as_str(self) -> &'static str {
        match self {
            CellStatus::Ok => "ok",
            CellStatus::Failed => "failed",
            CellStatus::Error => "error",
            CellStatus::Missing => "missing",
        }
    }

    /// Reads a `status` column's word.
    pub fn parse(word: &str) -> Option<CellStatus> {
        [
            CellStatus::Ok,
            CellStatus::Failed,
            CellStatus::Error,
            CellStatus::Missing,
        ]
        .into_iter()
        .find(|s| s.as_str() == word)
    }
}

impl std::fmt::Display for CellStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One cell of a sweep: a scenario file run with overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Position in the plan (stable: the sharding and the row order use it).
    pub index: usize,
    /// Filesystem-safe id: the scenario label and the varied values.
    pub id: String,
    /// Scenario label (the `scenario` column and the runner's scenario name).
    pub scenario: String,
    /// The scenario file.
    pub file: PathBuf,
    /// The varied parameters, as written in the summary: (column, value).
    pub params: Vec<(String, String)>,
    /// Every override applied to the scenario, the varied ones included.
    pub overrides: Vec<Override>,
}

/// What to run: a named list of cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Sweep name (the default results folder is `results/sweeps/NAME/`).
    pub name: String,
    /// One line saying what the sweep shows.
    pub description: String,
    /// The varied parameters' columns, in order.
    pub param_columns: Vec<String>,
    /// The cells, in order.
    pub cells: Vec<Cell>,
    /// The parameter column whose whole-number value assigns a cell to a shard (the
    /// report's `seed`: a shard then holds every stage of its seeds, so a stage that starts
    /// from another's cells finds them in its own shard); `None`: the cell's index.
    pub shard_by: Option<String>,
}

impl Plan {
    /// The number that assigns `cell` to a shard: its `shard_by` parameter when that is a
    /// whole number, else its index.
    pub fn shard_key(&self, cell: &Cell) -> usize {
        self.shard_by
            .as_ref()
            .and_then(|col| cell.params.iter().find(|(c, _)| c == col))
            .and_then(|(_, v)| v.parse().ok())
            .unwrap_or(cell.index)
    }

    /// Applies `base` to every cell before the cell's own overrides (so the spec's fixed
    /// overrides and a cell's varied values win over a command-line `--set` of the same
    /// field).
    pub fn with_base_overrides(mut self, base: &[Override]) -> Plan {
        if !base.is_empty() {
            for cell in &mut self.cells {
                let mut all = base.to_vec();
                all.append(&mut cell.overrides);
                cell.overrides = all;
            }
        }
        self
    }
}

/// One of N deterministic slices of a plan: the cells whose index is `index` mod `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, from 0.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = StudyError;
    fn from_str(s: &str) -> Result<Shard, StudyError> {
        let (i, n) = s.split_once('/').ok_or_else(|| {
            StudyError::Argument(format!("--shard `{s}`: expected I/N, e.g. 0/4"))
        })?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| StudyError::Argument(format!("--shard `{s}`: I is not a number")))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| StudyError::Argument(format!("--shard `{s}`: N is not a number")))?;
        if count == 0 || index >= count {
            return Err(StudyError::Argument(format!(
                "--shard `{s}`: need 0 <= I < N (shards count from 0)"
            )));
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether `cell_index` belongs to this shard.
    pub fn contains(&self, cell_index: usize) -> bool {
        cell_index % self.count == self.index
    }

    /// The shard's summary file name, `summary.shard-I-of-N.csv`.
    pub fn file_name(&self) -> String {
        format!("summary.shard-{}-of-{}.csv", self.index, self.count)
    }
}

/// How to run a plan.
#[derive(Debug, Clone)]
pub struct Options {
    /// Results folder (cells go to `OUT/cells/`).
    pub out: PathBuf,
    /// Redo finished cells.
    pub force: bool,
    /// Run only this slice.
    pub shard: Option<Shard>,
    /// Worker threads (default: all cores).
    pub jobs: Option<usize>,
    /// Show a progress bar on stderr (when it is a terminal).
    pub progress: bool,
    /// Which existing `out` may be written into (`--force`: one this project did not write).
    pub replace: Replace,
    /// Whether each cell keeps its full records: `timeseries.csv`, `plot.svg`, the render
    /// frames (default on; the report's and the tuner's cells do not: they keep what their
    /// tables and the merge read, 12 kB a cell against 0.85 MB and 4 MB a simulated minute).
    pub timeseries: bool,
    /// Cells (by id) that keep their full records even where [`Options::timeseries`] is off.
    pub keep_records: Vec<String>,
}

impl Options {
    /// Whether the cell `id` keeps its full records ([`Options::timeseries`], or named in
    /// [`Options::keep_records`]).
    pub fn keeps_records(&self, id: &str) -> bool {
        self.timeseries || self.keep_records.iter().any(|k| k == id)
    }

    /// Defaults: no force, no shard, all cores, no progress bar.
    pub fn new(out: impl Into<PathBuf>) -> Options {
        Options {
            out: out.into(),
            force: false,
            shard: None,
            jobs: None,
            progress: false,
            replace: Replace::IfMarked,
            timeseries: true,
            keep_records: Vec::new(),
        }
    }
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct Report {
    /// The summary file written.
    pub summary_file: PathBuf,
    /// The summary (this shard's rows).
    pub table: Table,
    /// Cells in this shard.
    pub cells: usize,
    /// Cells run now.
    pub ran: usize,
    /// Cells already finished, not run again.
    pub skipped: usize,
    /// Failed cells (this run's or earlier ones'): id and reason.
    pub failed: Vec<(String, String)>,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
}

/// The default results folder of a sweep: `results/sweeps/NAME/`.
pub fn default_out(name: &str) -> PathBuf {
    scenario::project_root()
        .join("results")
        .join("sweeps")
        .join(name)
}

/// The cells of `cells` that must run: those not finished ([`check_finished`]), every one
/// under `--force`, and a finished one asked for its full records that kept only its
/// summary. A cell whose summary cannot be read is named with the reason.
fn to_run<'a>(cells: &[&'a Cell], cells_dir: &Path, opts: &Options) -> Vec<&'a Cell> {
    let mut todo = Vec::new();
    for c in cells.iter().copied() {
        // A cell asked for its full records runs again where it kept only its summary.
        let records = !opts.keeps_records(&c.id)
            || cells_dir
                .join(&c.id)
                .join(harness::results::TIMESERIES)
                .is_file();
        match check_finished(cells_dir, c) {
            Ok(_) if !opts.force && records => {}
            Err(Unfinished::Unreadable(why)) => {
                eprintln!("  cell {}: runs again: {why}", c.id);
                todo.push(c);
            }
            _ => todo.push(c),
        }
    }
    todo
}

/// CellRun of one cell run now.
enum CellRun {
    Done,
    Error(String),
}

fn run_cell(cell: &Cell, cells_dir: &Path, timeseries: bool) -> CellRun {
    let work = || -> Result<(), StudyError> {
        let mut ls = scenario::load_with_overrides(&cell.file, &cell.overrides)?;
        ls.name = cell.scenario.clone();
        let inputs = cell_inputs(cell, &ls)?;
        let dir = cells_dir.join(&cell.id);
        // The sweep holds its folder, and a cell's folder is the sweep's own to replace.
        let dest = harness::Destination {
            path: Some(&dir),
            replace: harness::output::folder::Replace::Any,
            writers: harness::output::Writers::CallerHoldsParent,
            timeseries,
            figures: timeseries,
            pipelining: harness::episode::Pipelining::Sequential,
            record_run: false,
        };
        harness::run_loaded_and_write_to(&ls, &dest, None)?;
        // Recorded after the results are in place: an interruption in between only means
        // the cell runs again.
        table::write_atomic(&dir.join(CELL_INPUTS), inputs.as_bytes())?;
        Ok(())
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
        Ok(Ok(())) => CellRun::Done,
        Ok(Err(e)) => CellRun::Error(e.to_string()),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| {
                    p.downcast_ref::<&str>()
                        .map(std::string::ToString::to_string)
                })
                .unwrap_or_else(|| "unknown panic".into());
            CellRun::Error(format!("panicked: {msg}"))
        }
    }
}

/// The file in a cell's folder recording what the cell was computed from.
pub const CELL_INPUTS: &str = "inputs.toml";

/// What a cell is computed from: the build, its scenario file's text, its overrides and
/// the hash of every other file the run reads ([`scenario::LoadedScenario::input_files`]:
/// the scene and what it includes, the demonstration, a learned model to start from), so
/// that an edited model or demonstration runs the cell again. Paths are named relative to
/// the project's root where they lie under it.
fn cell_inputs(cell: &Cell, loaded: &scenario::LoadedScenario) -> Result<String, StudyError> {
    let text = std::fs::read_to_string(&cell.file).map_err(|e| StudyError::io(&cell.file, e))?;
    let mut s = format!(
        "# The build, scenario file, overrides and files read this cell was computed from.\n# build {}\n{text}\n# overrides\n",
        harness::provenance::build_fingerprint()
    );
    for (path, value) in &cell.overrides {
        s.push_str(&format!("# {path} = {value}\n"));
    }
    s.push_str("# files read\n");
    // Named relative to the project (or by the file's name alone): shards on machines that
    // mount it elsewhere record the same text.
    let root = scenario::project_root();
    let root = root.canonicalize().unwrap_or(root);
    for file in loaded.input_files() {
        let bytes = std::fs::read(&file).map_err(|e| StudyError::io(&file, e))?;
        let name = file
            .strip_prefix(&root)
            .ok()
            .or_else(|| file.file_name().map(Path::new))
            .unwrap_or(&file);
        s.push_str(&format!(
            "# {} {:016x}\n",
            name.display(),
            harness::provenance::fnv1a(&bytes)
        ));
    }
    Ok(s)
}

/// Why a cell is not finished: it must run (again).
#[derive(Debug)]
pub enum Unfinished {
    /// It has no results yet.
    NotRun,
    /// Its results were computed from another build, scenario text, overrides or content
    /// of a file the run reads.
    Stale,
    /// Its results cannot be trusted: the reason (a summary that does not parse, a column
    /// missing or empty, a value that is not a number).
    Unreadable(SummaryError),
}

/// Whether a cell's results folder is complete and was computed from the cell's current
/// inputs: `Ok` with its summary, or why it must run again. A summary counts only when it
/// parses, has the runner's columns, one row and a value in each column (a number in each
/// numeric one; `NaN` is a value).
pub fn check_finished(cells_dir: &Path, cell: &Cell) -> Result<Table, Unfinished> {
    let dir = cells_dir.join(&cell.id);
    let file = dir.join("summary.csv");
    if !file.is_file() {
        return Err(Unfinished::NotRun);
    }
    // Stale first: a summary of another build may lack a column this build writes.
    let recorded = std::fs::read_to_string(dir.join(CELL_INPUTS)).ok();
    let now = scenario::load_with_overrides(&cell.file, &cell.overrides)
        .map_err(StudyError::from)
        .and_then(|ls| cell_inputs(cell, &ls));
    match (recorded, now) {
        (Some(r), Ok(now)) if r == now => read_cell_summary(&file).map_err(Unfinished::Unreadable),
        _ => Err(Unfinished::Stale),
    }
}

/// Reads a cell's `summary.csv`, refusing one that is not a complete runner summary.
fn read_cell_summary(file: &Path) -> Result<Table, SummaryError> {
    let t = Table::read(file).map_err(|e| SummaryError::Parse(Box::new(e)))?;
    let expected = harness::metrics::Summary::columns();
    if t.header != expected {
        return Err(SummaryError::Columns {
            missing: expected
                .iter()
                .filter(|c| !t.header.contains(c))
                .cloned()
                .collect(),
            unknown: t
                .header
                .iter()
                .filter(|c| !expected.contains(c))
                .cloned()
                .collect(),
        });
    }
    if t.rows.len() != 1 {
        return Err(SummaryError::Rows(t.rows.len()));
    }
    for (col, value) in t.header.iter().zip(&t.rows[0]) {
        let text_column = harness::metrics::Summary::TEXT_COLUMNS.contains(&col.as_str());
        if value.is_empty() && col != "stopped_reason" {
            return Err(SummaryError::Empty {
                column: col.clone(),
            });
        }
        if !text_column && value.parse::<f64>().is_err() {
            return Err(SummaryError::NotANumber {
                column: col.clone(),
                value: value.clone(),
            });
        }
    }
    Ok(t)
}

/// The sweep's bar of cells done and failed (hidden unless `shown`).
fn progress_bar(shown: bool, cells: usize, name: &str) -> ProgressBar {
    let pb = if shown {
        ProgressBar::with_draw_target(Some(cells as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} cells, {msg}, elapsed {elapsed}, eta {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_prefix(name.to_string());
    pb.set_message("0 failed");
    pb
}

/// Runs the plan's cells (those of `opts.shard`) that are not finished (all with
/// `opts.force`), then writes the summary. Failed cells are recorded, not fatal: see
/// [`Report::failed`]. An error here means the sweep itself could not be done.
pub fn run(plan: &Plan, opts: &Options) -> Result<Report, StudyError> {
    let start = Instant::now();
    let cells: Vec<&Cell> = plan
        .cells
        .iter()
        .filter(|c| opts.shard.is_none_or(|s| s.contains(plan.shard_key(c))))
        .collect();
    // One writer per folder: held until the summary is written.
    // Shards share the folder (each writes its own cells and summary file).
    let (out, _lock) = match opts.shard {
        None => folder::claim(&opts.out, "sweep", opts.replace)?,
        Some(s) => folder::claim_shard(
            &opts.out,
            "sweep",
            opts.replace,
            &format!("shard-{}-of-{}", s.index, s.count),
        )?,
    };
    let cells_dir = out.join("cells");
    std::fs::create_dir_all(&cells_dir).map_err(|e| StudyError::io(&cells_dir, e))?;
    // What interrupted runs left (only processes that are gone: other shards may be at
    // work beside this one).
    folder::remove_leftovers(&cells_dir, "")?;
    let todo = to_run(&cells, &cells_dir, opts);

    let pb = progress_bar(opts.progress, todo.len(), &plan.name);
    // Where no terminal shows the bar (a Slurm log, CI): a plain line every 10 s.
    let lines = opts
        .progress
        .then(|| harness::progress::PlainLines::new(&pb));
    let failed_now = AtomicUsize::new(0);
    let jobs = opts.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(std::num::NonZero::get)
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(StudyError::Pool)?;
    let outcomes: Vec<(String, CellRun)> = pool.install(|| {
        todo.par_iter()
            .map(|c| {
                let o = run_cell(c, &cells_dir, opts.keeps_records(&c.id));
                let failed = match &o {
                    CellRun::Error(_) => true,
                    CellRun::Done => summary_failure(&cells_dir, &c.id).is_some(),
                };
                if failed {
                    failed_now.fetch_add(1, Ordering::Relaxed);
                }
                pb.set_message(format!("{} failed", failed_now.load(Ordering::Relaxed)));
                pb.inc(1);
                (c.id.clone(), o)
            })
            .collect()
    });
    drop(lines);
    pb.finish_and_clear();
    let errors: HashMap<String, String> = outcomes
        .into_iter()
        .filter_map(|(id, o)| match o {
            CellRun::Error(e) => Some((id, e)),
            CellRun::Done => None,
        })
        .collect();

    let table = build_table(plan, &cells, &cells_dir, &errors)?;
    let summary_file = out.join(match opts.shard {
        Some(s) => s.file_name(),
        None => "summary.csv".into(),
    });
    table.write_atomic(&summary_file)?;
    let failed = failures(&table);
    Ok(Report {
        summary_file,
        cells: cells.len(),
        ran: todo.len(),
        skipped: cells.len() - todo.len(),
        failed,
        table,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The stopped reason in a finished cell's summary, if it stopped early.
fn summary_failure(cells_dir: &Path, id: &str) -> Option<String> {
    let t = read_cell_summary(&cells_dir.join(id).join("summary.csv")).ok()?;
    let r = t.get(0, "stopped_reason")?;
    (!r.is_empty()).then(|| r.to_string())
}

/// The failed rows of a sweep summary: (cell id, reason).
pub fn failures(table: &Table) -> Vec<(String, String)> {
    (0..table.rows.len())
        .filter(|&r| table.status(r) != CellStatus::Ok)
        .map(|r| {
            (
                table.get(r, "cell").unwrap_or("?").to_string(),
                table.get(r, "error").unwrap_or("").to_string(),
            )
        })
        .collect()
}

/// Builds the summary of `cells` from their folders (and this run's errors).
fn build_table(
    plan: &Plan,
    cells: &[&Cell],
    cells_dir: &Path,
    errors: &HashMap<String, String>,
) -> Result<Table, StudyError> {
    let lead: Vec<String> = LEAD_COLUMNS
        .iter()
        .map(std::string::ToString::to_string)
        .chain(plan.param_columns.iter().cloned())
        .collect();
    // The runner's columns, in the order first seen.
    let mut metric_cols: Vec<String> = Vec::new();
    let mut per_cell: Vec<Option<Table>> = Vec::new();
    for c in cells {
        let t = if errors.contains_key(&c.id) {
            None
        } else {
            // A cell counts only with a summary that reads as complete.
            read_cell_summary(&cells_dir.join(&c.id).join("summary.csv")).ok()
        };
        if let Some(t) = &t {
            for h in &t.header {
                if !lead.contains(h)
                    && !TAIL_COLUMNS.contains(&h.as_str())
                    && !metric_cols.contains(h)
                {
                    metric_cols.push(h.clone());
                }
            }
        }
        per_cell.push(t);
    }
    let header: Vec<String> = lead
        .iter()
        .cloned()
        .chain(metric_cols.iter().cloned())
        .chain(TAIL_COLUMNS.iter().map(std::string::ToString::to_string))
        .collect();
    let mut rows = Vec::new();
    for (c, t) in cells.iter().zip(&per_cell) {
        let mut row = vec![c.index.to_string(), c.id.clone(), c.scenario.clone()];
        row.extend(c.params.iter().map(|(_, v)| v.clone()));
        let (status, error) = match (t, errors.get(&c.id)) {
            (_, Some(e)) => {
                row.extend(metric_cols.iter().map(|_| String::new()));
                (CellStatus::Error, e.clone())
            }
            (Some(t), None) => {
                for m in &metric_cols {
                    row.push(t.get(0, m).unwrap_or("").to_string());
                }
                match t.get(0, "stopped_reason") {
                    Some(r) if !r.is_empty() => (CellStatus::Failed, r.to_string()),
                    _ => (CellStatus::Ok, String::new()),
                }
            }
            (None, None) => {
                row.extend(metric_cols.iter().map(|_| String::new()));
                (CellStatus::Missing, "not run".into())
            }
        };
        row.push(status.as_str().to_string());
        row.push(error);
        rows.push(row);
    }
    Ok(Table { header, rows })
}

/// A short account of a sweep (two lines: the counts and the summary file); its failed
/// cells are in `r.failed`.
pub fn account(plan: &Plan, opts: &Options, r: &Report) -> String {
    let shard = opts
        .shard
        .map(|s| format!(" (shard {}/{})", s.index, s.count))
        .unwrap_or_default();
    format!(
        "sweep {}{shard}: {} cells, {} run now, {} already finished, {} failed, {:.2} s with {} job(s)\n  summary: {}",
        plan.name,
        r.cells,
        r.ran,
        r.skipped,
        r.failed.len(),
        r.wall_s,
        opts.jobs.map_or_else(|| "all".to_string(), |j| j.to_string()),
        r.summary_file.display(),
    )
}
