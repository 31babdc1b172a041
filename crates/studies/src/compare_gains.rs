//! Gain comparison across inclinations (`bench compare-gains`): named gain sets (dotted-path
//! overrides) x surface conditions x inclinations, run as one sweep, reported as a
//! Markdown table (rows: gain sets; columns: inclinations; cells: converged force RMSE with
//! the periods to converge), a CSV and an SVG plot (RMSE against inclination, one line per
//! gain set), under `results/compare-gains/`.
//!
//! ```toml
//! description = "..."
//! scenario = "press_10N_30deg"            # base scenario (name or path relative to this file)
//! inclination_path = "surface.tilt_deg"   # the field the inclinations set
//! inclinations = [0.0, 45.0, { deg = 90.0, scenario = "press_10N_90deg" }]
//! rmse_metrics = ["converged_rmse", "force_rmse"]   # the first column present is used
//! periods_metric = "periods_to_converge"            # "-" where absent
//! [overrides]                              # every cell
//! [surfaces.perceived]                     # surface conditions: name -> overrides
//! [surfaces.unknown]
//! max_inclination_deg = 20.0               # reserved key: skip steeper inclinations
//! "surface.perceived" = false
//! [gain_sets.default]                      # gain sets: name -> overrides
//! "press.kp" = 2.0e-4
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::sweep::spec::{check_paths, flatten, format_value, resolve_scenario, sanitize_id};
use crate::sweep::{Cell, CellStatus, Plan, StudyError, Table};
use scenario::Override;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    #[serde(default)]
    description: String,
    scenario: String,
    #[serde(default = "default_inclination_path")]
    inclination_path: String,
    inclinations: Vec<toml::Value>,
    #[serde(default = "default_rmse_metrics")]
    rmse_metrics: Vec<String>,
    #[serde(default = "default_periods_metric")]
    periods_metric: String,
    #[serde(default)]
    overrides: toml::Table,
    #[serde(default)]
    surfaces: BTreeMap<String, toml::Table>,
    gain_sets: BTreeMap<String, toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InclinationEntry {
    deg: f64,
    #[serde(default)]
    scenario: Option<String>,
    #[serde(default)]
    overrides: toml::Table,
}

fn default_inclination_path() -> String {
    "surface.tilt_deg".into()
}
fn default_rmse_metrics() -> Vec<String> {
    vec!["converged_rmse".into(), "force_rmse".into()]
}
fn default_periods_metric() -> String {
    "periods_to_converge".into()
}

/// A comparison to run: the sweep plan and how to read its summary.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The cells (gain set x surface x inclination).
    pub plan: Plan,
    /// Gain set names, in order.
    pub gain_sets: Vec<String>,
    /// Surface condition names, in order.
    pub surfaces: Vec<String>,
    /// Inclinations (deg), in order.
    pub inclinations: Vec<f64>,
    /// RMSE columns, the first present is used.
    pub rmse_metrics: Vec<String>,
    /// Periods-to-converge column.
    pub periods_metric: String,
}

/// The default spec, `scenarios/sweeps/compare-gains.toml`.
pub fn default_spec() -> PathBuf {
    scenario::project_root()
        .join("scenarios")
        .join("sweeps")
        .join("compare-gains.toml")
}

/// Reads a compare-gains spec. Errors name the file and the field.
pub fn load(spec: &Path) -> Result<Comparison, StudyError> {
    let text = std::fs::read_to_string(spec).map_err(|e| StudyError::io(spec, e))?;
    let sf: SpecFile =
        toml::from_str(&text).map_err(|e| StudyError::spec(spec, e.to_string().trim_end()))?;
    let dir = spec.parent().unwrap_or(Path::new("."));
    let base = resolve_scenario(dir, &sf.scenario);
    check_fields(spec, &sf, &base)?;
    let incl = inclinations(spec, dir, &sf.inclinations, &base)?;
    let mut surfaces = sf.surfaces.clone();
    if surfaces.is_empty() {
        surfaces.insert("perceived".into(), toml::Table::new());
    }
    // `max_inclination_deg` in a surface table limits the inclinations it is run at (an
    // unknown surface far steeper than the trained one is not a meaningful experiment).
    let max_incl = take_max_inclinations(spec, &mut surfaces)?;
    let common = flat(&sf.overrides);
    // Every path must exist in the scenarios used.
    check_all_paths(spec, &sf, &incl, &common, &surfaces)?;
    let label = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    let cells = build_cells(&sf, &surfaces, &max_incl, &incl, &common, &label);
    Ok(Comparison {
        plan: Plan {
            name: "compare-gains".into(),
            description: sf.description,
            param_columns: vec![
                "gain_set".into(),
                "surface".into(),
                sf.inclination_path.clone(),
            ],
            cells,
            shard_by: None,
        },
        gain_sets: sf.gain_sets.keys().cloned().collect(),
        surfaces: surfaces.keys().cloned().collect(),
        inclinations: incl.iter().map(|(d, _, _)| *d).collect(),
        rmse_metrics: sf.rmse_metrics,
        periods_metric: sf.periods_metric,
    })
}

/// An inclination of the spec: degrees, the scenario file run at it and its own overrides.
type Inclination = (f64, PathBuf, Vec<Override>);

/// The overrides of a table, flattened to dotted paths.
fn flat(t: &toml::Table) -> Vec<Override> {
    let mut v = Vec::new();
    flatten(t, "", &mut v);
    v
}

/// Checks that the base scenario exists and that the lists are not empty.
fn check_fields(spec: &Path, sf: &SpecFile, base: &Path) -> Result<(), StudyError> {
    if !base.is_file() {
        return Err(StudyError::spec(
            spec,
            format!(
                "field `scenario`: `{}` not found ({})",
                sf.scenario,
                base.display()
            ),
        ));
    }
    if sf.gain_sets.is_empty() {
        return Err(StudyError::spec(spec, "field `gain_sets`: no gain set"));
    }
    if sf.inclinations.is_empty() {
        return Err(StudyError::spec(
            spec,
            "field `inclinations`: the list is empty",
        ));
    }
    if sf.rmse_metrics.is_empty() {
        return Err(StudyError::spec(
            spec,
            "field `rmse_metrics`: the list is empty",
        ));
    }
    // A misspelt metric would silently fall back to the next one, or show `-` everywhere.
    let known = crate::regress::metric_columns();
    let named = sf
        .rmse_metrics
        .iter()
        .map(|m| ("rmse_metrics", m))
        .chain(std::iter::once(("periods_metric", &sf.periods_metric)));
    for (field, m) in named {
        if !known.contains(m) {
            let hint = scenario::invalid::did_you_mean(m, &known)
                .map(|k| format!("; did you mean `{k}`?"))
                .unwrap_or_default();
            return Err(StudyError::spec(
                spec,
                format!("field `{field}`: `{m}` is not a metric of the runner's summary{hint}"),
            ));
        }
    }
    Ok(())
}

/// Reads the `inclinations` list: a number (the base scenario) or a table with `deg` and
/// optionally its own `scenario` and `overrides`.
fn inclinations(
    spec: &Path,
    dir: &Path,
    list: &[toml::Value],
    base: &Path,
) -> Result<Vec<Inclination>, StudyError> {
    let mut incl: Vec<Inclination> = Vec::new();
    for (i, v) in list.iter().enumerate() {
        let e = inclination_entry(spec, i, v)?;
        let file = match &e.scenario {
            Some(s) => {
                let f = resolve_scenario(dir, s);
                if !f.is_file() {
                    return Err(StudyError::spec(
                        spec,
                        format!(
                            "field `inclinations[{i}].scenario`: `{s}` not found ({})",
                            f.display()
                        ),
                    ));
                }
                f
            }
            None => base.to_path_buf(),
        };
        let mut ov = Vec::new();
        flatten(&e.overrides, "", &mut ov);
        incl.push((e.deg, file, ov));
    }
    Ok(incl)
}

/// Parses entry `i` of the `inclinations` list.
fn inclination_entry(
    spec: &Path,
    i: usize,
    v: &toml::Value,
) -> Result<InclinationEntry, StudyError> {
    match v {
        toml::Value::Float(f) => Ok(InclinationEntry {
            deg: *f,
            scenario: None,
            overrides: toml::Table::new(),
        }),
        toml::Value::Integer(n) => Ok(InclinationEntry {
            deg: *n as f64,
            scenario: None,
            overrides: toml::Table::new(),
        }),
        toml::Value::Table(_) => v.clone().try_into().map_err(|e: toml::de::Error| {
            StudyError::spec(
                spec,
                format!("field `inclinations[{i}]`: {}", e.to_string().trim_end()),
            )
        }),
        other => Err(StudyError::spec(
            spec,
            format!("field `inclinations[{i}]`: expected a number or a table, got {other}"),
        )),
    }
}

/// Removes the reserved `max_inclination_deg` key from every surface table and returns
/// the limits by surface name.
fn take_max_inclinations(
    spec: &Path,
    surfaces: &mut BTreeMap<String, toml::Table>,
) -> Result<BTreeMap<String, f64>, StudyError> {
    let mut max_incl: BTreeMap<String, f64> = BTreeMap::new();
    for (n, t) in surfaces.iter_mut() {
        if let Some(v) = t.remove("max_inclination_deg") {
            let m = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| {
                    StudyError::spec(
                        spec,
                        format!("field `surfaces.{n}.max_inclination_deg` must be a number"),
                    )
                })?;
            max_incl.insert(n.clone(), m);
        }
    }
    Ok(max_incl)
}

/// Checks that every overridden path (and the inclination path) exists in each scenario
/// the inclinations use.
fn check_all_paths(
    spec: &Path,
    sf: &SpecFile,
    incl: &[Inclination],
    common: &[Override],
    surfaces: &BTreeMap<String, toml::Table>,
) -> Result<(), StudyError> {
    let mut files: Vec<&PathBuf> = incl.iter().map(|(_, f, _)| f).collect();
    files.dedup();
    for file in files {
        let mut paths: Vec<(String, toml::Value, String)> = vec![(
            sf.inclination_path.clone(),
            toml::Value::Float(incl[0].0),
            "inclination_path".into(),
        )];
        paths.extend(
            common
                .iter()
                .map(|(p, v)| (p.clone(), v.clone(), format!("overrides.\"{p}\""))),
        );
        for (n, t) in surfaces {
            paths.extend(
                flat(t)
                    .into_iter()
                    .map(|(p, v)| (p.clone(), v, format!("surfaces.{n}.\"{p}\""))),
            );
        }
        for (n, t) in &sf.gain_sets {
            paths.extend(
                flat(t)
                    .into_iter()
                    .map(|(p, v)| (p.clone(), v, format!("gain_sets.{n}.\"{p}\""))),
            );
        }
        check_paths(spec, file, &paths)?;
    }
    Ok(())
}

/// The cells: gain set x surface x inclination, skipping inclinations steeper than a
/// surface's `max_inclination_deg`.
fn build_cells(
    sf: &SpecFile,
    surfaces: &BTreeMap<String, toml::Table>,
    max_incl: &BTreeMap<String, f64>,
    incl: &[Inclination],
    common: &[Override],
    label: &str,
) -> Vec<Cell> {
    let mut cells = Vec::new();
    for (g, gt) in &sf.gain_sets {
        for (s, st) in surfaces {
            for (deg, file, own) in incl {
                if max_incl.get(s).is_some_and(|m| deg > m) {
                    continue;
                }
                let deg_v = toml::Value::Float(*deg);
                let mut overrides = common.to_vec();
                overrides.extend(flat(st));
                overrides.extend(own.iter().cloned());
                overrides.extend(flat(gt));
                overrides.push((sf.inclination_path.clone(), deg_v.clone()));
                let id = sanitize_id(&format!(
                    "{g}__{s}__{}={}",
                    sf.inclination_path,
                    format_value(&deg_v)
                ));
                cells.push(Cell {
                    index: cells.len(),
                    id,
                    scenario: file
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_else(|| label.to_string()),
                    file: file.clone(),
                    params: vec![
                        ("gain_set".into(), g.clone()),
                        ("surface".into(), s.clone()),
                        (sf.inclination_path.clone(), format_value(&deg_v)),
                    ],
                    overrides,
                });
            }
        }
    }
    cells
}

/// One point of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Gain set.
    pub gain_set: String,
    /// Surface condition.
    pub surface: String,
    /// Inclination (deg).
    pub inclination_deg: f64,
    /// The RMSE (NaN when the cell failed or the column is empty).
    pub rmse: f64,
    /// Periods to converge, when the summary has the column.
    pub periods: Option<String>,
    /// How the cell ended.
    pub status: CellStatus,
}

/// What a comparison produced.
#[derive(Debug, Clone)]
pub struct GainComparison {
    /// The RMSE column used.
    pub rmse_metric: String,
    /// The points, in cell order.
    pub points: Vec<Point>,
    /// The Markdown table.
    pub markdown: String,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Runs the comparison (every cell, always fresh) into `out` and writes
/// `compare-gains.md`, `compare-gains.csv` and `rmse_vs_inclination.svg` there.
pub fn run(
    c: &Comparison,
    out: &Path,
    jobs: Option<usize>,
    progress: bool,
    replace: harness::output::folder::Replace,
) -> Result<GainComparison, StudyError> {
    let how = crate::study::How {
        replace,
        shard: None,
        // Every cell, always fresh.
        force: true,
        jobs,
        progress,
        timeseries: true,
        keep_records: Vec::new(),
    };
    crate::study::conduct(c, out, &how)
}

impl crate::study::Study for Comparison {
    type Outcome = GainComparison;
    const KIND: &'static str = "compare-gains";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<GainComparison, StudyError> {
        let report = sweeps.run("", &self.plan)?;
        judge(self, out, report)
    }
}

/// The comparison's points, table, CSV and figure from its finished sweep, written into
/// `out`.
fn judge(
    c: &Comparison,
    out: &Path,
    report: crate::sweep::Report,
) -> Result<GainComparison, StudyError> {
    let t = &report.table;
    // Per cell, the first RMSE column with a number (a column can be present but NaN for
    // a task that does not define it, e.g. `converged_rmse` for pressing).
    let finite = |r: usize, m: &str| {
        t.get(r, m)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite())
    };
    let mut used: Vec<String> = Vec::new();
    let mut points = Vec::new();
    for (r, cell) in c.plan.cells.iter().enumerate() {
        let status = t.status(r);
        let found = c
            .rmse_metrics
            .iter()
            .find_map(|m| finite(r, m).map(|v| (m.clone(), v)));
        let rmse = match (&found, status) {
            (Some((m, v)), CellStatus::Ok) => {
                if !used.contains(m) {
                    used.push(m.clone());
                }
                *v
            }
            _ => f64::NAN,
        };
        points.push(Point {
            gain_set: cell.params[0].1.clone(),
            surface: cell.params[1].1.clone(),
            inclination_deg: cell.params[2].1.parse().unwrap_or(f64::NAN),
            rmse,
            periods: finite(r, &c.periods_metric).map(|v| format!("{v}")),
            status,
        });
    }
    let rmse_metric = if used.is_empty() {
        c.rmse_metrics[0].clone()
    } else {
        used.join("/")
    };
    let markdown = markdown(c, &rmse_metric, &points);
    let md = out.join("compare-gains.md");
    crate::sweep::table::write_atomic(&md, markdown.as_bytes())?;
    let csv_file = out.join("compare-gains.csv");
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                p.gain_set.clone(),
                p.surface.clone(),
                format!("{}", p.inclination_deg),
                format!("{}", p.rmse),
                p.periods.clone().unwrap_or_default(),
                p.status.to_string(),
            ]
        })
        .collect();
    Table {
        header: [
            "gain_set",
            "surface",
            "inclination_deg",
            rmse_metric.as_str(),
            c.periods_metric.as_str(),
            "status",
        ]
        .iter()
        .map(std::string::ToString::to_string)
        .collect(),
        rows,
    }
    .write_atomic(&csv_file)?;
    let svg = out.join("rmse_vs_inclination.svg");
    plot(&rmse_metric, &points, &svg)?;
    Ok(GainComparison {
        rmse_metric,
        points,
        markdown,
        files: vec![report.summary_file, md, csv_file, svg],
    })
}

fn row_labels(c: &Comparison) -> Vec<(String, String, String)> {
    let mut v = Vec::new();
    for g in &c.gain_sets {
        for s in &c.surfaces {
            let label = if c.surfaces.len() > 1 {
                format!("{g} ({s})")
            } else {
                g.clone()
            };
            v.push((g.clone(), s.clone(), label));
        }
    }
    v
}

/// The Markdown table: rows gain sets (x surfaces), columns inclinations, cells
/// `RMSE (periods)`.
pub fn markdown(c: &Comparison, rmse_metric: &str, points: &[Point]) -> String {
    let mut s = format!(
        "{} (N) by inclination, with {} in parentheses (\"-\": not measured; \"fail\": the cell failed; \"n/a\": not run)\n\n| gain set |",
        rmse_metric, c.periods_metric
    );
    for d in &c.inclinations {
        s.push_str(&format!(" {d} deg |"));
    }
    s.push_str("\n|---|");
    for _ in &c.inclinations {
        s.push_str("---|");
    }
    s.push('\n');
    for (g, surf, label) in row_labels(c) {
        s.push_str(&format!("| {label} |"));
        for d in &c.inclinations {
            let p = points
                .iter()
                .find(|p| p.gain_set == g && p.surface == surf && p.inclination_deg == *d);
            let cell = match p {
                Some(p) if p.status != CellStatus::Ok => format!("fail ({})", p.status),
                Some(p) => format!(
                    "{} ({})",
                    short(p.rmse),
                    p.periods.as_deref().unwrap_or("-")
                ),
                None => "n/a".into(),
            };
            s.push_str(&format!(" {cell} |"));
        }
        s.push('\n');
    }
    s
}

/// Three significant digits, in scientific notation below 0.01.
fn short(v: f64) -> String {
    if v.is_finite() && v.abs() < 0.01 && v != 0.0 {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// The series of a comparison's plot, in the order the points first name them: a gain set
/// and a surface condition each, with the gain set's index (its hue and marker shape) and
/// the surface's (solid or dashed, filled or open markers).
fn plot_series(points: &[Point]) -> Vec<(String, String, usize, usize)> {
    let (mut gains, mut surfaces) = (Vec::<&str>::new(), Vec::<&str>::new());
    let mut series = Vec::new();
    fn index<'a>(names: &mut Vec<&'a str>, name: &'a str) -> usize {
        names.iter().position(|n| *n == name).unwrap_or_else(|| {
            names.push(name);
            names.len() - 1
        })
    }
    for p in points {
        let g = index(&mut gains, p.gain_set.as_str());
        let s = index(&mut surfaces, p.surface.as_str());
        if !series.iter().any(|&(_, _, sg, ss)| (sg, ss) == (g, s)) {
            series.push((p.gain_set.clone(), p.surface.clone(), g, s));
        }
    }
    series
}

/// The plot's RMSE range (a factor 2 beyond the positive values) and inclination range
/// (3 % beyond the points).
fn plot_ranges(points: &[Point]) -> ((f64, f64), (f64, f64)) {
    let (lo, hi) = points
        .iter()
        .filter(|p| p.rmse.is_finite() && p.rmse > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.rmse), b.max(p.rmse))
        });
    let y = if lo.is_finite() {
        (lo / 2.0, hi * 2.0)
    } else {
        (1e-4, 1.0)
    };
    let (x0, x1) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.inclination_deg), b.max(p.inclination_deg))
        });
    let x = match (x0.is_finite(), x1 > x0) {
        (true, true) => (x0 - 0.03 * (x1 - x0), x1 + 0.03 * (x1 - x0)),
        (true, false) => (x0 - 1.0, x0 + 1.0),
        _ => (0.0, 1.0),
    };
    (y, x)
}

/// `rmse_vs_inclination.svg`: the RMSE against the inclination on a log axis (labelled at
/// 1-2-5 steps), one line per gain set and surface condition: each gain set one hue and
/// one marker shape, its first surface condition (perceived) solid with filled markers,
/// the others (unknown) dashed with open markers in a lighter shade; the legend in a
/// column beside the plot. Points whose RMSE is not a positive number are left out.
pub fn plot(rmse_metric: &str, points: &[Point], file: &Path) -> Result<(), StudyError> {
    use harness::figure::{self, Dashes, Entry, Line, Mark, Shape};
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| StudyError::io(file, e.to_string());
    let finite = |p: &&Point| p.rmse.is_finite() && p.rmse > 0.0;
    let ((lo, hi), (x0, x1)) = plot_ranges(points);
    let series = plot_series(points);
    let several = series.iter().any(|s| s.3 > 0);
    let (labelled, minor) = figure::log_ticks(lo, hi);
    let (width, height) = (800 + figure::LEGEND_WIDTH, 520);
    let mut svg = String::new();
    let mut dashes = Dashes::default();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (area, side) = root.split_horizontally(800);
        let mut chart = ChartBuilder::on(&area)
            .caption(
                format!("{rmse_metric} against inclination"),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(
                x0..x1,
                (lo..hi)
                    .log_scale()
                    .with_key_points(labelled)
                    .with_light_points(minor),
            )
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .axis_desc_style(("sans-serif", 15))
            .label_style(("sans-serif", 13))
            .x_desc("inclination (deg)")
            .y_desc(format!("{rmse_metric} (N, log scale)"))
            .x_label_formatter(&|v| figure::tick_label(*v))
            .y_label_formatter(&|v| figure::tick_label(*v))
            .draw()
            .map_err(|e| err(&e))?;
        let mut entries = Vec::new();
        for (g, surf, gi, si) in &series {
            let base = figure::hue(*gi);
            let (colour, line) = if *si == 0 {
                (base, Line::Solid)
            } else {
                (figure::lighter(base, 0.35), Line::Dashed)
            };
            let mark = Mark {
                shape: Shape::nth(*gi),
                filled: *si == 0,
                size: 4,
            };
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(finite)
                .filter(|p| &p.gain_set == g && &p.surface == surf)
                .map(|p| (p.inclination_deg, p.rmse))
                .collect();
            if line == Line::Solid {
                chart
                    .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                    .map_err(|e| err(&e))?;
            } else {
                let px: Vec<(i32, i32)> = pts.iter().map(|p| chart.backend_coord(p)).collect();
                dashes.polyline(&px, colour, 2);
            }
            chart
                .draw_series(pts.iter().map(|&p| figure::marker(mark, p, colour)))
                .map_err(|e| err(&e))?;
            entries.push(Entry {
                label: if several {
                    format!("{g} ({surf})")
                } else {
                    g.clone()
                },
                color: colour,
                line,
                width: 2,
                mark: Some(mark),
            });
        }
        figure::legend(&side, &entries, &mut dashes).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    figure::write_svg(file, &dashes.finish(svg)).map_err(|e| StudyError::io(file, e))
}
