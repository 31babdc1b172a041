//! `plot.svg`: force against target and the coupling term over time with the period
//! boundaries (like the paper's Fig. 4 and 5), and the RMSE of every period.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::metrics::PeriodRow;
use crate::record::TickRecord;

/// The plot draws at most this many ticks (3 MB of them, 184 bytes each): about 16 s at 1 kHz tick by
/// tick, more than the figure's 1200 pixels can show; a longer run is thinned.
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

/// A panel of the figure.
type Panel<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// One time axis across executions, with the period and execution boundaries on it.
struct Timeline {
    /// Time of every record (s).
    time: Vec<f64>,
    /// Where the period changes within an execution (s).
    boundaries: Vec<f64>,
    /// Start of every execution (s).
    exec_starts: Vec<f64>,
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

/// Draws the run into an SVG file.
pub fn draw(
    path: &Path,
    title: &str,
    records: &[TickRecord],
    periods: &[PeriodRow],
) -> crate::error::Result<()> {
    let err = |e: String| crate::error::Error::output(path, e);
    let tl = timeline(records);
    let ranges = axis_ranges(records, &tl.time);

    let root = SVGBackend::new(path, (1200, 1280)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((4, 1));

    draw_force(&panels[0], path, records, &tl, &ranges)?;
    draw_coupling(&panels[1], path, records, &tl, &ranges)?;
    draw_period_rmse(&panels[2], path, periods, ranges.target)?;
    draw_coupling_vs_height(&panels[3], path, records, &ranges)?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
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
            exec_starts.push(offset);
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
        .min(target * 4.0);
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

/// Panel 1: the contact and wrist-sensor normal force against the target.
fn draw_force(
    area: &Panel<'_>,
    path: &Path,
    records: &[TickRecord],
    tl: &Timeline,
    ranges: &Ranges,
) -> crate::error::Result<()> {
    let err = |e: String| crate::error::Error::output(path, e);
    let Ranges {
        t_end,
        target,
        f_max,
        ..
    } = *ranges;
    let (time, boundaries, exec_starts) = (&tl.time, &tl.boundaries, &tl.exec_starts);
    let boundary_style = BLACK.mix(0.25);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .caption(
            "normal force (MuJoCo contact, wrist sensor) and target",
            ("sans-serif", 16),
        )
        .build_cartesian_2d(0.0..t_end, 0.0..f_max)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("time across executions (s)")
        .y_desc("force (N)")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for &b in boundaries {
        chart
            .draw_series(LineSeries::new([(b, 0.0), (b, f_max)], boundary_style))
            .map_err(|e| err(e.to_string()))?;
    }
    for &s in exec_starts.iter().skip(1) {
        chart
            .draw_series(LineSeries::new(
                [(s, 0.0), (s, f_max)],
                BLACK.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
    }
    chart
        .draw_series(LineSeries::new(
            time.iter()
                .zip(records)
                .map(|(&t, r)| (t, r.force_sensor.clamp(0.0, f_max))),
            GREEN.mix(0.6),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("wrist sensor")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], GREEN));
    chart
        .draw_series(LineSeries::new(
            time.iter()
                .zip(records)
                .map(|(&t, r)| (t, r.force_contact.clamp(0.0, f_max))),
            BLUE,
        ))
        .map_err(|e| err(e.to_string()))?
        .label("contact (MuJoCo)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(LineSeries::new(
            [(0.0, target), (t_end, target)],
            RED.stroke_width(2),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("target")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Panel 2: the coupling term and its learned part, one line per execution.
fn draw_coupling(
    area: &Panel<'_>,
    path: &Path,
    records: &[TickRecord],
    tl: &Timeline,
    ranges: &Ranges,
) -> crate::error::Result<()> {
    let err = |e: String| crate::error::Error::output(path, e);
    let Ranges {
        t_end, c_lo, c_hi, ..
    } = *ranges;
    let (time, boundaries) = (&tl.time, &tl.boundaries);
    let boundary_style = BLACK.mix(0.25);
    let pad = 0.05 * (c_hi - c_lo);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .caption(
            "coupling term C (eq. 4-6): total and learned (LWPR) part",
            ("sans-serif", 16),
        )
        .build_cartesian_2d(0.0..t_end, (c_lo - pad)..(c_hi + pad))
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("time across executions (s)")
        .y_desc("C (K·m)")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for &b in boundaries {
        chart
            .draw_series(LineSeries::new([(b, c_lo), (b, c_hi)], boundary_style))
            .map_err(|e| err(e.to_string()))?;
    }
    // One line per execution and quantity, so the gaps between executions stay gaps.
    let mut first = true;
    for exec in crate::metrics::split_executions(records) {
        let start = exec.as_ptr() as usize - records.as_ptr() as usize;
        let start = start / std::mem::size_of::<TickRecord>();
        let t = &time[start..start + exec.len()];
        for (learned, colour) in [(false, BLUE), (true, MAGENTA)] {
            let pts = t.iter().zip(exec).filter_map(|(&t, r)| {
                let v = if learned {
                    r.coupling_predicted
                } else {
                    r.coupling
                };
                v.is_finite().then_some((t, v))
            });
            let series = chart
                .draw_series(LineSeries::new(pts, colour))
                .map_err(|e| err(e.to_string()))?;
            if first {
                series
                    .label(if learned { "learned C(u)" } else { "C" })
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour));
            }
        }
        first = false;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Panel 3: the force RMSE of every period, with a line at 10 % of the target.
fn draw_period_rmse(
    area: &Panel<'_>,
    path: &Path,
    periods: &[PeriodRow],
    target: f64,
) -> crate::error::Result<()> {
    let err = |e: String| crate::error::Error::output(path, e);
    let n = periods.len().max(1) as f64;
    let r_max = periods
        .iter()
        .map(|p| p.force_rmse)
        .filter(|v| v.is_finite())
        .fold(0.2 * target, f64::max)
        .min(2.0 * target);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .caption(
            "force RMSE per period (contact force); dashed: 10 % of the target",
            ("sans-serif", 16),
        )
        .build_cartesian_2d(0.5..n + 0.5, 0.0..r_max * 1.05)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("period (across executions)")
        .y_desc("RMSE (N)")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(LineSeries::new(
            [(0.5, 0.1 * target), (n + 0.5, 0.1 * target)],
            RED.mix(0.6),
        ))
        .map_err(|e| err(e.to_string()))?;
    let pts: Vec<(f64, f64)> = periods
        .iter()
        .enumerate()
        .map(|(i, p)| ((i + 1) as f64, p.force_rmse.min(r_max)))
        .collect();
    chart
        .draw_series(LineSeries::new(pts.clone(), BLUE))
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
        .map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Panel 4: the learned coupling against the surface height at the contact point.
fn draw_coupling_vs_height(
    area: &Panel<'_>,
    path: &Path,
    records: &[TickRecord],
    ranges: &Ranges,
) -> crate::error::Result<()> {
    let err = |e: String| crate::error::Error::output(path, e);
    let Ranges { c_lo, c_hi, .. } = *ranges;
    // The learned coupling against the true height of the contact point over the
    // leader frame's plane, last execution: a surface that rises needs less pressing.
    let last = crate::metrics::split_executions(records)
        .last()
        .copied()
        .unwrap_or(&[]);
    let pts: Vec<(f64, f64)> = last
        .iter()
        .step_by(5)
        .filter(|r| {
            r.period > 0 && r.surface_height.is_finite() && r.coupling_predicted.is_finite()
        })
        .map(|r| (r.surface_height * 1e3, r.coupling_predicted))
        .collect();
    let (h_lo, h_hi) = pts
        .iter()
        .fold((-1.0f64, 1.0f64), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)));
    let (y_lo, y_hi) = pts
        .iter()
        .fold((c_lo, c_hi), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .caption(
            "learned C(u) against the surface height at the contact point (last execution)",
            ("sans-serif", 16),
        )
        .build_cartesian_2d(h_lo..h_hi, y_lo..y_hi)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("height of the true surface over the leader frame's plane (mm)")
        .y_desc("learned C (K·m)")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(
            pts.iter()
                .map(|&p| Circle::new(p, 2, MAGENTA.mix(0.5).filled())),
        )
        .map_err(|e| err(e.to_string()))?;
    Ok(())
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
