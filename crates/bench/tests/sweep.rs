//! Sweeps, shards, the regression gate and determinism, on short cells (3-4 s simulated).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use studies::sweep::{self, table::is_wall_clock, Table};

fn bench(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    bench_in(&std::env::temp_dir(), args)
}

/// Runs the binary in `cwd` (MuJoCo writes MUJOCO_LOG.TXT there on a warning).
fn bench_in(cwd: &Path, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_bench"));
    cmd.current_dir(cwd);
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("bench runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A small sweep: 2 scenarios x 2 forces x 2 integral gains, 3 s each.
const SMALL: &str = r#"
description = "test sweep"
scenarios = ["press_5N_0deg", "press_5N_30deg"]
[overrides]
duration_s = 3.0
settle_time_s = 0.5
[grid]
"press.force_target_n" = [5.0, 8.0]
"press.ki" = [5.0e-3, 1.0e-2]
"#;

fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(&f, body).unwrap();
    f
}

fn without_wall_clock(file: &Path) -> Table {
    Table::read(file).unwrap().without_columns(is_wall_clock)
}

#[test]
fn sharded_and_merged_equals_unsharded() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "small.toml", SMALL);
    let whole = dir.path().join("whole");
    let o = bench(&[&"sweep", &spec, &"--out", &whole, &"--jobs", &"2"]);
    assert!(o.status.success(), "{}", text(&o));
    let sharded = dir.path().join("sharded");
    for i in 0..3 {
        let shard = format!("{i}/3");
        let o = bench(&[&"sweep", &spec, &"--out", &sharded, &"--shard", &shard]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(sharded
            .join(format!("summary.shard-{i}-of-3.csv"))
            .is_file());
    }
    // A missing shard is refused, naming it.
    let lonely = dir.path().join("lonely");
    std::fs::create_dir_all(&lonely).unwrap();
    std::fs::copy(
        sharded.join("summary.shard-0-of-3.csv"),
        lonely.join("summary.shard-0-of-3.csv"),
    )
    .unwrap();
    let o = bench(&[&"merge", &lonely]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("missing shard(s) 1, 2 of 3"),
        "{}",
        text(&o)
    );

    let o = bench(&[&"merge", &sharded]);
    assert!(o.status.success(), "{}", text(&o));
    let a = without_wall_clock(&whole.join("summary.csv"));
    let b = without_wall_clock(&sharded.join("summary.csv"));
    assert_eq!(a.rows.len(), 8);
    assert!(a.column("force_rmse").is_some() && a.column("press.ki").is_some());
    assert!(a.header.iter().all(|h| !h.contains("wall")));
    assert_eq!(a, b, "merged shards differ from the unsharded sweep");
    // The cells themselves are identical too, whichever process and thread ran them.
    for r in 0..a.rows.len() {
        let id = a.get(r, "cell").unwrap();
        let x = std::fs::read(whole.join("cells").join(id).join("timeseries.csv")).unwrap();
        let y = std::fs::read(sharded.join("cells").join(id).join("timeseries.csv")).unwrap();
        assert!(x == y, "timeseries of {id} differ");
    }
}

fn mtime(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn an_interrupted_sweep_resumes_without_redoing_finished_cells() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "small.toml", SMALL);
    let out = dir.path().join("out");
    let plan = sweep::spec::load(&spec).unwrap();
    let opts = sweep::Options::new(&out);
    let first = sweep::run(&plan, &opts).unwrap();
    assert_eq!((first.ran, first.skipped, first.failed.len()), (8, 0, 0));
    let cells = out.join("cells");
    let ids: Vec<String> = plan.cells.iter().map(|c| c.id.clone()).collect();
    let before: Vec<_> = ids
        .iter()
        .map(|id| mtime(&cells.join(id).join("summary.csv")))
        .collect();

    // Simulate an interruption: one cell lost, its staging folder half written, and the
    // sweep's summary truncated.
    std::fs::remove_dir_all(cells.join(&ids[3])).unwrap();
    let staging = cells.join(format!(".{}.partial-999999", ids[3]));
    std::fs::create_dir_all(&staging).unwrap();
    std::fs::write(staging.join("timeseries.csv"), "t,force_tar").unwrap();
    let full = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    std::fs::write(out.join("summary.csv"), &full[..full.len() / 2]).unwrap();
    // And one cell computed by another build of the code.
    let inputs = cells.join(&ids[5]).join(sweep::CELL_INPUTS);
    let recorded = std::fs::read_to_string(&inputs).unwrap();
    let build = format!("# build {}\n", harness::provenance::build_fingerprint());
    assert!(recorded.contains(&build), "a cell records its build");
    std::fs::write(
        &inputs,
        recorded.replace(&build, "# build 0123456789abcdef\n"),
    )
    .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));

    let second = sweep::run(&plan, &opts).unwrap();
    assert_eq!(
        (second.ran, second.skipped),
        (2, 6),
        "only the lost cell and the other build's run"
    );
    assert!(!staging.exists(), "the stale staging folder is cleared");
    for (i, id) in ids.iter().enumerate() {
        let now = mtime(&cells.join(id).join("summary.csv"));
        if i == 3 || i == 5 {
            assert!(now > before[i], "{id} was run again");
        } else {
            assert_eq!(now, before[i], "{id} was not redone");
        }
    }
    assert_eq!(
        without_wall_clock(&out.join("summary.csv")),
        first.table.without_columns(is_wall_clock),
        "the summary is rebuilt whole"
    );
    // Hidden staging leftovers are not cells.
    assert_eq!(std::fs::read_dir(&cells).unwrap().count(), 8);

    let mut force = opts.clone();
    force.force = true;
    let third = sweep::run(&plan, &force).unwrap();
    assert_eq!(
        (third.ran, third.skipped),
        (8, 0),
        "--force redoes every cell"
    );
}

#[test]
fn a_malformed_sweep_file_is_refused_naming_file_and_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unknown_top.toml",
            "scenarios = [\"press_5N_0deg\"]\ngrdi = 1\n",
            "grdi",
        ),
        (
            "bad_path.toml",
            "scenarios = [\"press_5N_0deg\"]\n[grid]\n\"surface.tilt_degs\" = [0.0, 30.0]\n",
            "surface.tilt_degs",
        ),
        (
            "not_a_list.toml",
            "scenarios = [\"press_5N_0deg\"]\n[grid]\n\"press.ki\" = 0.005\n",
            "grid.\"press.ki\"",
        ),
        (
            "no_scenario.toml",
            "scenarios = [\"press_5N_0deg\", \"press_7N_0deg\"]\n",
            "scenarios[1]",
        ),
        (
            "entry_typo.toml",
            "scenarios = [{ name = \"press_5N_0deg\", overides = {} }]\n",
            "overides",
        ),
        (
            "syntax.toml",
            "scenarios = [\"press_5N_0deg\"\n",
            "syntax.toml",
        ),
    ];
    for (file, body, field) in cases {
        let spec = write(dir.path(), file, body);
        let out = dir.path().join(format!("out-{file}"));
        let o = bench(&[&"sweep", &spec, &"--out", &out]);
        let t = text(&o);
        assert!(!o.status.success(), "{file} must be refused");
        assert!(t.contains(file), "{file}: the file is named: {t}");
        assert!(
            t.contains(field),
            "{file}: the field `{field}` is named: {t}"
        );
        assert!(!out.exists(), "{file}: nothing is written");
    }
}

#[test]
fn a_failing_cell_is_recorded_and_the_others_complete() {
    let dir = tempfile::tempdir().unwrap();
    // 1000/500 and 1000/250 Hz run; 300 Hz does not divide either physics rate, 500 and
    // 250 Hz do not divide 50 Hz (refused scenarios); 50/50 Hz is unstable (MuJoCo
    // warning); at 1000/50 Hz the pad does not reach the surface in time.
    let spec = write(
        dir.path(),
        "failing.toml",
        r#"
scenarios = [{ name = "press_5N_0deg", overrides = { duration_s = 3.0 } },
             "wipe_wall_believed_flat"]
[overrides]
settle_time_s = 0.5
"sensing.preset" = "ideal"
[grid]
"scene.physics_hz" = [1000.0, 50.0]
"scene.control_hz" = [500.0, 250.0, 300.0, 50.0]
"#,
    );
    let out = dir.path().join("out");
    let o = bench_in(dir.path(), &[&"sweep", &spec, &"--out", &out]);
    assert!(!o.status.success(), "a failed cell fails the sweep");
    assert!(text(&o).contains("14 failed"), "{}", text(&o));
    let t = Table::read(&out.join("summary.csv")).unwrap();
    assert_eq!(t.rows.len(), 16);
    let cell = |name: &str, c: u32, p: u32| {
        let id = format!("{name}__scene.control_hz={c}__scene.physics_hz={p}");
        let r = (0..t.rows.len())
            .find(|&r| t.get(r, "cell") == Some(id.as_str()))
            .unwrap_or_else(|| panic!("no row {id}: {t:?}"));
        (
            id,
            t.get(r, "status").unwrap().to_string(),
            t.get(r, "error").unwrap().to_string(),
            t.get(r, "force_rmse").unwrap().to_string(),
        )
    };
    let row = |c: u32, p: u32| cell("press_5N_0deg", c, p);
    for (c, p) in [(500, 1000), (250, 1000)] {
        let (id, status, error, rmse) = row(c, p);
        assert_eq!((status.as_str(), error.as_str()), ("ok", ""), "{id}");
        assert!(rmse.parse::<f64>().unwrap() < 1.0, "{id}: {rmse}");
        assert!(out.join("cells").join(&id).join("timeseries.csv").is_file());
    }
    // Refused before running: 300 Hz does not divide 1000 Hz; 50 Hz is below the control
    // and physics rates' ranges (100 Hz at least).
    for name in ["press_5N_0deg", "wipe_wall_believed_flat"] {
        for (c, p) in [
            (300, 1000),
            (50, 1000),
            (500, 50),
            (250, 50),
            (300, 50),
            (50, 50),
        ] {
            let (id, status, error, rmse) = cell(name, c, p);
            assert_eq!(status, "error", "{id}");
            assert!(
                error.contains("control_hz") || error.contains("physics_hz"),
                "{id}: {error}"
            );
            assert!(rmse.is_empty());
            assert!(
                !out.join("cells").join(&id).exists(),
                "{id}: no results folder"
            );
        }
    }
    // Ran and stopped: the wrist touches the wall believed flat; recorded with the reason.
    for (c, p) in [(500, 1000), (250, 1000)] {
        let (id, status, error, _) = cell("wipe_wall_believed_flat", c, p);
        assert_eq!(status, "failed", "{id}");
        assert!(error.contains("collision"), "{id}: {error}");
        assert!(out.join("cells").join(&id).join("summary.csv").is_file());
    }
}

const SUITE_GOOD: &str = r#"
scenarios = ["press_5N_0deg", "press_10N_30deg"]
[overrides]
duration_s = 4.0
settle_time_s = 1.0
"#;

#[test]
fn the_regression_gate_fails_on_a_worse_gain_and_passes_on_main() {
    // On main: the committed suite against the committed baseline.
    let dir = tempfile::tempdir().unwrap();
    let o = bench(&[&"regress", &"--out", &dir.path().join("main")]);
    assert!(o.status.success(), "the gate passes on main:\n{}", text(&o));

    // On a copy: a baseline made with the good gains, then a worse integral gain.
    let base = dir.path().join("baseline");
    std::fs::create_dir_all(&base).unwrap();
    let committed = scenario::project_root().join("results/baseline/tolerances.toml");
    std::fs::copy(committed, base.join("tolerances.toml")).unwrap();
    let good = write(dir.path(), "good.toml", SUITE_GOOD);
    let bad = write(
        dir.path(),
        "bad.toml",
        &SUITE_GOOD.replace("[overrides]", "[overrides]\n\"press.ki\" = 0.2"),
    );
    let cells = dir.path().join("cells");
    let o = bench(&[
        &"regress",
        &"--update",
        &"--baseline",
        &base,
        &"--suite",
        &good,
        &"--out",
        &cells,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let baseline = std::fs::read_to_string(base.join("summary.csv")).unwrap();
    assert!(
        !baseline.contains("wall_time_s"),
        "no wall clock in the baseline"
    );

    let o = bench(&[
        &"regress",
        &"--baseline",
        &base,
        &"--suite",
        &good,
        &"--out",
        &cells,
    ]);
    assert!(o.status.success(), "same gains pass:\n{}", text(&o));
    let o = bench(&[
        &"regress",
        &"--baseline",
        &base,
        &"--suite",
        &bad,
        &"--out",
        &cells,
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "a worse gain fails the gate:\n{t}");
    assert!(
        t.lines().any(|l| l.contains("press_5N_0deg")
            && l.contains("| force_rmse |")
            && l.contains("WORSE")),
        "{t}"
    );
    // The baseline is only rewritten when asked.
    assert_eq!(
        std::fs::read_to_string(base.join("summary.csv")).unwrap(),
        baseline
    );

    // A metric of the baseline that is missing now fails too.
    let edited = baseline.replacen("force_rmse,", "force_rmse_old,", 1);
    std::fs::write(base.join("summary.csv"), edited).unwrap();
    let o = bench(&[
        &"regress",
        &"--baseline",
        &base,
        &"--suite",
        &good,
        &"--out",
        &cells,
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("force_rmse_old") && t.contains("MISSING"), "{t}");
}

#[test]
fn the_same_scenario_gives_a_byte_identical_timeseries() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario::resolve("press_10N_30deg");
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    harness::run_and_write(&file, Some(&a), None).unwrap();
    harness::run_and_write(&file, Some(&b), None).unwrap();
    let x = std::fs::read(a.join("timeseries.csv")).unwrap();
    let y = std::fs::read(b.join("timeseries.csv")).unwrap();
    assert!(x.len() > 100_000, "a real timeseries ({} bytes)", x.len());
    assert!(x == y, "two runs of one scenario differ");
}

#[test]
fn compare_gains_writes_a_table_a_csv_and_a_plot_falling_back_to_force_rmse() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(
        dir.path(),
        "cg.toml",
        r#"
scenario = "press_5N_30deg"
inclinations = [0.0, 45.0]
rmse_metrics = ["converged_rmse", "force_rmse"]
periods_metric = "periods_to_converge"
[overrides]
duration_s = 4.0
settle_time_s = 1.0
"sensing.preset" = "ideal"
[gain_sets.good]
"press.ki" = 5.0e-3
[gain_sets.bad]
"press.ki" = 0.2
"#,
    );
    // A misspelt metric is refused (it once fell back to the next one silently).
    let text = std::fs::read_to_string(&spec).unwrap();
    let typo = write(
        dir.path(),
        "typo.toml",
        &text.replace("\"force_rmse\"]", "\"force_rmes\"]"),
    );
    let err = studies::compare_gains::load(&typo).unwrap_err().to_string();
    assert!(
        err.contains("force_rmes") && err.contains("did you mean `force_rmse`"),
        "{err}"
    );
    // A press scenario has no converged RMSE (NaN) and no periods: force_rmse and `-`.
    let c = studies::compare_gains::load(&spec).unwrap();
    assert_eq!(c.plan.cells.len(), 4);
    let out = dir.path().join("out");
    let r = studies::compare_gains::run(
        &c,
        &out,
        Some(2),
        false,
        harness::output::folder::Replace::IfMarked,
    )
    .unwrap();
    assert_eq!(r.rmse_metric, "force_rmse");
    let rmse = |g: &str, d: f64| {
        r.points
            .iter()
            .find(|p| p.gain_set == g && p.inclination_deg == d)
            .unwrap()
            .rmse
    };
    for d in [0.0, 45.0] {
        assert!(rmse("bad", d) > 5.0 * rmse("good", d), "{:?}", r.points);
    }
    assert!(r.markdown.contains("| good |") && r.markdown.contains("45 deg"));
    assert!(
        r.markdown.contains("(-)"),
        "periods shown as -: {}",
        r.markdown
    );
    for f in [
        "compare-gains.md",
        "compare-gains.csv",
        "rmse_vs_inclination.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let svg = std::fs::read_to_string(out.join("rmse_vs_inclination.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("good") && svg.contains("bad"));
}

/// A finished cell whose scenario file changed since is not taken as finished.
#[test]
fn a_cell_whose_scenario_changed_is_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let root = scenario::project_root();
    let original = std::fs::read_to_string(root.join("scenarios/press_5N_0deg.toml")).unwrap();
    let scenario = write(dir.path(), "mine.toml", &original);
    let spec = write(
        dir.path(),
        "spec.toml",
        &format!(
            "description = \"edited scenario\"\nscenarios = [\"{}\", \"press_5N_30deg\"]\n[overrides]\nduration_s = 3.0\n[grid]\n\"press.ki\" = [5.0e-3, 1.0e-2]\n",
            scenario.display()
        ),
    );
    let out = dir.path().join("out");
    let opts = sweep::Options::new(&out);
    let plan = sweep::spec::load(&spec).unwrap();
    assert_eq!(sweep::run(&plan, &opts).unwrap().ran, 4);
    assert_eq!(
        sweep::run(&plan, &opts).unwrap().skipped,
        4,
        "nothing changed"
    );
    std::fs::write(
        &scenario,
        original.replace("force_target_n = 5.0", "force_target_n = 6.0"),
    )
    .unwrap();
    let again = sweep::run(&plan, &opts).unwrap();
    assert_eq!(
        (again.ran, again.skipped),
        (2, 2),
        "only the edited scenario's cells run"
    );
}

/// The weakest cells of the shipped gate (`cargo xtask regress --sensitivity`): a 25 % cut
/// of `k_c` on the vertical wall and a 10 % cut of the press gains at 10 N on 60 degrees
/// still fail it, against the committed baseline, spread and tolerances.
#[test]
fn the_shipped_gate_fails_a_25_percent_wiping_gain_and_a_10_percent_press_gain_change() {
    let dir = tempfile::tempdir().unwrap();
    let suite = write(
        dir.path(),
        "weakest.toml",
        r#"
description = "the weakest cells of the shipped suite"
scenarios = [
  "press_10N_60deg",
  { name = "wipe_vertical", label = "wipe_vertical_short", overrides = { "wiping.executions" = 2, "wiping.periods" = 3 } },
]
"#,
    );
    let mut paths =
        studies::regress::Paths::resolve(None, Some(suite), Some(dir.path().join("out")));
    paths.replace = harness::output::folder::Replace::IfMarked;
    let (probes, text) = studies::regress::sensitivity::run(&paths, &[0.9, 0.75], Some(2)).unwrap();
    println!("{text}");
    let fails = |cell: &str, factor: f64| {
        probes
            .iter()
            .find(|p| p.cell == cell && p.factor == factor)
            .map(|p| p.fails)
            .unwrap()
    };
    assert!(fails("press_10N_60deg", 0.9), "{text}");
    assert!(fails("wipe_vertical_short", 0.75), "{text}");
}
