//! What every figure of the benchmark shares (`plot.svg`, `rmse_vs_inclination.svg`,
//! `converged_rmse.svg`): one hue per family of series, a marker shape per series, the
//! legend in a column of its own beside the plotting area (never on the data), dashed
//! lines as SVG dashes (`stroke-dasharray`, which plotters does not write: they are added
//! to its SVG text), and 1-2-5 ticks for a log axis.

use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// The dash of a dashed line: 7 px drawn, 4 px gap.
pub const DASH: &str = "7,4";

/// Width of a figure's legend column (px).
pub const LEGEND_WIDTH: u32 = 250;

/// Ten distinct hues (Tableau 10): series `i` of a family takes hue `i`.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The `i`-th hue of [`PALETTE`] (repeating after ten).
pub fn hue(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// `c` mixed with white: `amount` 0 leaves it, 1 is white.
pub fn lighter(c: RGBColor, amount: f64) -> RGBColor {
    let mix = |v: u8| (f64::from(v) + (255.0 - f64::from(v)) * amount).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// How a series' line is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line {
    /// A solid line.
    Solid,
    /// A dashed line ([`DASH`]).
    Dashed,
    /// No line (points only).
    None,
}

/// A marker's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A circle.
    Circle,
    /// A square.
    Square,
    /// A triangle, point up.
    Triangle,
    /// A diamond.
    Diamond,
    /// An upright cross.
    Cross,
}

impl Shape {
    /// The shapes in the order series take them.
    pub const ALL: [Shape; 5] = [
        Shape::Circle,
        Shape::Square,
        Shape::Triangle,
        Shape::Diamond,
        Shape::Cross,
    ];

    /// The `i`-th shape (repeating after five).
    pub fn nth(i: usize) -> Shape {
        Shape::ALL[i % Shape::ALL.len()]
    }
}

/// A marker: its shape, whether it is filled, its half-size (px).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mark {
    /// The shape.
    pub shape: Shape,
    /// Filled, or drawn as an outline.
    pub filled: bool,
    /// Half its size (px).
    pub size: i32,
}

/// The marker `mark` in `color` at `at` (any coordinate: a chart's, or pixels).
pub fn marker<C>(mark: Mark, at: C, color: RGBColor) -> Marker<C> {
    Marker { at, mark, color }
}

/// A marker as plotters draws it ([`marker`]).
#[derive(Debug, Clone)]
pub struct Marker<C> {
    at: C,
    mark: Mark,
    color: RGBColor,
}

impl<'b, C> PointCollection<'b, C> for &'b Marker<C> {
    type Point = &'b C;
    type IntoIter = std::iter::Once<&'b C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend, C> Drawable<DB> for Marker<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _parent_dim: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let (s, filled) = (self.mark.size, self.mark.filled);
        let style = self.color.stroke_width(2);
        let at = |pts: &[(i32, i32)]| -> Vec<BackendCoord> {
            pts.iter().map(|&(dx, dy)| (x + dx, y + dy)).collect()
        };
        let outline = |pts: &[(i32, i32)]| -> Vec<BackendCoord> {
            let mut v = at(pts);
            v.push(v[0]);
            v
        };
        let t = s + 1;
        match self.mark.shape {
            Shape::Circle => backend.draw_circle((x, y), s as u32, &style, filled),
            Shape::Square => backend.draw_rect((x - s, y - s), (x + s, y + s), &style, filled),
            Shape::Triangle | Shape::Diamond => {
                let pts: &[(i32, i32)] = if self.mark.shape == Shape::Triangle {
                    &[(0, -t), (t, s), (-t, s)]
                } else {
                    &[(0, -t), (t, 0), (0, t), (-t, 0)]
                };
                if filled {
                    backend.fill_polygon(at(pts), &style)
                } else {
                    backend.draw_path(outline(pts), &style)
                }
            }
            Shape::Cross => {
                backend.draw_path(at(&[(-s, -s), (s, s)]), &style)?;
                backend.draw_path(at(&[(-s, s), (s, -s)]), &style)
            }
        }
    }
}

/// Dashed lines, kept as SVG text and added to the figure's SVG when it is finished
/// ([`Dashes::finish`]): plotters draws no `stroke-dasharray`.
#[derive(Debug, Default)]
pub struct Dashes(Vec<String>);

impl Dashes {
    /// A dashed polyline through `points` (backend pixels), `width` px wide.
    pub fn polyline(&mut self, points: &[(i32, i32)], color: RGBColor, width: u32) {
        if points.len() < 2 {
            return;
        }
        let mut pts = String::new();
        for (x, y) in points {
            let _ = write!(pts, "{x},{y} ");
        }
        self.0.push(format!(
            r##"<polyline fill="none" stroke="#{:02X}{:02X}{:02X}" stroke-width="{width}" stroke-dasharray="{DASH}" points="{}"/>"##,
            color.0,
            color.1,
            color.2,
            pts.trim_end()
        ));
    }

    /// `svg` (plotters' finished text) with the dashed lines drawn last, on top.
    pub fn finish(self, mut svg: String) -> String {
        let at = svg.rfind("</svg>").unwrap_or(svg.len());
        svg.insert_str(at, &(self.0.join("\n") + "\n"));
        svg
    }
}

/// One entry of a legend.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The text.
    pub label: String,
    /// The colour.
    pub color: RGBColor,
    /// The line's kind.
    pub line: Line,
    /// The line's width (px).
    pub width: u32,
    /// The marker, if the series has one.
    pub mark: Option<Mark>,
}

impl Entry {
    /// A solid line of `width` px, without marker.
    pub fn line(label: impl Into<String>, color: RGBColor, width: u32) -> Entry {
        Entry {
            label: label.into(),
            color,
            line: Line::Solid,
            width,
            mark: None,
        }
    }
}

/// A drawing area of an SVG figure.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Why a figure could not be drawn: plotters' error, kept as its text (plotters' errors
/// borrow the backend and are not `'static`, so they cannot be a `#[source]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(String);

impl DrawError {
    /// Plotters' (or any drawing library's) error `e`.
    pub fn new(e: impl std::fmt::Display) -> DrawError {
        DrawError(e.to_string())
    }
}

/// Draws `entries` in `area` (a column beside the plot), top down, the sample line and
/// marker on the left of each label; dashed samples go to `dashes`.
pub fn legend(area: &Area<'_>, entries: &[Entry], dashes: &mut Dashes) -> Result<(), DrawError> {
    let e = |e: DrawingAreaErrorKind<_>| DrawError::new(e);
    let (base_x, base_y) = area.get_base_pixel();
    let row = 20;
    let top = 30;
    for (i, entry) in entries.iter().enumerate() {
        let y = top + row * i as i32;
        let (x0, x1) = (10, 40);
        match entry.line {
            Line::Solid => area
                .draw(&PathElement::new(
                    vec![(x0, y), (x1, y)],
                    entry.color.stroke_width(entry.width),
                ))
                .map_err(e)?,
            Line::Dashed => dashes.polyline(
                &[(base_x + x0, base_y + y), (base_x + x1, base_y + y)],
                entry.color,
                entry.width,
            ),
            Line::None => {}
        }
        if let Some(mark) = entry.mark {
            area.draw(&marker(mark, ((x0 + x1) / 2, y), entry.color))
                .map_err(e)?;
        }
        area.draw(&Text::new(
            entry.label.clone(),
            (x1 + 8, y - 7),
            ("sans-serif", 14).into_font().color(&BLACK),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// The ticks of a log axis over `lo..hi` (both positive): the labelled ones at 1-2-5 steps
/// per decade (every decade when that gives more than 12, 1-9 when it gives fewer than
/// 3), and the minor ones at every 1-9 multiple.
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let within = |m: &[f64]| -> Vec<f64> {
        let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let mut v = Vec::new();
        for d in d0..=d1 {
            for &k in m {
                let x = k * 10f64.powi(d);
                // Rounded to the decimal digits it has, so 0.3 is 0.3, not 0.30000000000000004.
                let x = format!("{x:.*e}", 0).parse::<f64>().unwrap_or(x);
                if x >= lo * (1.0 - 1e-9) && x <= hi * (1.0 + 1e-9) {
                    v.push(x);
                }
            }
        }
        v
    };
    let all: Vec<f64> = (1..=9).map(f64::from).collect();
    let minor = within(&all);
    let mut labelled = within(&[1.0, 2.0, 5.0]);
    if labelled.len() > 12 {
        labelled = within(&[1.0]);
    } else if labelled.len() < 3 {
        labelled = minor.clone();
    }
    (labelled, minor)
}

/// A tick's text: at most three significant digits, no trailing zeros (0.005, 0.2, 1, 20).
pub fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Writes `svg` to `path` atomically ([`crate::output::write_atomic`]).
pub fn write_svg(path: &Path, svg: &str) -> std::io::Result<()> {
    crate::output::write_atomic(path, svg.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_axis_has_at_least_three_labels() {
        let (l, minor) = log_ticks(0.05, 2.0);
        assert_eq!(l, [0.05, 0.1, 0.2, 0.5, 1.0, 2.0]);
        assert!(minor.len() > l.len());
        let (l, _) = log_ticks(0.3, 0.9);
        assert!(l.len() >= 3, "{l:?}");
        let (l, _) = log_ticks(1e-4, 10.0);
        assert!(l.len() >= 3 && l.len() <= 12, "{l:?}");
        assert_eq!(tick_label(0.005), "0.005");
        assert_eq!(tick_label(0.2), "0.2");
        assert_eq!(tick_label(1.0), "1");
        assert_eq!(tick_label(20.0), "20");
        assert_eq!(tick_label(0.30000000000000004), "0.3");
    }
}
