//! `cargo xtask bench`: how fast the harness is, against bare MuJoCo, in one run.
//!
//! 1. The harness runs a scenario (the default one unless named) with a [`Probe`] that
//!    times each part of the control tick and records, per execution, the integration state
//!    the loop started from, every tick's actuator controls and the state it ended in.
//! 2. A fresh copy of the same model replays those controls with nothing but `mj_step`
//!    from the same start states. MuJoCo is deterministic, so the replay follows the same
//!    trajectory with the same contacts; its end states are compared with the harness's.
//! 3. The ratio of the two speeds is the harness's overhead.
//! 4. A small sweep runs on one worker and on all cores: the parallel speedup.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use control_loop::Simulation;

use crate::perf_own::Replay;
use harness::episode::{Phase, Pipelining, Probe};
use harness::error::Result;
use scenario::LoadedScenario;

/// One execution as the probe saw it.
#[derive(Debug, Clone, Default)]
struct ExecutionCapture {
    start: Box<[f64]>,
    /// Every tick's controls, `nu` per tick, concatenated.
    controls: Vec<f64>,
    end: Box<[f64]>,
}

/// The timing and replay probe.
#[derive(Debug)]
pub struct Capture {
    phase_time: [Duration; 5],
    last: Instant,
    ticks: usize,
    executions: Vec<ExecutionCapture>,
}

impl Default for Capture {
    fn default() -> Self {
        Capture {
            phase_time: [Duration::ZERO; 5],
            last: Instant::now(),
            ticks: 0,
            executions: Vec::new(),
        }
    }
}

impl Probe for Capture {
    fn execution_started(&mut self, sim: &Simulation) {
        self.executions.push(ExecutionCapture {
            start: sim.integration_state(),
            controls: Vec::with_capacity(1 << 20),
            ..ExecutionCapture::default()
        });
        self.last = Instant::now();
    }

    fn phase_ended(&mut self, phase: Phase) {
        let now = Instant::now();
        self.phase_time[phase as usize] += now - self.last;
        if phase == Phase::Physics {
            self.ticks += 1;
        }
        self.last = now;
    }

    fn controls_written(&mut self, sim: &Simulation) {
        if let Some(e) = self.executions.last_mut() {
            e.controls.extend_from_slice(sim.controls());
        }
        // The copy is the probe's cost, not the harness's.
        self.last = Instant::now();
    }

    fn execution_ended(&mut self, sim: &Simulation, _ran: bool) {
        if let Some(e) = self.executions.last_mut() {
            e.end = sim.integration_state();
        }
    }
}

/// One harness run in the mode the driver chose for it.
#[derive(Debug, Clone, Copy)]
pub struct ChosenRun {
    /// Wall time of the loop (s).
    pub wall_s: f64,
    /// Ticks it ran pipelined, of all its ticks ([`Pipelining::for_one_run`]).
    pub pipelined_ticks: (usize, usize),
    /// Whether its `timeseries.csv` is byte for byte the sequential run's.
    pub same_records: bool,
}

/// The harness with other work on every core.
#[derive(Debug, Clone, Copy)]
pub struct Loaded {
    /// Busy processes started beside it (`yes > /dev/null`, one per core).
    pub busy: usize,
    /// Wall time of the sequential loop (s), the median of [`LOADED_REPEATS`].
    pub sequential_s: f64,
    /// The driver's own choice, the median run of [`LOADED_REPEATS`] by wall time.
    pub chosen: ChosenRun,
    /// Sequential wall time / the driver's choice's, per pair of runs one after the
    /// other: the median, the smallest and the largest.
    pub ratio: (f64, f64, f64),
}

/// Pairs of runs under load, a sequential run and one in the driver's choice, the order
/// alternating from pair to pair. The pairs' median ratio is reported: the load's noise
/// is large (two sequential runs differ by up to 15 % there), and the two runs of a pair
/// share most of it.
pub const LOADED_REPEATS: usize = 9;

/// What `cargo xtask bench` measured.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Physics steps of the harness run.
    pub steps: usize,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time of the harness's loop, sequential (s; the median of [`REPLAYS`] runs
    /// without the probe, each beside a bare replay).
    pub harness_s: f64,
    /// The run in the driver's chosen mode on the quiet machine.
    pub chosen: ChosenRun,
    /// The harness with the method's commands replayed: its own parts alone.
    pub own: OwnParts,
    /// The same with a busy process per core; `None` where none could be started.
    pub loaded: Option<Loaded>,
    /// Wall time of the bare replay (s; the median of [`REPLAYS`]).
    pub bare_s: f64,
    /// Largest difference between the harness's and the replay's end states.
    pub end_state_difference: f64,
    /// The same replay on the model with the drawn-only geoms the simulation leaves out
    /// ([`control_loop::Scene::drawing`]): its wall time (s) and its end states' largest
    /// difference from the harness's.
    pub drawn: (f64, f64),
    /// Mean cost per control tick of each [`Phase`] (µs).
    pub tick_us: [f64; 5],
    /// Sweep wall time on one worker and on all cores (s), and the core count.
    pub sweep: Option<(f64, f64, usize)>,
}

/// One harness run of `ls` with `probe` in the mode `pipelining`, its ticks streamed as a
/// normal run streams them (the time series into `timeseries`, kept for comparison, and
/// the plot's buffer).
fn harness_run<P: Probe>(
    ls: &LoadedScenario,
    pipelining: Pipelining,
    probe: &mut P,
    timeseries: &std::path::Path,
) -> Result<harness::runner::RunOutput> {
    with_series(timeseries, |sinks| {
        harness::runner::run_probed(ls, pipelining, None, probe, sinks)
    })
}

/// The sinks a normal run streams its ticks into: the time series and the plot's buffer.
type Series<'a> = (
    &'a mut harness::output::TickCsv,
    &'a mut harness::plot::PlotTicks,
);

/// Runs `run` with the ticks streamed as a normal run streams them, the time series into
/// `timeseries`; the run's error first, then the file's.
fn with_series<T>(
    timeseries: &std::path::Path,
    run: impl FnOnce(&mut Series<'_>) -> Result<T>,
) -> Result<T> {
    let mut csv = harness::output::TickCsv::create(timeseries)?;
    let mut plotted = harness::plot::PlotTicks::default();
    let out = run(&mut (&mut csv, &mut plotted));
    let written = csv.finish();
    let out = out?;
    written?;
    Ok(out)
}

/// Whether files `a` and `b` hold the same bytes.
fn same_bytes(a: &std::path::Path, b: &std::path::Path) -> Result<bool> {
    let read =
        |f: &std::path::Path| std::fs::read(f).map_err(|e| harness::error::Error::output(f, e));
    Ok(read(a)? == read(b)?)
}

/// The harness with the method's commands replayed.
#[derive(Debug, Clone, Copy)]
pub struct OwnParts {
    /// Wall time of the driver's loop, sequential (s).
    pub wall_s: f64,
    /// Whether its `timeseries.csv` is byte for byte the method's sequential run's.
    pub same_records: bool,
}

/// The driver with `replay`'s commands, sequentially, into `dir/own.csv` (timed), compared
/// with `dir/sequential.csv`.
fn own_run(ls: &LoadedScenario, replay: &Replay, dir: &std::path::Path) -> Result<OwnParts> {
    let file = dir.join("own.csv");
    let run = with_series(&file, |sinks| replay.run(ls, sinks))?;
    Ok(OwnParts {
        wall_s: run.summary.wall_time_s,
        same_records: same_bytes(&dir.join("sequential.csv"), &file)?,
    })
}

/// Runs the harness sequentially with the probe (the tick's parts), then in the mode the
/// driver chooses ([`Pipelining::for_one_run`]), then both with a busy process on every
/// core, then the bare replay.
pub fn measure(ls: &LoadedScenario) -> Result<Measured> {
    let dir = tempfile_dir("series")?;
    let measured = measure_into(ls, &dir, true);
    let _ = std::fs::remove_dir_all(&dir);
    measured
}

/// The report's cell of `ccdmp_lwpr` on `wipe_rotating`, seed 1 (world 1 of the standard
/// preset: the simulated arm's masses differ from the controller's model, so the nominal
/// model's terms are computed each tick), measured as [`measure`] measures a scenario but
/// without the runs under load: its label and what was measured.
pub fn randomised_world() -> std::result::Result<(String, Measured), crate::sweep::StudyError> {
    let method = controllers::wiping::Method::CcdmpLwpr;
    let (file, overrides) = crate::report::cell_inputs(method, "wipe_rotating", 1, None)?;
    let ls = scenario::load_with_overrides(&file, &overrides)?;
    let dir = tempfile_dir("world")?;
    let measured = measure_into(&ls, &dir, false);
    let _ = std::fs::remove_dir_all(&dir);
    Ok((
        "the report's cell of ccdmp_lwpr on wipe_rotating, seed 1".into(),
        measured?,
    ))
}

/// [`randomised_world`]'s ratios, one paragraph.
pub fn world_markdown(label: &str, m: &Measured) -> String {
    format!(
        "On a randomised world ({label}, {} physics steps): **harness / bare {:.2} sequential, {:.2} for the harness's own parts alone** (the time series {} the method's run; the replay's end states differ by at most {:.1e}).\n",
        m.steps,
        m.bare_s / m.harness_s,
        m.bare_s / m.own.wall_s,
        if m.own.same_records { "byte for byte" } else { "DIFFERS from" },
        m.end_state_difference
    )
}

/// The driver's choice for `ls`, run once into `dir/NAME.csv` and compared with
/// `dir/sequential.csv`.
fn chosen_run(ls: &LoadedScenario, dir: &std::path::Path, name: &str) -> Result<ChosenRun> {
    let file = dir.join(format!("{name}.csv"));
    let run = harness_run(
        ls,
        Pipelining::for_one_run(&ls.scenario.sensing),
        &mut (),
        &file,
    )?;
    Ok(ChosenRun {
        wall_s: run.summary.wall_time_s,
        pipelined_ticks: (run.pipelined_ticks, run.ticks),
        same_records: same_bytes(&dir.join("sequential.csv"), &file)?,
    })
}

/// Sequential and chosen runs with `busy` busy processes beside them.
fn loaded_runs(ls: &LoadedScenario, dir: &std::path::Path) -> Result<Option<Loaded>> {
    let busy = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let Some(_load) = Load::start(busy) else {
        return Ok(None);
    };
    let mut sequential = Vec::new();
    let mut chosen = Vec::new();
    let mut ratios = Vec::new();
    for pair in 0..LOADED_REPEATS {
        let sequential_run = || {
            harness_run(ls, Pipelining::Sequential, &mut (), &dir.join("loaded.csv"))
                .map(|r| r.summary.wall_time_s)
        };
        let (seq, choice) = if pair % 2 == 0 {
            (sequential_run()?, chosen_run(ls, dir, "loaded-chosen")?)
        } else {
            let choice = chosen_run(ls, dir, "loaded-chosen")?;
            (sequential_run()?, choice)
        };
        ratios.push(seq / choice.wall_s);
        sequential.push(seq);
        chosen.push(choice);
    }
    chosen.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
    ratios.sort_by(f64::total_cmp);
    let sequential_s = median(sequential.into_iter());
    let chosen = chosen.get(chosen.len() / 2).copied();
    let ratio = (
        ratios[ratios.len() / 2],
        ratios[0],
        ratios[ratios.len() - 1],
    );
    Ok(chosen.map(|chosen| Loaded {
        busy,
        sequential_s,
        chosen,
        ratio,
    }))
}

/// Busy processes (`yes` into nothing), killed when dropped.
struct Load(Vec<std::process::Child>);

impl Load {
    fn start(n: usize) -> Option<Load> {
        let mut children = Vec::new();
        for _ in 0..n {
            let child = std::process::Command::new("yes")
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .ok()?;
            children.push(child);
        }
        Some(Load(children))
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// [`measure`] into `dir`, the runs under load only where `loaded`.
fn measure_into(ls: &LoadedScenario, dir: &std::path::Path, loaded: bool) -> Result<Measured> {
    let mut capture = Capture::default();
    let out = harness_run(
        ls,
        Pipelining::Sequential,
        &mut capture,
        &dir.join("sequential.csv"),
    )?;
    let chosen = chosen_run(ls, dir, "chosen")?;
    let loaded = if loaded { loaded_runs(ls, dir)? } else { None };
    let (mut sim, _) = harness::ready::load_simulation(ls)?;
    let rates = control_loop::Rates {
        physics_hz: ls.scenario.scene.physics_hz,
        control_hz: ls.scenario.scene.control_hz,
    };
    let mut drawn = sim
        .scene()
        .drawing()
        .map_err(control_loop::LoadError::from)
        .and_then(|scene| Simulation::new(scene, rates))
        .map_err(|source| harness::error::Error::Simulation {
            scenario: ls.file.clone(),
            source,
        })?;
    // The harness sequentially (without the probe), the harness with the method's commands
    // replayed and the bare replays take turns, REPLAYS rounds, so that the machine's drift
    // falls on all of them; the medians count.
    let replay = Replay::record(ls)?;
    let mut rounds = Vec::new();
    for _ in 0..REPLAYS {
        let again = harness_run(ls, Pipelining::Sequential, &mut (), &dir.join("again.csv"))?;
        let own = own_run(ls, &replay, dir)?;
        let bare = replay_all(&mut sim, &mut drawn, &capture);
        rounds.push((again.summary.wall_time_s, own, bare));
    }
    let harness_s = median(rounds.iter().map(|r| r.0));
    let own = OwnParts {
        wall_s: median(rounds.iter().map(|r| r.1.wall_s)),
        same_records: rounds.iter().all(|r| r.1.same_records),
    };
    let (bare_s, drawn_s) = (
        median(rounds.iter().map(|r| r.2.bare_s)),
        median(rounds.iter().map(|r| r.2.drawn_s)),
    );
    let worst = rounds.iter().fold(0.0_f64, |w, r| w.max(r.2.worst));
    let drawn_worst = rounds.iter().fold(0.0_f64, |w, r| w.max(r.2.drawn_worst));
    let ticks = capture.ticks.max(1) as f64;
    let tick_us = capture.phase_time.map(|d| d.as_secs_f64() * 1e6 / ticks);
    Ok(Measured {
        steps: out.summary.steps,
        sim_time_s: out.summary.sim_time_s,
        harness_s,
        chosen,
        own,
        loaded,
        bare_s,
        end_state_difference: worst,
        drawn: (drawn_s, drawn_worst),
        tick_us,
        sweep: None,
    })
}

/// The median of `values` (the upper one of an even count); NaN for none.
fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Rounds of the harness with the method's commands replayed and the bare replays.
pub const REPLAYS: usize = 3;

/// One round of bare replays of every execution on the simulated model and on its drawing.
struct Replays {
    bare_s: f64,
    drawn_s: f64,
    /// The largest difference of the end states from the harness's, on each model.
    worst: f64,
    drawn_worst: f64,
}

/// Replays every execution of `capture` on both models, execution by execution, the order
/// alternating, so that the machine's drift falls on both.
fn replay_all(sim: &mut Simulation, drawn: &mut Simulation, capture: &Capture) -> Replays {
    let mut r = Replays {
        bare_s: 0.0,
        drawn_s: 0.0,
        worst: 0.0,
        drawn_worst: 0.0,
    };
    for (i, e) in capture.executions.iter().enumerate() {
        for first in [i % 2 == 0, i % 2 != 0] {
            let (s, end) = replay(if first { &mut *sim } else { &mut *drawn }, e);
            let difference = end
                .iter()
                .zip(e.end.iter())
                .fold(0.0_f64, |w, (a, b)| w.max((a - b).abs()));
            if first {
                r.bare_s += s;
                r.worst = r.worst.max(difference);
            } else {
                r.drawn_s += s;
                r.drawn_worst = r.drawn_worst.max(difference);
            }
        }
    }
    r
}

/// Replays `e`'s controls on `sim` from its start state with nothing but `mj_step`: the
/// wall time (s) and the end state.
fn replay(sim: &mut Simulation, e: &ExecutionCapture) -> (f64, Box<[f64]>) {
    let nu = sim.controls().len();
    let start = Instant::now();
    sim.set_integration_state(&e.start);
    for ctrl in e.controls.chunks_exact(nu) {
        sim.set_controls(ctrl);
        sim.step_bare();
    }
    let s = start.elapsed().as_secs_f64();
    (s, sim.integration_state())
}

/// Why the speedup sweep could not be timed.
#[derive(Debug, thiserror::Error)]
pub enum SpeedupError {
    /// The sweep itself failed.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::StudyError),
    /// The scratch folder could not be made.
    #[error(transparent)]
    Run(#[from] harness::error::Error),
    /// Some of its cells failed (their errors are in their summary rows).
    #[error("{failed} of the speedup sweep's cells failed")]
    CellsFailed {
        /// How many.
        failed: usize,
    },
}

impl From<scenario::Error> for SpeedupError {
    fn from(e: scenario::Error) -> SpeedupError {
        SpeedupError::Run(e.into())
    }
}

/// The sweep speedup: `cells` copies of `ls`'s scenario (one short execution each) on one
/// worker, then on every core, into a temporary folder.
pub fn sweep_speedup(
    ls: &LoadedScenario,
    cells: usize,
) -> std::result::Result<(f64, f64, usize), SpeedupError> {
    use crate::sweep::{Cell, Options, Plan};
    let plan = Plan {
        name: "bench".into(),
        description: "cargo xtask bench: the sweep's speedup".into(),
        param_columns: vec!["copy".into()],
        cells: (0..cells)
            .map(|i| Cell {
                index: i,
                id: format!("{}__copy={i}", ls.name),
                scenario: ls.name.clone(),
                file: ls.file.clone(),
                params: vec![("copy".into(), i.to_string())],
                overrides: vec![
                    ("wiping.executions".into(), toml::Value::Integer(1)),
                    ("wiping.periods".into(), toml::Value::Integer(3)),
                ],
            })
            .collect(),
        shard_by: None,
    };
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let dir = tempfile_dir("sweep")?;
    let time = |jobs: usize| -> std::result::Result<f64, SpeedupError> {
        let mut opts = Options::new(dir.join(format!("jobs{jobs}")));
        opts.jobs = Some(jobs);
        opts.force = true;
        let t = Instant::now();
        let r = crate::sweep::run(&plan, &opts)?;
        if !r.failed.is_empty() {
            return Err(SpeedupError::CellsFailed {
                failed: r.failed.len(),
            });
        }
        Ok(t.elapsed().as_secs_f64())
    };
    let one = time(1)?;
    let all = time(cores)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok((one, all, cores))
}

/// A scratch folder of this process's for `what`.
pub fn tempfile_dir(what: &str) -> Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("bench-perf-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| harness::error::Error::output(&dir, e))?;
    Ok(dir)
}

/// The mode a run went in, in words.
fn mode(c: &ChosenRun) -> String {
    match c.pipelined_ticks {
        (0, _) => "sequential".into(),
        (p, all) => format!(
            "{:.0} % of the ticks pipelined",
            100.0 * p as f64 / all.max(1) as f64
        ),
    }
}

/// The Markdown the command prints.
pub fn markdown(name: &str, m: &Measured) -> String {
    let mut s = String::new();
    let harness_rate = m.steps as f64 / m.harness_s;
    let bare_rate = m.steps as f64 / m.bare_s;
    let _ = writeln!(s, "# cargo xtask bench: `{name}`\n");
    let header = |keys: &[&str]| crate::sweep::table::markdown_header(keys, &[]);
    s.push_str(&header(&[
        "",
        "physics steps/s",
        "real-time factor",
        "wall (s)",
    ]));
    let _ = writeln!(
        s,
        "| harness (controller, sensors, records, checks) | {harness_rate:.0} | {:.1} | {:.3} |",
        m.sim_time_s / m.harness_s,
        m.harness_s
    );
    let c = &m.chosen;
    let _ = writeln!(
        s,
        "| harness, the driver's choice: {} | {:.0} | {:.1} | {:.3} |",
        mode(c),
        m.steps as f64 / c.wall_s,
        m.sim_time_s / c.wall_s,
        c.wall_s,
    );
    let _ = writeln!(
        s,
        "| harness with the method's commands replayed (its own parts alone) | {:.0} | {:.1} | {:.3} |",
        m.steps as f64 / m.own.wall_s,
        m.sim_time_s / m.own.wall_s,
        m.own.wall_s
    );
    let _ = writeln!(
        s,
        "| bare `mj_step` replay of the same controls | {bare_rate:.0} | {:.1} | {:.3} |",
        m.sim_time_s / m.bare_s,
        m.bare_s
    );
    let _ = writeln!(
        s,
        "\n**Harness speed / bare speed: {:.2} sequential, {:.2} in the driver's choice; {:.2} for the harness's own parts alone** (the driver's choice's time series {} the sequential run's, the replayed commands' {}; {} physics steps; the replay's end states differ from the harness's by at most {:.1e}, so it ran the same trajectory).\n",
        m.bare_s / m.harness_s,
        m.bare_s / c.wall_s,
        m.bare_s / m.own.wall_s,
        if c.same_records { "byte for byte" } else { "DIFFERS from" },
        if m.own.same_records { "byte for byte" } else { "DIFFERS from" },
        m.steps,
        m.end_state_difference
    );
    let _ = writeln!(
        s,
        "The same replay with the drawn-only geoms the simulation leaves out put back (`Scene::drawing`, interleaved execution by execution): {:.3} s, **the simulated model's step {:.2} of its cost**; its end states differ from the harness's by at most {:.1e}.\n",
        m.drawn.0,
        m.bare_s / m.drawn.0,
        m.drawn.1
    );
    loaded_markdown(&mut s, m);
    let total: f64 = m.tick_us.iter().sum();
    s.push_str(&header(&["part of the control tick", "µs", "share"]));
    for (phase, us) in Phase::ALL.iter().zip(m.tick_us) {
        let _ = writeln!(s, "| {phase:?} | {us:.2} | {:.0} % |", 100.0 * us / total);
    }
    let _ = writeln!(s, "| total | {total:.2} | |");
    if let Some((one, all, cores)) = m.sweep {
        let _ = writeln!(
            s,
            "\nSweep of short copies: {one:.2} s on 1 worker, {all:.2} s on {cores}: speedup {:.2} on {cores} cores.",
            one / all
        );
    }
    s
}

/// The rows and the ratio of the runs under load.
fn loaded_markdown(s: &mut String, m: &Measured) {
    let header = |keys: &[&str]| crate::sweep::table::markdown_header(keys, &[]);
    if let Some(l) = &m.loaded {
        s.push_str(&header(&[
            "with a busy process on each core",
            "physics steps/s",
            "wall (s)",
        ]));
        let _ = writeln!(
            *s,
            "| sequential | {:.0} | {:.3} |",
            m.steps as f64 / l.sequential_s,
            l.sequential_s
        );
        let _ = writeln!(
            *s,
            "| the driver's choice: {} | {:.0} | {:.3} |",
            mode(&l.chosen),
            m.steps as f64 / l.chosen.wall_s,
            l.chosen.wall_s
        );
        let _ = writeln!(
            *s,
            "\n**Under load ({} busy processes, {LOADED_REPEATS} pairs of runs one after the other): the driver's choice at {:.2} of sequential**, the pairs' median ({:.2} to {:.2}; its time series {} the sequential run's).\n",
            l.busy,
            l.ratio.0,
            l.ratio.1,
            l.ratio.2,
            if l.chosen.same_records { "byte for byte" } else { "DIFFERS from" },
        );
    } else {
        s.push_str(
            "\n(No busy processes could be started (`yes`): the loaded rows are missing.)\n\n",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The replay is the method's run without the method's computation: on a randomised
    /// world under the realistic sensing, two executions (learning between them), the
    /// driver fed the recorded commands writes the method's time series byte for byte.
    #[test]
    fn the_replayed_commands_write_the_methods_time_series() {
        let method = controllers::wiping::Method::CcdmpLwpr;
        let (file, mut overrides) =
            crate::report::cell_inputs(method, "wipe_rotating", 1, None).unwrap();
        overrides.push(("wiping.executions".into(), toml::Value::Integer(2)));
        overrides.push(("wiping.periods".into(), toml::Value::Integer(3)));
        let ls = scenario::load_with_overrides(&file, &overrides).unwrap();
        let dir = tempfile_dir("own-test").unwrap();
        let run = harness_run(
            &ls,
            Pipelining::Sequential,
            &mut (),
            &dir.join("sequential.csv"),
        )
        .unwrap();
        assert!(run.summary.stopped.is_none(), "{:?}", run.summary.stopped);
        let replay = Replay::record(&ls).unwrap();
        assert_eq!(replay.executions(), 2, "two executions recorded");
        let own = own_run(&ls, &replay, &dir).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(own.same_records, "the replay wrote another time series");
    }

    #[test]
    fn a_phase_indexes_its_place_in_the_tick() {
        for (i, p) in Phase::ALL.iter().enumerate() {
            assert_eq!(*p as usize, i, "{p:?}");
        }
    }
}
