//! The figures a paper could print (issue 23): every SVG parses as XML and carries its axis
//! titles, its legend entries (in a column beside the plot, not on the data) and its series
//! (polylines; a dashed line as an SVG `stroke-dasharray`); executions are numbered from 1.
//! Short runs: a wiping run's `plot.svg` on a still and on a moving surface, a press run's,
//! and the compare-gains plot drawn from made-up points (no sweep runs). With
//! `FIGURES_OUT=DIR` set, each figure is also copied there to be looked at.

use std::path::Path;

use scenario::{self, Override};
use studies::compare_gains::{self, Point};
use studies::sweep::CellStatus;

/// What a test reads of an SVG: its texts with their position and anchor, and its
/// polylines with their stroke, dash pattern and points.
struct Svg {
    /// Each `<text>`: its content (trimmed), x, y and `text-anchor`.
    texts: Vec<(String, f64, f64, String)>,
    /// Each `<polyline>`: its stroke, its `stroke-dasharray` (if any) and number of points.
    polylines: Vec<(String, Option<String>, usize)>,
    /// Every element's tag name (circles, rects, paths and polygons are markers).
    tags: Vec<String>,
}

impl Svg {
    /// Parses `path` (copied into `$FIGURES_OUT` as `name` when that is set).
    fn parse(path: &Path, name: &str) -> Svg {
        let text = std::fs::read_to_string(path).unwrap();
        if let Some(dir) = std::env::var_os("FIGURES_OUT") {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(Path::new(&dir).join(name), &text).unwrap();
        }
        let doc = roxmltree::Document::parse(&text)
            .unwrap_or_else(|e| panic!("{} is not well-formed XML: {e}", path.display()));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        let num = |n: &roxmltree::Node<'_, '_>, a: &str| {
            n.attribute(a).and_then(|v| v.parse().ok()).unwrap_or(0.0)
        };
        let mut svg = Svg {
            texts: Vec::new(),
            polylines: Vec::new(),
            tags: Vec::new(),
        };
        for n in root.descendants().filter(roxmltree::Node::is_element) {
            let tag = n.tag_name().name().to_string();
            match tag.as_str() {
                "text" => svg.texts.push((
                    n.text().unwrap_or("").trim().to_string(),
                    num(&n, "x"),
                    num(&n, "y"),
                    n.attribute("text-anchor").unwrap_or("start").to_string(),
                )),
                "polyline" => svg.polylines.push((
                    n.attribute("stroke").unwrap_or("").to_string(),
                    n.attribute("stroke-dasharray").map(str::to_string),
                    n.attribute("points")
                        .unwrap_or("")
                        .split_whitespace()
                        .count(),
                )),
                _ => {}
            }
            svg.tags.push(tag);
        }
        svg
    }

    /// The text `label`, exactly: its position.
    fn text(&self, label: &str) -> (f64, f64) {
        let t = self.texts.iter().find(|t| t.0 == label);
        let t = t.unwrap_or_else(|| panic!("no text {label:?} in {:?}", self.labels()));
        (t.1, t.2)
    }

    fn has(&self, label: &str) -> bool {
        self.texts.iter().any(|t| t.0 == label)
    }

    fn labels(&self) -> Vec<&str> {
        self.texts.iter().map(|t| t.0.as_str()).collect()
    }

    /// The dashed polylines.
    fn dashed(&self) -> Vec<&(String, Option<String>, usize)> {
        self.polylines.iter().filter(|p| p.1.is_some()).collect()
    }

    /// The numeric tick labels of the x axis whose title is `title`: centred texts at most
    /// 40 px above it.
    fn x_ticks(&self, title: &str) -> Vec<f64> {
        let (_, y) = self.text(title);
        self.texts
            .iter()
            .filter(|t| t.3 == "middle" && t.2 < y && t.2 > y - 40.0)
            .filter_map(|t| t.0.parse().ok())
            .collect()
    }

    /// Legend entries stand right of every data line's last point: `x` of `label` is
    /// beyond the plotting areas (whose right edge is the largest x of the axis labels).
    fn in_legend_column(&self, label: &str, plot_right: f64) {
        let (x, _) = self.text(label);
        assert!(
            x > plot_right,
            "{label:?} at x = {x}, in the plot (right edge {plot_right})"
        );
    }
}

/// Runs `name` with `overrides` into a fresh folder; its `plot.svg`, parsed.
fn run_plot(name: &str, overrides: &[(&str, toml::Value)]) -> Svg {
    let file = scenario::project_root()
        .join("scenarios")
        .join(format!("{name}.toml"));
    let overrides: Vec<Override> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let ls = scenario::load_with_overrides(&file, &overrides).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(name);
    harness::run_loaded_and_write(&ls, Some(&out), None).unwrap();
    Svg::parse(&out.join("plot.svg"), &format!("{name}.svg"))
}

/// The right edge of the figure's plotting areas: its legend column starts at 950 px.
const PLOT_RIGHT: f64 = 940.0;

fn int(v: i64) -> toml::Value {
    toml::Value::Integer(v)
}

/// A wiping run on a still plane: the four panels' titles, the legend beside them, the
/// 10 % line dashed (on the plot and in the legend), the period axis in whole periods and
/// the executions numbered 1 and 2; no motion panel.
#[test]
fn a_wiping_plot_has_its_panels_legends_and_a_dashed_ten_percent_line() {
    let svg = run_plot(
        "wipe_flat",
        &[("wiping.executions", int(2)), ("wiping.periods", int(3))],
    );
    for title in [
        "time across executions (s)",
        "force (N)",
        "C (K·m)",
        "RMSE (N)",
        "period, counted across executions",
        "learned C (K·m)",
    ] {
        svg.text(title);
    }
    for entry in [
        "contact force (MuJoCo)",
        "wrist sensor",
        "target (5 N)",
        "execution start",
        "learned C(u)",
        "RMSE of the period",
        "10 % of the target (0.5 N)",
    ] {
        svg.in_legend_column(entry, PLOT_RIGHT);
    }
    assert!(svg.has("execution 1") && svg.has("execution 2"));
    assert!(!svg.has("execution 0") && !svg.has("execution 3"));
    assert!(
        !svg.has("surface tilt (deg)"),
        "a still surface has no motion panel"
    );
    let dashed = svg.dashed();
    assert_eq!(dashed.len(), 2, "the 10 % line and its legend sample");
    assert!(dashed.iter().all(|p| p.1.as_deref() == Some("7,4")));
    let long = svg.polylines.iter().filter(|p| p.2 > 1000).count();
    assert!(
        long >= 4,
        "force, sensor and coupling series: {long} long polylines"
    );
    let ticks = svg.x_ticks("period, counted across executions");
    assert!(ticks.len() >= 3, "{ticks:?}");
    assert!(
        ticks
            .iter()
            .all(|t| t.fract() == 0.0 && *t >= 1.0 && *t <= 6.0),
        "{ticks:?}"
    );
    assert!(
        svg.tags.iter().filter(|t| *t == "circle").count() >= 6,
        "a marker per period"
    );
}

/// The title names the scenario and its method, and a plot draws only the panels its
/// method fills: `world_dmp_force` has no coupling term (no `C` panel, no learned `C(u)`
/// against the height), `ccdmp` has a coupling but learns none (its `C` panel only).
#[test]
fn a_plot_names_its_method_and_draws_only_the_panels_it_fills() {
    let short = [("wiping.executions", int(2)), ("wiping.periods", int(3))];
    let with = |method: &str| {
        let mut o: Vec<(&str, toml::Value)> = short.to_vec();
        o.push(("wiping.method", toml::Value::String(method.into())));
        run_plot("wipe_flat", &o)
    };
    let paper = run_plot("wipe_flat", &short);
    assert!(
        paper.has("wipe_flat (ccdmp_lwpr)"),
        "the title names the method"
    );
    let force_loop = with("world_dmp_force");
    assert!(force_loop.has("wipe_flat (world_dmp_force)"));
    assert!(!force_loop.has("C (K·m)") && !force_loop.has("learned C (K·m)"));
    assert!(
        force_loop.has("RMSE (N)"),
        "its force and period panels stay"
    );
    let cold = with("ccdmp");
    assert!(cold.has("C (K·m)") && !cold.has("learned C (K·m)"));
}

/// A press run: one force panel against time with its target and legend.
#[test]
fn a_press_run_draws_its_force_against_the_target() {
    let svg = run_plot(
        "press_10N_30deg",
        &[("duration_s", toml::Value::Float(3.0))],
    );
    svg.text("time (s)");
    svg.text("force (N)");
    svg.text("normal force (MuJoCo contact, wrist sensor) and target");
    for entry in ["contact force (MuJoCo)", "wrist sensor", "target (10 N)"] {
        svg.in_legend_column(entry, PLOT_RIGHT);
    }
    assert!(!svg.has("execution 1"), "one execution, not labelled");
    let long = svg.polylines.iter().filter(|p| p.2 > 1000).count();
    assert!(
        long >= 2,
        "contact and sensor force over 3000 ticks: {long}"
    );
    assert!(!svg.has("surface tilt (deg)"));
}

/// A surface rotating and translating: the motion panel, its two axes and its legend.
#[test]
fn a_moving_surface_gets_a_motion_panel() {
    let svg = run_plot(
        "wipe_rotating_translating",
        &[("wiping.executions", int(1)), ("wiping.periods", int(3))],
    );
    svg.text("surface tilt (deg)");
    svg.text("surface shift (mm)");
    svg.text("surface motion: the rig's true tilt and shift along the normal");
    svg.in_legend_column("tilt (left axis)", PLOT_RIGHT);
    svg.in_legend_column("shift (right axis)", PLOT_RIGHT);
    // The rig's +-20 degrees: the tilt axis is labelled beyond 15 on both sides.
    let tilt: Vec<f64> = svg.texts.iter().filter_map(|t| t.0.parse().ok()).collect();
    assert!(tilt.iter().any(|v| *v >= 15.0) && tilt.iter().any(|v| *v <= -15.0));
}

/// `#RRGGBB` as numbers.
fn rgb(s: &str) -> [f64; 3] {
    let c = |i: usize| f64::from(u8::from_str_radix(&s[i..i + 2], 16).unwrap());
    [c(1), c(3), c(5)]
}

/// Whether `light` is `base` mixed with white (one amount on every channel, above 0).
fn lighter_of(light: &str, base: &str) -> bool {
    let (l, b) = (rgb(light), rgb(base));
    let a: Vec<f64> = (0..3)
        .filter(|&i| b[i] < 250.0)
        .map(|i| (l[i] - b[i]) / (255.0 - b[i]))
        .collect();
    a.iter().all(|x| *x > 0.05 && (x - a[0]).abs() < 0.03)
}

/// Made-up points: two gain sets on a perceived and an unknown surface at six
/// inclinations. Each gain set one hue (its unknown line dashed in a lighter shade of it),
/// a marker at every point, the legend in its own column, and at least three labels on
/// the log axis.
#[test]
fn the_compare_gains_plot_draws_from_made_up_points() {
    let inclinations = [0.0, 15.0, 30.0, 45.0, 60.0, 90.0];
    let mut points = Vec::new();
    for (g, base) in [("default", 0.08), ("stiff", 0.3)] {
        for (s, factor) in [("perceived", 1.0), ("unknown", 2.5)] {
            for (k, deg) in inclinations.into_iter().enumerate() {
                points.push(Point {
                    gain_set: g.into(),
                    surface: s.into(),
                    inclination_deg: deg,
                    rmse: base * factor * (1.0 + 0.3 * k as f64),
                    periods: Some("2".into()),
                    status: CellStatus::Ok,
                });
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rmse_vs_inclination.svg");
    compare_gains::plot("converged_rmse", &points, &file).unwrap();
    let svg = Svg::parse(&file, "rmse_vs_inclination.svg");
    svg.text("inclination (deg)");
    svg.text("converged_rmse (N, log scale)");
    for entry in [
        "default (perceived)",
        "default (unknown)",
        "stiff (perceived)",
        "stiff (unknown)",
    ] {
        svg.in_legend_column(entry, 800.0);
    }
    // The lines through the six inclinations: two solid, two dashed (and in the legend,
    // a dashed sample for each unknown line).
    let through = |dashed: bool| -> Vec<&str> {
        (svg.polylines.iter())
            .filter(|p| p.2 == inclinations.len() && p.1.is_some() == dashed)
            .map(|p| p.0.as_str())
            .collect()
    };
    let (solid, dashed) = (through(false), through(true));
    assert_eq!((solid.len(), dashed.len()), (2, 2), "{:?}", svg.polylines);
    assert_eq!(svg.dashed().len(), 4, "two lines, two legend samples");
    assert!(svg.dashed().iter().all(|p| p.1.as_deref() == Some("7,4")));
    // One hue per gain set: its unknown line a lighter shade of its perceived one.
    assert_ne!(solid[0], solid[1]);
    assert!(lighter_of(dashed[0], solid[0]), "{dashed:?} {solid:?}");
    assert!(lighter_of(dashed[1], solid[1]), "{dashed:?} {solid:?}");
    assert!(!lighter_of(dashed[0], solid[1]), "{dashed:?} {solid:?}");
    // Markers: 24 points and 4 legend samples, a circle for one gain set, a square for
    // the other.
    let count = |tag: &str| svg.tags.iter().filter(|t| *t == tag).count();
    assert!(
        count("circle") >= 14 && count("rect") >= 14,
        "{:?}",
        svg.tags
    );
    let log: Vec<f64> = (svg.texts.iter())
        .filter(|t| t.3 == "end")
        .filter_map(|t| t.0.parse().ok())
        .collect();
    assert!(log.len() >= 3, "log-axis labels {log:?}");
}
