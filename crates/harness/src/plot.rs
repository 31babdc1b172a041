//! `plot.svg`. A wiping run's: force against target and the coupling term over time with
//! the period and execution boundaries (like the paper's Fig. 4 and 5), the RMSE of every
//! period, the learned coupling against the surface height, and, where the surface moves,
//! its tilt and shift over time. A press run's: the force against the target over time
//! (and the surface's motion where it moves). Each panel's legend stands in a column
//! beside it ([`crate::figure`]); executions are numbered from 1.

use std::path::Path;

use plotters::prelude::*;

use crate::figure::{self, Area, Dashes};
use crate::metrics::PeriodRow;
use crate::record::TickRecord;

mod panels;

/// The plot draws at most this many ticks (3.3 MB of them, 200 bytes each): about 16 s at
/// 1 kHz tick by tick, more than the figure's 1200 pixels can show; a longer run is thinned.
pub const MAX_PLOTTED_TICKS: usize = 16_384;

/// The ticks the plot draws, in memory bounded by [`MAX_PLOTTED_TICKS`] however long the
/// run: every tick until the bound, then of each run of `stride` consecutive ticks the one
/// whose contact force is farthest from the target (the stride doubles each time the
/// bound is reached), so a force spike is never thinned away.
#[derive(Debug, Clone)]
pub struct PlotTicks {
    kept: Vec<TickRecord>,
    stride: usize,
    /// The present run of ticks: its farthest tick and how many it has seen.
    pending: Option<(TickRecord, usize)>,
}

impl Default for PlotTicks {
    fn default() -> Self {
        PlotTicks {
            kept: Vec::with_capacity(MAX_PLOTTED_TICKS),
            stride: 1,
            pending: None,
        }
    }
}

/// How far a tick's contact force is from the target (N; NaN counts as nearest).
fn force_deviation(r: &TickRecord) -> f64 {
    let d = (r.force_contact - r.force_target).abs();
    if d.is_nan() {
        -1.0
    } else {
        d
    }
}

/// The farther of two ticks from the target force (the earlier on a tie).
fn farther(a: TickRecord, b: TickRecord) -> TickRecord {
    if force_deviation(&b) > force_deviation(&a) {
        b
    } else {
        a
    }
}

impl PlotTicks {
    /// The ticks kept, in order, the unfinished stride's farthest tick last.
    pub fn into_ticks(mut self) -> Vec<TickRecord> {
        if let Some((r, _)) = self.pending.take() {
            self.kept.push(r);
        }
        self.kept
    }

    /// Every `stride`-th tick drawn: 1 until the run outgrew the bound.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Halves the kept ticks (each pair to its farther tick) and doubles the stride.
    fn thin(&mut self) {
        let n = self.kept.len() / 2;
        for i in 0..n {
            self.kept[i] = farther(self.kept[2 * i], self.kept[2 * i + 1]);
        }
        if self.kept.len() % 2 == 1 {
            self.kept[n] = self.kept[self.kept.len() - 1];
            self.kept.truncate(n + 1);
        } else {
            self.kept.truncate(n);
        }
        self.stride *= 2;
    }
}

impl crate::record::RecordSink for PlotTicks {
    fn record(&mut self, r: &TickRecord) {
        let (best, seen) = match self.pending.take() {
            Some((best, seen)) => (farther(best, *r), seen + 1),
            None => (*r, 1),
        };
        if seen < self.stride {
            self.pending = Some((best, seen));
            return;
        }
        if self.kept.len() >= MAX_PLOTTED_TICKS {
            self.thin();
        }
        self.kept.push(best);
    }
}

/// A run as its figure shows it.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// The figure's title (the scenario's name).
    pub title: &'a str,
    /// The ticks drawn ([`PlotTicks::into_ticks`]).
    pub ticks: &'a [TickRecord],
    /// Whether the surface moves (`SurfaceMotion::moves`): a panel draws its tilt and shift.
    pub surface_moves: bool,
    /// The wiping method (`None` for a press run or a caller's controller): the coupling
    /// panel is drawn for a method with a coupling term, the learned coupling against the
    /// height for one that learns it.
    pub method: Option<controllers::wiping::Method>,
}

/// Width of the figure (px), its legend column included.
const WIDTH: u32 = 1200;

/// One time axis across executions, with the period and execution boundaries on it.
struct Timeline {
    /// Time of every record (s).
    time: Vec<f64>,
    /// Where the period changes within an execution (s).
    boundaries: Vec<f64>,
    /// Start of every execution (s), and its number from 0.
    exec_starts: Vec<(f64, u32)>,
}

/// The ranges the panels share.
struct Ranges {
    /// End of the time axis (s).
    t_end: f64,
    /// Target force (N).
    target: f64,
    /// Top of the force axis (N).
    f_max: f64,
    /// Smallest coupling term (K·m).
    c_lo: f64,
    /// Largest coupling term (K·m).
    c_hi: f64,
}

/// What every panel of one figure reads.
struct Data<'a> {
    /// The ticks.
    records: &'a [TickRecord],
    /// Their times on one axis.
    tl: Timeline,
    /// The shared ranges.
    ranges: Ranges,
    /// Whether executions are laid end to end (wiping) or there is one (press).
    wiping: bool,
}

impl Data<'_> {
    /// The time axis' title.
    fn time_desc(&self) -> &'static str {
        if self.wiping {
            "time across executions (s)"
        } else {
            "time (s)"
        }
    }
}

/// A panel: its plotting area and its legend column.
type Panel<'a> = (Area<'a>, Area<'a>);

/// Draws a wiping run into an SVG file: force, coupling, RMSE per period, coupling against
/// height and, where the surface moves, its motion.
pub fn draw_wiping(path: &Path, run: &Run<'_>, periods: &[PeriodRow]) -> crate::error::Result<()> {
    let d = data(run.ticks, true);
    let coupling = run
        .method
        .is_none_or(controllers::wiping::Method::has_coupling);
    let learned = run.method.is_none_or(controllers::wiping::Method::learns);
    let n = 2 + usize::from(coupling) + usize::from(learned) + usize::from(run.surface_moves);
    figure_file(path, run.title, n, 300, |panels, dashes| {
        let mut next = panels.iter();
        let mut panel = || {
            next.next()
                .ok_or_else(|| figure::DrawError::new("a panel too few"))
        };
        panels::force(panel()?, &d, dashes)?;
        if coupling {
            panels::coupling(panel()?, &d)?;
        }
        panels::period_rmse(panel()?, periods, d.ranges.target, dashes)?;
        if learned {
            panels::coupling_vs_height(panel()?, &d)?;
        }
        if run.surface_moves {
            panels::motion(panel()?, &d)?;
        }
        Ok(())
    })
}

/// Draws a press run (or a wiping run stopped before its first period) into an SVG file:
/// the force against the target over time and, where the surface moves, its motion.
pub fn draw_press(path: &Path, run: &Run<'_>) -> crate::error::Result<()> {
    let d = data(run.ticks, false);
    let n = if run.surface_moves { 2 } else { 1 };
    figure_file(path, run.title, n, 420, |panels, dashes| {
        panels::force(&panels[0], &d, dashes)?;
        if run.surface_moves {
            panels::motion(&panels[1], &d)?;
        }
        Ok(())
    })
}

/// The timeline and ranges of `records`.
fn data(records: &[TickRecord], wiping: bool) -> Data<'_> {
    let tl = timeline(records);
    let ranges = axis_ranges(records, &tl.time);
    Data {
        records,
        tl,
        ranges,
        wiping,
    }
}

/// A figure of `n` panels of `panel_h` px under `title`, drawn by `draw` and written to
/// `path` with its dashed lines.
fn figure_file(
    path: &Path,
    title: &str,
    n: usize,
    panel_h: u32,
    draw: impl FnOnce(&[Panel<'_>], &mut Dashes) -> Result<(), figure::DrawError>,
) -> crate::error::Result<()> {
    let err = |e: figure::DrawError| crate::error::Error::output(path, e);
    let mut svg = String::new();
    let mut dashes = Dashes::default();
    {
        let size = (WIDTH, panel_h * n as u32 + 40);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| err(figure::DrawError::new(e)))?;
        let root = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| err(figure::DrawError::new(e)))?;
        let panels: Vec<Panel<'_>> = root
            .split_evenly((n, 1))
            .into_iter()
            .map(|p| p.split_horizontally(WIDTH - figure::LEGEND_WIDTH))
            .collect();
        draw(&panels, &mut dashes).map_err(err)?;
        root.present().map_err(|e| err(figure::DrawError::new(e)))?;
    }
    figure::write_svg(path, &dashes.finish(svg)).map_err(|e| crate::error::Error::output(path, e))
}

/// Lays the executions end to end on one time axis.
fn timeline(records: &[TickRecord]) -> Timeline {
    let mut time = Vec::with_capacity(records.len());
    let (mut offset, mut last_t, mut last_exec) = (0.0, 0.0, u32::MAX);
    let mut boundaries = Vec::new();
    let mut exec_starts = Vec::new();
    let mut last_period = 0;
    for r in records {
        if r.execution != last_exec {
            if last_exec != u32::MAX {
                offset += last_t;
            }
            exec_starts.push((offset, r.execution));
            last_exec = r.execution;
            last_period = 0;
        }
        if r.period != last_period {
            boundaries.push(offset + r.t);
            last_period = r.period;
        }
        last_t = r.t;
        time.push(offset + r.t);
    }
    Timeline {
        time,
        boundaries,
        exec_starts,
    }
}

/// The axis ranges from the records and their times on the [`Timeline`].
fn axis_ranges(records: &[TickRecord], time: &[f64]) -> Ranges {
    let t_end = time.last().copied().unwrap_or(1.0).max(1e-3);
    let target = records.first().map_or(0.0, |r| r.force_target);
    let f_max = records
        .iter()
        .map(|r| r.force_contact.max(r.force_sensor))
        .filter(|v| v.is_finite())
        .fold(target * 1.5, f64::max)
        .min(target * 4.0)
        .max(1e-3);
    let (c_lo, c_hi) = records
        .iter()
        .flat_map(|r| [r.coupling, r.coupling_predicted])
        .filter(|v| v.is_finite())
        .fold((0.0f64, 1e-6f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    Ranges {
        t_end,
        target,
        f_max,
        c_lo,
        c_hi,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::RecordSink;

    fn tick(i: usize, force: f64) -> TickRecord {
        TickRecord {
            t: i as f64 * 1e-3,
            force_target: 5.0,
            force_contact: force,
            ..Default::default()
        }
    }

    #[test]
    fn a_short_run_is_drawn_tick_by_tick() {
        let mut p = PlotTicks::default();
        for i in 0..MAX_PLOTTED_TICKS {
            p.record(&tick(i, 5.0));
        }
        assert_eq!(p.stride(), 1);
        assert_eq!(p.into_ticks().len(), MAX_PLOTTED_TICKS);
    }

    /// Ten times the bound: the buffer stays within it, in order, and keeps a one-tick
    /// spike wherever it falls.
    #[test]
    fn a_long_run_is_thinned_within_the_bound_and_keeps_its_spike() {
        for spike in [0, 7, 77_777, 10 * MAX_PLOTTED_TICKS - 1] {
            let mut p = PlotTicks::default();
            for i in 0..10 * MAX_PLOTTED_TICKS {
                p.record(&tick(
                    i,
                    if i == spike {
                        50.0
                    } else {
                        5.0 + 1e-3 * (i % 3) as f64
                    },
                ));
            }
            assert_eq!(p.stride(), 16, "doubled until 10 x the bound fits");
            let kept = p.into_ticks();
            assert!(kept.len() <= MAX_PLOTTED_TICKS, "{}", kept.len());
            assert!(kept.len() >= MAX_PLOTTED_TICKS / 2, "{}", kept.len());
            assert!(kept.windows(2).all(|w| w[0].t < w[1].t), "in order");
            assert!(
                kept.iter().any(|r| r.force_contact == 50.0),
                "the spike at tick {spike} is drawn"
            );
        }
    }
}
