//! The panels of `plot.svg`, each with its legend in the column beside it.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{Data, Panel, Ranges};
use crate::figure::{self, hue, lighter, Dashes, DrawError, Entry, Line, Mark, Shape};
use crate::metrics::PeriodRow;
use crate::record::TickRecord;

/// A panel's result.
type R = Result<(), DrawError>;

/// Plotters' error.
fn s(e: impl std::fmt::Display) -> DrawError {
    DrawError::new(e)
}

/// Every caption's font.
const CAPTION: (&str, u32) = ("sans-serif", 16);
/// Every axis title's font.
const AXIS_TITLE: (&str, u32) = ("sans-serif", 14);
/// Every tick label's font.
const TICK: (&str, u32) = ("sans-serif", 12);

/// The contact force's colour.
const CONTACT: RGBColor = figure::PALETTE[0];
/// The wrist sensor's colour.
const SENSOR: RGBColor = figure::PALETTE[2];
/// The target's colour (and the 10 % line's).
const TARGET: RGBColor = figure::PALETTE[3];

/// A panel's chart in the house style: the margins, the caption, the ranges, the axis
/// titles (x, y) and tick labels without a trailing ".0", its mesh drawn.
fn chart<'a, 'b>(
    area: &'a figure::Area<'b>,
    caption: &str,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_title, y_title): (&str, &str),
) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, DrawError>
{
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(20)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .caption(caption, CAPTION)
        .build_cartesian_2d(x, y)
        .map_err(s)?;
    chart
        .configure_mesh()
        .axis_desc_style(AXIS_TITLE)
        .label_style(TICK)
        .x_desc(x_title)
        .y_desc(y_title)
        .x_label_formatter(&|v| figure::tick_label(*v))
        .y_label_formatter(&|v| figure::tick_label(*v))
        .draw()
        .map_err(s)?;
    Ok(chart)
}

/// The label of execution `e` (0-based in the records): numbered from 1.
fn execution_label(e: u32) -> String {
    format!("execution {}", e + 1)
}

/// The records of each execution with their times on the timeline.
fn executions<'a>(d: &'a Data<'_>) -> Vec<(&'a [f64], &'a [TickRecord])> {
    let mut start = 0;
    crate::metrics::split_executions(d.records)
        .into_iter()
        .map(|exec| {
            let t = &d.tl.time[start..start + exec.len()];
            start += exec.len();
            (t, exec)
        })
        .collect()
}

/// Panel 1: the contact and wrist-sensor normal force against the target, the period
/// boundaries and each execution's start, labelled with its number.
pub(super) fn force(panel: &Panel<'_>, d: &Data<'_>, dashes: &mut Dashes) -> R {
    let (area, side) = panel;
    let Ranges {
        t_end,
        target,
        f_max,
        ..
    } = d.ranges;
    let mut chart = chart(
        area,
        "normal force (MuJoCo contact, wrist sensor) and target",
        (0.0..t_end, 0.0..f_max),
        (d.time_desc(), "force (N)"),
    )?;
    let boundary = BLACK.mix(0.25);
    for &b in &d.tl.boundaries {
        chart
            .draw_series(LineSeries::new([(b, 0.0), (b, f_max)], boundary))
            .map_err(s)?;
    }
    for &(t0, e) in &d.tl.exec_starts {
        if t0 > 0.0 {
            chart
                .draw_series(LineSeries::new(
                    [(t0, 0.0), (t0, f_max)],
                    BLACK.stroke_width(2),
                ))
                .map_err(s)?;
        }
        if d.wiping {
            let label = EmptyElement::at((t0, f_max))
                + Text::new(execution_label(e), (5, 4), ("sans-serif", 13));
            chart.draw_series(std::iter::once(label)).map_err(s)?;
        }
    }
    for (colour, width, pick) in [
        (
            lighter(SENSOR, 0.3),
            1,
            (|r: &TickRecord| r.force_sensor) as fn(&_) -> f64,
        ),
        (CONTACT, 1, |r: &TickRecord| r.force_contact),
    ] {
        let pts =
            d.tl.time
                .iter()
                .zip(d.records)
                .map(|(&t, r)| (t, pick(r).clamp(0.0, f_max)));
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(width)))
            .map_err(s)?;
    }
    chart
        .draw_series(LineSeries::new(
            [(0.0, target), (t_end, target)],
            TARGET.stroke_width(2),
        ))
        .map_err(s)?;
    let mut entries = vec![
        Entry::line("contact force (MuJoCo)", CONTACT, 2),
        Entry::line("wrist sensor", lighter(SENSOR, 0.3), 2),
        Entry::line(
            format!("target ({} N)", figure::tick_label(target)),
            TARGET,
            2,
        ),
    ];
    if d.wiping {
        entries.push(Entry::line("period boundary", lighter(BLACK, 0.75), 1));
        entries.push(Entry::line("execution start", BLACK, 2));
    }
    figure::legend(side, &entries, dashes)
}

/// Panel 2: the coupling term and its learned part, one line per execution.
pub(super) fn coupling(panel: &Panel<'_>, d: &Data<'_>) -> R {
    let (area, side) = panel;
    let Ranges {
        t_end, c_lo, c_hi, ..
    } = d.ranges;
    let pad = 0.05 * (c_hi - c_lo);
    let mut chart = chart(
        area,
        "coupling term C (eq. 4-6): total and learned (LWPR) part",
        (0.0..t_end, (c_lo - pad)..(c_hi + pad)),
        (d.time_desc(), "C (K·m)"),
    )?;
    for &b in &d.tl.boundaries {
        chart
            .draw_series(LineSeries::new([(b, c_lo), (b, c_hi)], BLACK.mix(0.25)))
            .map_err(s)?;
    }
    let (total, learned) = (hue(0), hue(4));
    // One line per execution and quantity, so the gaps between executions stay gaps.
    for (t, exec) in executions(d) {
        for (colour, pick) in [
            (total, (|r: &TickRecord| r.coupling) as fn(&_) -> f64),
            (learned, |r: &TickRecord| r.coupling_predicted),
        ] {
            let pts = t
                .iter()
                .zip(exec)
                .filter_map(|(&t, r)| pick(r).is_finite().then_some((t, pick(r))));
            chart.draw_series(LineSeries::new(pts, colour)).map_err(s)?;
        }
    }
    let entries = [
        Entry::line("C", total, 2),
        Entry::line("learned C(u)", learned, 2),
    ];
    figure::legend(side, &entries, &mut Dashes::default())
}

/// A count's tick label: the whole number, or nothing between whole numbers.
fn integer_label(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        String::new()
    }
}

/// Panel 3: the force RMSE of every period, counted across executions (integer ticks),
/// each execution's periods marked with its number, and a dashed line at 10 % of the target.
pub(super) fn period_rmse(
    panel: &Panel<'_>,
    periods: &[PeriodRow],
    target: f64,
    dashes: &mut Dashes,
) -> R {
    let (area, side) = panel;
    let n = periods.len().max(1) as f64;
    let r_max = periods
        .iter()
        .map(|p| p.force_rmse)
        .filter(|v| v.is_finite())
        .fold(0.2 * target, f64::max)
        .min(2.0 * target)
        .max(1e-6)
        * 1.05;
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(20)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .caption("force RMSE per period (contact force)", CAPTION)
        .build_cartesian_2d(0.5..n + 0.5, 0.0..r_max)
        .map_err(s)?;
    chart
        .configure_mesh()
        .axis_desc_style(AXIS_TITLE)
        .label_style(TICK)
        .x_desc("period, counted across executions")
        .y_desc("RMSE (N)")
        .y_label_formatter(&|v| figure::tick_label(*v))
        // At most one label per period, so plotters' 1-2-5 steps are whole periods; only
        // whole numbers are labelled.
        .x_labels(periods.len().clamp(1, 16))
        .x_label_formatter(&|x| integer_label(*x))
        .draw()
        .map_err(s)?;
    // Each execution's first period: a separator before it and the execution's number.
    for (i, p) in periods.iter().enumerate() {
        if i > 0 && periods[i - 1].execution == p.execution {
            continue;
        }
        let x = i as f64 + 0.5;
        if i > 0 {
            chart
                .draw_series(LineSeries::new(
                    [(x, 0.0), (x, r_max)],
                    BLACK.stroke_width(2),
                ))
                .map_err(s)?;
        }
        let label = EmptyElement::at((x, r_max))
            + Text::new(execution_label(p.execution), (5, 4), ("sans-serif", 13));
        chart.draw_series(std::iter::once(label)).map_err(s)?;
    }
    let ten = 0.1 * target;
    dashes.polyline(
        &[
            chart.backend_coord(&(0.5, ten)),
            chart.backend_coord(&(n + 0.5, ten)),
        ],
        TARGET,
        2,
    );
    let pts: Vec<(f64, f64)> = periods
        .iter()
        .enumerate()
        .map(|(i, p)| ((i + 1) as f64, p.force_rmse.min(r_max)))
        .collect();
    chart
        .draw_series(LineSeries::new(pts.clone(), CONTACT.stroke_width(2)))
        .map_err(s)?;
    let mark = Mark {
        shape: Shape::Circle,
        filled: true,
        size: 3,
    };
    chart
        .draw_series(pts.iter().map(|&p| figure::marker(mark, p, CONTACT)))
        .map_err(s)?;
    let entries = [
        Entry {
            mark: Some(mark),
            ..Entry::line("RMSE of the period", CONTACT, 2)
        },
        Entry {
            line: Line::Dashed,
            ..Entry::line(
                format!("10 % of the target ({} N)", figure::tick_label(ten)),
                TARGET,
                2,
            )
        },
        Entry::line("execution start", BLACK, 2),
    ];
    figure::legend(side, &entries, dashes)
}

/// Panel 4: the learned coupling against the surface height at the contact point, last
/// execution.
pub(super) fn coupling_vs_height(panel: &Panel<'_>, d: &Data<'_>) -> R {
    let (area, side) = panel;
    let Ranges { c_lo, c_hi, .. } = d.ranges;
    // The learned coupling against the true height of the contact point over the
    // leader frame's plane, last execution: a surface that rises needs less pressing.
    let last = crate::metrics::split_executions(d.records)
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
    let which = last.first().map_or_else(
        || "last execution".to_string(),
        |r| execution_label(r.execution),
    );
    let mut chart = chart(
        area,
        &format!("learned C(u) against the surface height at the contact point ({which})"),
        (h_lo..h_hi, y_lo..y_hi),
        (
            "height of the true surface over the leader frame's plane (mm)",
            "learned C (K·m)",
        ),
    )?;
    let colour = hue(4);
    chart
        .draw_series(
            pts.iter()
                .map(|&p| Circle::new(p, 2, colour.mix(0.5).filled())),
        )
        .map_err(s)?;
    let entries = [Entry {
        line: Line::None,
        mark: Some(Mark {
            shape: Shape::Circle,
            filled: true,
            size: 3,
        }),
        ..Entry::line("learned C(u), every 5th tick", colour, 1)
    }];
    figure::legend(side, &entries, &mut Dashes::default())
}

/// The last panel of a moving surface: the rig's true tilt (left axis) and shift along
/// the normal (right axis) over time, one line per execution.
pub(super) fn motion(panel: &Panel<'_>, d: &Data<'_>) -> R {
    let (area, side) = panel;
    let span = |pick: fn(&TickRecord) -> f64| {
        let (lo, hi) = d
            .records
            .iter()
            .map(pick)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if !lo.is_finite() {
            return (-1.0, 1.0);
        }
        let pad = (0.08 * (hi - lo)).max(0.5);
        (lo - pad, hi + pad)
    };
    let tilt = |r: &TickRecord| r.surface_tilt_deg;
    let shift = |r: &TickRecord| r.surface_shift_mm;
    let ((t_lo, t_hi), (s_lo, s_hi)) = (span(tilt), span(shift));
    let t_end = d.ranges.t_end;
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(8)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .right_y_label_area_size(55)
        .caption(
            "surface motion: the rig's true tilt and shift along the normal",
            CAPTION,
        )
        .build_cartesian_2d(0.0..t_end, t_lo..t_hi)
        .map_err(s)?
        .set_secondary_coord(0.0..t_end, s_lo..s_hi);
    chart
        .configure_mesh()
        .axis_desc_style(AXIS_TITLE)
        .label_style(TICK)
        .x_desc(d.time_desc())
        .y_desc("surface tilt (deg)")
        .x_label_formatter(&|v| figure::tick_label(*v))
        .y_label_formatter(&|v| figure::tick_label(*v))
        .draw()
        .map_err(s)?;
    chart
        .configure_secondary_axes()
        .axis_desc_style(AXIS_TITLE)
        .label_style(TICK)
        .y_desc("surface shift (mm)")
        .y_label_formatter(&|v| figure::tick_label(*v))
        .draw()
        .map_err(s)?;
    let (tilt_colour, shift_colour) = (hue(3), hue(0));
    for (t, exec) in executions(d) {
        let pts = |pick: fn(&TickRecord) -> f64| -> Vec<(f64, f64)> {
            t.iter().zip(exec).map(|(&t, r)| (t, pick(r))).collect()
        };
        chart
            .draw_series(LineSeries::new(pts(tilt), tilt_colour.stroke_width(2)))
            .map_err(s)?;
        chart
            .draw_secondary_series(LineSeries::new(pts(shift), shift_colour.stroke_width(2)))
            .map_err(s)?;
    }
    let entries = [
        Entry::line("tilt (left axis)", tilt_colour, 2),
        Entry::line("shift (right axis)", shift_colour, 2),
    ];
    figure::legend(side, &entries, &mut Dashes::default())
}
