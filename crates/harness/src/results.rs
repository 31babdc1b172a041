//! One scenario's results folder: run it and write `timeseries.csv`, `summary.csv`,
//! `plot.svg` (and for wiping `periods.csv`, `executions.csv`, `demonstration.csv`,
//! `coupling_model.json`) into a staging folder that replaces the destination atomically;
//! a run on its own also records its configuration and provenance (`config.toml`,
//! `run.json`).

use crate::error::Error;
use crate::{episode, frames, metrics, output, plot, runner};
use std::path::{Path, PathBuf};

/// A run's every tick, written where its records are kept in full.
pub const TIMESERIES: &str = "timeseries.csv";

/// Runs the scenario file `file` and writes `timeseries.csv` and `summary.csv` into
/// `out` (default `results/NAME/`). Nothing is written when the scenario is invalid.
pub fn run_and_write(
    file: &Path,
    out: Option<&Path>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<(PathBuf, metrics::Summary), Error> {
    let ls = scenario::load(file)?;
    run_loaded_and_write(&ls, out, progress)
}

/// As [`run_and_write`], for a scenario already loaded (e.g. with overrides). An existing
/// `out` is replaced only when this project wrote it (see [`output::folder`]).
pub fn run_loaded_and_write(
    ls: &scenario::LoadedScenario,
    out: Option<&Path>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<(PathBuf, metrics::Summary), Error> {
    let dest = Destination {
        path: out,
        replace: output::folder::Replace::IfMarked,
        writers: output::Writers::Anyone,
        timeseries: true,
        figures: true,
        pipelining: episode::Pipelining::Sequential,
        record_run: false,
    };
    run_loaded_and_write_to(ls, &dest, progress)
}

/// Where a run's results folder goes, and what may be replaced there.
#[derive(Debug, Clone, Copy)]
pub struct Destination<'a> {
    /// The folder (default `results/NAME/`).
    pub path: Option<&'a Path>,
    /// Which existing folder may be replaced.
    pub replace: output::folder::Replace,
    /// Whether the caller already holds the folder around it.
    pub writers: output::Writers,
    /// Whether to write `timeseries.csv` (every tick; 4 MB per simulated minute): the
    /// report's cells keep only their summaries.
    pub timeseries: bool,
    /// Whether to write the figures: `plot.svg`, the render frames (`scene.mjb`,
    /// `frames.csv`) and `demonstration.csv` (about 0.85 MB a wiping run). The report's and
    /// the tuner's cells write only what their tables and the merge read (the summary, the
    /// periods and executions, the learned model, the inputs).
    pub figures: bool,
    /// The driver's mode: [`episode::Pipelining::for_one_run`] for a run alone on the
    /// machine, sequential for a sweep's cells.
    pub pipelining: episode::Pipelining,
    /// A run on its own (`bench run`): it writes `config.toml`, records the build,
    /// MuJoCo's version and the seeds in `run.json`, names its overrides in the `scenario`
    /// column, and keeps the folder it replaces as `NAME.prev` ([`output::previous_of`]).
    /// A sweep's cells record their inputs in their own way (`inputs.toml`).
    pub record_run: bool,
}

/// What a run on its own records in `run.json` beside the marker's fields: the build (a
/// hash of the executable, and the source tree's git commit and whether it had changes),
/// MuJoCo's version and the seeds.
pub fn run_record(ls: &scenario::LoadedScenario) -> serde_json::Map<String, serde_json::Value> {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(scenario::project_root())
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "HEAD"]);
    let dirty = commit
        .as_ref()
        .and_then(|_| git(&["status", "--porcelain", "--untracked-files=no"]))
        .map(|s| !s.is_empty());
    let sc = &ls.scenario;
    let value = serde_json::json!({
        "scenario": ls.file.file_name().map(|n| n.to_string_lossy().into_owned()),
        "overrides": ls.overrides.iter().map(|(p, v)| format!("{p}={v}")).collect::<Vec<_>>(),
        "build": crate::provenance::build_fingerprint(),
        "git_commit": commit,
        "git_dirty": dirty,
        "mujoco_version": control_loop::mujoco_version(),
        "method": sc.task.method_name(),
        "tuned": ls.tuned.as_ref().map(|t| serde_json::json!({
            "file": t.file.to_string_lossy(),
            "values": ls.overrides.iter()
                .filter(|(p, _)| t.fields.contains(p))
                .map(|(p, v)| (p.clone(), serde_json::Value::String(v.to_string())))
                .collect::<serde_json::Map<_, _>>(),
        })),
        "sensor_seed": sc.sensing.seed,
        "world_seed": sc.randomize.is_active().then(|| sc.randomize.seed.unwrap_or(sc.sensing.seed)),
    });
    match value {
        serde_json::Value::Object(map) => map,
        _ => serde_json::Map::new(),
    }
}

/// As [`run_loaded_and_write`], into `dest`. The destination is checked and locked before
/// the simulation starts.
pub fn run_loaded_and_write_to(
    ls: &scenario::LoadedScenario,
    dest: &Destination<'_>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<(PathBuf, metrics::Summary), Error> {
    let method = ls.scenario.task.method_name().to_string();
    write_run(ls, dest, progress, &method, |frames, sinks| {
        runner::run_probed(ls, dest.pipelining, progress, frames, sinks)
    })
}

/// As [`run_loaded_and_write_to`], with `controller` (one of your own, called `method` in
/// the summary) in place of the scenario's method: the same driver, world, records,
/// metrics and folder. The driver runs it sequentially whatever `dest` says.
pub fn run_controller_and_write_to<C: controllers::Controller + ?Sized + Send>(
    ls: &scenario::LoadedScenario,
    dest: &Destination<'_>,
    (method, controller): (&str, &mut C),
    progress: Option<&indicatif::ProgressBar>,
) -> Result<(PathBuf, metrics::Summary), Error> {
    write_run(ls, dest, progress, method, |frames, sinks| {
        runner::run_controller(ls, (method, controller), progress, frames, sinks)
    })
}

/// The sinks a written run streams its ticks into: the time series and the plot's buffer.
type WrittenSinks<'a> = (&'a mut Option<output::TickCsv>, &'a mut plot::PlotTicks);

/// Runs `run` into a staging folder of `dest` and writes the run's files there.
fn write_run(
    ls: &scenario::LoadedScenario,
    dest: &Destination<'_>,
    progress: Option<&indicatif::ProgressBar>,
    method: &str,
    run: impl FnOnce(
        &mut Option<frames::FrameCapture>,
        &mut WrittenSinks<'_>,
    ) -> Result<runner::RunOutput, Error>,
) -> Result<(PathBuf, metrics::Summary), Error> {
    let out = dest
        .path
        .map(Path::to_path_buf)
        .unwrap_or_else(|| scenario::project_root().join("results").join(&ls.name));
    if let Some(pb) = progress {
        pb.set_length(runner::total_ticks(ls));
        pb.set_message(ls.name.clone());
    }
    // The ticks stream into the staging folder's time series, the metrics and the plot's
    // bounded buffer: memory does not grow with the run's length.
    let staging = output::Staging::new(&out, dest.replace, dest.writers)?;
    let mut timeseries = dest
        .timeseries
        .then(|| output::TickCsv::create(&staging.file(TIMESERIES)))
        .transpose()?;
    let mut plotted = plot::PlotTicks::default();
    let mut frames = dest
        .figures
        .then(|| frames::FrameCapture::create(staging.dir()))
        .transpose()?;
    let mut result = run(&mut frames, &mut (&mut timeseries, &mut plotted))?;
    if dest.record_run {
        result.summary.scenario = ls.label();
        let f = staging.file("config.toml");
        std::fs::write(&f, ls.config_toml()).map_err(|e| Error::output(&f, e))?;
    }
    if let Some(t) = timeseries {
        t.finish()?;
    }
    if let Some(f) = frames {
        f.finish()?;
    }
    output::write_csv(
        &staging.file("summary.csv"),
        std::slice::from_ref(&result.summary),
    )?;
    let ticks = plotted.into_ticks();
    let title = format!("{} ({method})", ls.name);
    let figure = plot::Run {
        title: &title,
        method: ls.scenario.wiping().map(|w| w.method),
        ticks: &ticks,
        surface_moves: ls.scenario.surface.plan().motion.moves(),
    };
    if result.periods.is_empty() {
        if dest.figures {
            plot::draw_press(&staging.file("plot.svg"), &figure)?;
        }
    } else {
        output::write_csv(&staging.file("periods.csv"), &result.periods)?;
        output::write_csv(&staging.file("executions.csv"), &result.executions)?;
        if dest.figures {
            plot::draw_wiping(&staging.file("plot.svg"), &figure, &result.periods)?;
        }
    }
    if dest.figures && !result.demonstration.is_empty() {
        output::write_csv(&staging.file("demonstration.csv"), &result.demonstration)?;
    }
    if let Some(model) = &result.coupling_model {
        let f = staging.file("coupling_model.json");
        std::fs::write(&f, model).map_err(|e| Error::output(&f, e))?;
    }
    let (dir, kept) = if dest.record_run {
        staging.commit_with("run", run_record(ls), true)?
    } else {
        (staging.commit("run")?, None)
    };
    if let Some(prev) = kept {
        eprintln!(
            "{} held an earlier run: kept as {}",
            dir.display(),
            prev.display()
        );
    }
    Ok((dir, result.summary))
}
