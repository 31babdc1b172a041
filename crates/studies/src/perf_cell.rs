//! A report cell's time, end to end and by part (`cargo xtask bench` prints it): the
//! scenario read and its world drawn, the model compiled, the controller learned from its
//! demonstration, the episode by the parts of its ticks (the rig and sensors, the
//! controller, the torques, the ground truth and records with the metrics, the physics),
//! and the folder written, for the cell exactly as the report runs it (its overrides, its
//! sequential loop, its destination).

use std::path::Path;
use std::time::{Duration, Instant};

use control_loop::Simulation;
use harness::episode::{Phase, Pipelining, Probe};
use scenario::Override;

use crate::sweep::StudyError;

/// Where a report cell's time went (s).
#[derive(Debug, Clone)]
pub struct CellTime {
    /// What was profiled (`method`, `case`).
    pub label: String,
    /// The scenario read, checked, its tuned values and its world drawn.
    pub load_s: f64,
    /// The scene compiled into a MuJoCo model at the world's values, and its data made.
    pub compile_s: f64,
    /// The controller built (its primitives learned from the demonstration).
    pub build_s: f64,
    /// The episode's ticks by part, in [`Phase::ALL`]'s order.
    pub phases_s: [f64; 5],
    /// The episode's other time (the executions' resets, the learning between them).
    pub episode_rest_s: f64,
    /// The results folder: staging, the files, the commit (the whole cell minus the parts
    /// above, run again as the report runs it).
    pub write_s: f64,
    /// The whole cell as the report runs it.
    pub total_s: f64,
    /// Physics steps.
    pub steps: usize,
}

/// Times each part of a tick.
struct Phases {
    time: [Duration; 5],
    last: Instant,
}

impl Probe for Phases {
    fn execution_started(&mut self, _sim: &Simulation) {
        self.last = Instant::now();
    }
    fn phase_ended(&mut self, phase: Phase) {
        let now = Instant::now();
        self.time[phase as usize] += now - self.last;
        self.last = now;
    }
}

/// Profiles the cell of `file` with `overrides` (`label` names it): each part once, then
/// the whole cell written into `dir` as the report writes it.
pub fn profile(
    label: &str,
    file: &Path,
    overrides: &[Override],
    dir: &Path,
) -> Result<CellTime, StudyError> {
    let t = Instant::now();
    let ls = scenario::load_with_overrides(file, overrides)?;
    let load_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mut ready = harness::Ready::new(ls.clone())?;
    let compile_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mut built = ready.scenario_controller()?;
    ready.task = built.plan;
    let build_s = t.elapsed().as_secs_f64();
    let mut probe = Phases {
        time: [Duration::ZERO; 5],
        last: Instant::now(),
    };
    let t = Instant::now();
    let run = ready.run_probed(&mut built.controller, None, &mut probe, &mut ())?;
    let episode_s = t.elapsed().as_secs_f64();
    let phases_s = probe.time.map(|d| d.as_secs_f64());
    let t = Instant::now();
    let dest = harness::Destination {
        path: Some(dir),
        replace: harness::output::folder::Replace::Any,
        writers: harness::output::Writers::Anyone,
        timeseries: false,
        figures: false,
        pipelining: Pipelining::Sequential,
        record_run: false,
    };
    let mut again = scenario::load_with_overrides(file, overrides)?;
    again.name.clone_from(&ls.name);
    harness::run_loaded_and_write_to(&again, &dest, None)?;
    let total_s = t.elapsed().as_secs_f64() + load_s;
    Ok(CellTime {
        label: label.to_string(),
        load_s,
        compile_s,
        build_s,
        phases_s,
        episode_rest_s: episode_s - phases_s.iter().sum::<f64>(),
        write_s: total_s - load_s - compile_s - build_s - episode_s,
        total_s,
        steps: run.summary.steps,
    })
}

/// The report's cells `cargo xtask bench` profiles: `ccdmp_lwpr` on a main case and on its
/// physics stress, seed 1.
pub fn report_cells(dir: &Path) -> Result<Vec<CellTime>, StudyError> {
    use controllers::wiping::Method;
    let physics = crate::report::STRESSES
        .iter()
        .find(|s| s.suffix == "_physics")
        .expect("the report has a physics stress");
    let mut v = Vec::new();
    for (case, stress) in [("wipe_rotating", None), ("wipe_rotating", Some(physics))] {
        let (file, overrides) = crate::report::cell_inputs(Method::CcdmpLwpr, case, 1, stress)?;
        let label = format!(
            "ccdmp_lwpr, {case}{}, seed 1",
            stress.map_or("", |s| s.suffix)
        );
        v.push(profile(
            &label,
            &file,
            &overrides,
            &dir.join(v.len().to_string()),
        )?);
    }
    Ok(v)
}

/// Every method's controller tick on the report's cell of `wipe_rotating`, seed 1 (µs per
/// tick, the mean over the run), beside the physics' (`cargo xtask bench`): the budget a
/// method's tick spends against the step it controls.
pub fn method_ticks(dir: &Path) -> Result<Vec<(String, f64, f64)>, StudyError> {
    let mut v = Vec::new();
    for m in controllers::wiping::Method::ALL {
        let (file, overrides) = crate::report::cell_inputs(m, "wipe_rotating", 1, None)?;
        let c = profile(m.name(), &file, &overrides, &dir.join(m.name()))?;
        let ticks = c.steps.max(1) as f64;
        v.push((
            m.name().to_string(),
            c.phases_s[1] * 1e6 / ticks,
            c.phases_s[4] * 1e6 / ticks,
        ));
    }
    Ok(v)
}

/// A method's controller tick may cost at most this fraction of the physics step it
/// controls. Under the realistic sensing the pipelined driver runs the tick and its record
/// (about 0.2 of a step) on a second core beside the step, hidden only while both end
/// before the step does; half a step leaves room for the record and for the machine's
/// noise (the runs of one binary spread by up to 40 %).
pub const TICK_BUDGET: f64 = 0.5;

/// [`method_ticks`] as a markdown table, each tick against [`TICK_BUDGET`].
pub fn method_markdown(rows: &[(String, f64, f64)]) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "| method (wipe_rotating, seed 1) | controller tick (µs) | physics step (µs) | tick / step | within {TICK_BUDGET} of the step |\n|---|---|---|---|---|\n",
    );
    for (m, tick, step) in rows {
        let ratio = tick / step;
        let within = if ratio <= TICK_BUDGET {
            "yes"
        } else {
            "**no**"
        };
        let _ = writeln!(s, "| {m} | {tick:.2} | {step:.2} | {ratio:.2} | {within} |");
    }
    s
}

/// A row of the breakdown: its name and its value in a cell (s).
type Row = (&'static str, fn(&CellTime) -> f64);

/// The breakdown as a markdown table, one column per cell.
pub fn markdown(cells: &[CellTime]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("| part of a report cell |");
    for c in cells {
        let _ = write!(s, " {} (s) | share |", c.label);
    }
    s.push_str("\n|---|");
    s.push_str(&"---|---|".repeat(cells.len()));
    s.push('\n');
    let rows: [Row; 11] = [
        ("scenario read, world drawn", |c| c.load_s),
        ("model compiled", |c| c.compile_s),
        ("controller learned", |c| c.build_s),
        ("rig, sensors (observe)", |c| c.phases_s[0]),
        ("controller ticks", |c| c.phases_s[1]),
        ("torques", |c| c.phases_s[2]),
        ("ground truth, records, metrics", |c| c.phases_s[3]),
        ("physics", |c| c.phases_s[4]),
        ("resets, learning between executions", |c| c.episode_rest_s),
        (
            "folder written (a second run's time less the first's)",
            |c| c.write_s,
        ),
        ("whole cell", |c| c.total_s),
    ];
    for (name, f) in rows {
        let _ = write!(s, "| {name} |");
        for c in cells {
            let v = f(c);
            if v < 0.0 {
                // The written run was the faster: the writing is under the runs' noise.
                let _ = write!(s, " {v:.3} | under the noise |");
            } else {
                let _ = write!(s, " {v:.3} | {:.0} % |", 100.0 * v / c.total_s);
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_over_half_the_step_is_named_over_the_budget() {
        let rows = [("a".to_string(), 4.0, 10.0), ("b".to_string(), 6.0, 10.0)];
        let md = method_markdown(&rows);
        assert!(md.contains("| a | 4.00 | 10.00 | 0.40 | yes |"), "{md}");
        assert!(md.contains("| b | 6.00 | 10.00 | 0.60 | **no** |"), "{md}");
    }

    #[test]
    fn a_writing_faster_than_nothing_is_named_noise_not_a_negative_share() {
        let cell = CellTime {
            label: "x".into(),
            load_s: 0.0,
            compile_s: 0.0,
            build_s: 0.0,
            phases_s: [0.0, 0.0, 0.0, 1.0, 0.0],
            episode_rest_s: 0.0,
            write_s: -0.5,
            total_s: 1.0,
            steps: 1,
        };
        let md = markdown(&[cell]);
        assert!(md.contains("| -0.500 | under the noise |"), "{md}");
        assert!(md.contains("| 1.000 | 100 % |"), "{md}");
        assert!(!md.contains("-50 %"), "{md}");
    }
}
