//! `bench robustness`: the spec's wiping methods (five as shipped) against the wrist
//! sensor's noise and latency.
//!
//! Runs the sweep `scenarios/sweeps/robustness.toml` (method x Gaussian wrist noise
//! 0-1 N x wrist latency 0-20 ms on the default scenario, the rest of the realistic
//! sensing as shipped), then writes `robustness.md` (per method and latency: the converged
//! RMSE at each noise level, or why the run stopped) and `robustness.svg` (one panel per
//! latency: converged RMSE against noise, one line per method; a run that did not stay
//! stable is a cross on the panel's top edge). A run *stays stable* when it completes
//! every execution: no force-limit stop and no unstable simulation.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::sweep::{self, CellStatus, StudyError, Table};

/// The sweep's columns for the three axes.
const METHOD: &str = "wiping.method";
const NOISE: &str = "sensing.wrist.noise_force_n";
const LATENCY: &str = "sensing.wrist.latency_ms";

/// The spec run by `bench robustness`.
pub fn default_spec() -> PathBuf {
    scenario::project_root().join("scenarios/sweeps/robustness.toml")
}

/// One cell of the sweep, as read from its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Method name.
    pub method: String,
    /// Wrist noise (N, standard deviation).
    pub noise_n: f64,
    /// Wrist latency (ms).
    pub latency_ms: f64,
    /// Converged RMSE (N); NaN when the run did not complete.
    pub converged_rmse: f64,
    /// Why the run stopped; empty when it stayed stable.
    pub stopped: String,
}

/// Reads the points from a robustness sweep's summary.
pub fn points(t: &Table) -> Vec<Point> {
    let num = |r: usize, c: &str| {
        t.get(r, c)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (0..t.rows.len())
        .map(|r| {
            let ok = t.status(r) == CellStatus::Ok;
            let stopped = if ok {
                String::new()
            } else {
                let e = t.get(r, "error").unwrap_or("");
                if e.is_empty() { "did not run" } else { e }.to_string()
            };
            Point {
                method: t.get(r, METHOD).unwrap_or("").to_string(),
                noise_n: num(r, NOISE),
                latency_ms: num(r, LATENCY),
                converged_rmse: if ok {
                    num(r, "converged_rmse")
                } else {
                    f64::NAN
                },
                stopped,
            }
        })
        .collect()
}

fn axis(points: &[Point], f: impl Fn(&Point) -> f64) -> Vec<f64> {
    let mut v: Vec<f64> = points.iter().map(f).filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn methods(points: &[Point]) -> Vec<String> {
    sweep::table::distinct(points.iter().map(|p| p.method.clone()))
}

/// The Markdown table: one row per method and latency, one column per noise level.
pub fn markdown(points: &[Point]) -> String {
    let noises = axis(points, |p| p.noise_n);
    let latencies = axis(points, |p| p.latency_ms);
    let mut s = String::from(
        "# Robustness to the wrist sensor\n\nConverged RMSE (N, MuJoCo's contact force, last three periods of the last execution) on `wipe_incline_10deg_unknown`, by wrist noise (standard deviation) and latency; every other sensor as in the realistic preset. `stopped` means the run did not stay stable (force limit or unstable simulation).\n\n",
    );
    let columns: Vec<String> = noises.iter().map(|n| format!("noise {n} N")).collect();
    s.push_str(&sweep::table::markdown_header(
        &["method", "latency (ms)"],
        &columns,
    ));
    for m in methods(points) {
        for l in &latencies {
            let _ = write!(s, "| {m} | {l} |");
            for n in &noises {
                let cell = points
                    .iter()
                    .find(|p| p.method == m && p.noise_n == *n && p.latency_ms == *l);
                let text = match cell {
                    None => "-".to_string(),
                    Some(p) if !p.stopped.is_empty() => "stopped".to_string(),
                    Some(p) => format!("{:.3}", p.converged_rmse),
                };
                let _ = write!(s, " {text} |");
            }
            s.push('\n');
        }
    }
    let stopped: Vec<&Point> = points.iter().filter(|p| !p.stopped.is_empty()).collect();
    if !stopped.is_empty() {
        s.push_str("\nRuns that did not stay stable:\n\n");
        for p in stopped {
            let _ = writeln!(
                s,
                "- {} at {} N, {} ms: {}",
                p.method, p.noise_n, p.latency_ms, p.stopped
            );
        }
    }
    s
}

/// The plot: one panel per latency, converged RMSE (log) against noise, a line per method.
pub fn plot(points: &[Point], file: &Path) -> Result<(), StudyError> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| StudyError::io(file, e.to_string());
    let latencies = axis(points, |p| p.latency_ms);
    let noises = axis(points, |p| p.noise_n);
    let x1 = noises.last().copied().unwrap_or(1.0).max(1e-3);
    let (lo, hi) = (0.01f64, 20.0f64);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let panels = root.split_evenly((1, latencies.len().max(1)));
        for (panel, latency) in panels.iter().zip(&latencies) {
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("wrist latency {latency} ms"), ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..x1, (lo..hi).log_scale())
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc("wrist noise (N)")
                .y_desc("converged RMSE (N)")
                .draw()
                .map_err(|e| err(&e))?;
            for (i, m) in methods(points).iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let mine: Vec<&Point> = points
                    .iter()
                    .filter(|p| &p.method == m && p.latency_ms == *latency)
                    .collect();
                let line: Vec<(f64, f64)> = mine
                    .iter()
                    .filter(|p| p.converged_rmse.is_finite())
                    .map(|p| (p.noise_n, p.converged_rmse.clamp(lo, hi)))
                    .collect();
                let series = chart
                    .draw_series(LineSeries::new(line, color.stroke_width(2)))
                    .map_err(|e| err(&e))?;
                if *latency == latencies[0] {
                    series.label(m.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
                let crosses = mine
                    .iter()
                    .filter(|p| !p.stopped.is_empty())
                    .map(|p| Cross::new((p.noise_n, hi * 0.8), 6, color.stroke_width(2)));
                chart.draw_series(crosses).map_err(|e| err(&e))?;
            }
            if *latency == latencies[0] {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperLeft)
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
                    .map_err(|e| err(&e))?;
            }
        }
        root.present().map_err(|e| err(&e))?;
    }
    crate::sweep::table::write_atomic(file, svg.as_bytes())
}

/// What `bench robustness` wrote.
pub struct RobustnessRun {
    /// `robustness.md`.
    pub markdown: String,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Cells that could not run at all (status `error`): id and reason. A run stopped by
    /// the force limit is a result, shown in the table, not a failure of the command.
    pub failed: Vec<(String, String)>,
}

/// Runs the robustness sweep of `spec` into `out` (finished cells are reused unless
/// `force`) and writes the table and the plot.
pub fn run(
    spec: &Path,
    out: &Path,
    force: bool,
    jobs: Option<usize>,
) -> Result<RobustnessRun, StudyError> {
    let study = Robustness(sweep::spec::load(spec)?);
    crate::study::conduct(&study, out, &crate::study::How::forced(force, jobs))
}

/// The robustness grid as a study: one sweep, its table and plot.
struct Robustness(sweep::Plan);

impl crate::study::Study for Robustness {
    type Outcome = RobustnessRun;
    const KIND: &'static str = "robustness";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<RobustnessRun, StudyError> {
        let report = sweeps.run("", &self.0)?;
        judge(out, &report.table)
    }
}

/// The robustness table and plot of a finished grid, written into `out`.
fn judge(out: &Path, t: &sweep::Table) -> Result<RobustnessRun, StudyError> {
    let failed = (0..t.rows.len())
        .filter(|&r| t.status(r) == CellStatus::Error)
        .map(|r| {
            (
                t.get(r, "cell").unwrap_or("").to_string(),
                t.get(r, "error").unwrap_or("").to_string(),
            )
        })
        .collect();
    let pts = points(t);
    let markdown = markdown(&pts);
    let md = out.join("robustness.md");
    sweep::table::write_atomic(&md, markdown.as_bytes())?;
    let svg = out.join("robustness.svg");
    plot(&pts, &svg)?;
    Ok(RobustnessRun {
        markdown,
        files: vec![out.join("summary.csv"), md, svg],
        failed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        let header = [
            "wiping.method",
            NOISE,
            LATENCY,
            "status",
            "error",
            "converged_rmse",
        ]
        .map(String::from)
        .to_vec();
        let row = |m: &str, n: &str, l: &str, st: &str, e: &str, c: &str| {
            [m, n, l, st, e, c].map(String::from).to_vec()
        };
        Table {
            header,
            rows: vec![
                row("ccdmp", "0", "0", "ok", "", "0.2"),
                row("ccdmp", "1", "0", "ok", "", "0.5"),
                row(
                    "ccdmp",
                    "0",
                    "20",
                    "failed",
                    "force limit 20.0 N exceeded",
                    "",
                ),
                row("ccdmp", "1", "20", "ok", "", "0.9"),
            ],
        }
    }

    #[test]
    fn the_table_shows_every_cell_and_names_the_unstable_ones() {
        let p = points(&table());
        assert_eq!(p.len(), 4);
        assert!(p[2].converged_rmse.is_nan() && p[2].stopped.contains("force limit"));
        let md = markdown(&p);
        assert!(md.contains("| ccdmp | 0 | 0.200 | 0.500 |"), "{md}");
        assert!(md.contains("| ccdmp | 20 | stopped | 0.900 |"), "{md}");
        assert!(md.contains("ccdmp at 0 N, 20 ms: force limit"), "{md}");
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("r.svg");
        plot(&p, &svg).unwrap();
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    }
}
