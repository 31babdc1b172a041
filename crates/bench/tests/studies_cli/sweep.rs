//! Sweeps: sharded and merged equals unsharded, an interrupted sweep resumes, a malformed
//! file is refused, a failing cell is recorded, a changed scenario, model or record request is run again.

use std::path::Path;

use studies::sweep::{self, table::is_wall_clock, Table};

use crate::{bench, bench_in, text, write};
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

fn without_wall_clock(file: &Path) -> Table {
    Table::read(file).unwrap().without_columns(is_wall_clock)
}

fn mtime(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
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

/// A copy of `press_5N_0deg` in `dir` (its path and text) and a sweep of it and `others`
/// (`, "NAME"` each) over two integral gains, 3 s each, with the `overrides` lines added.
fn copied_press_sweep(
    dir: &Path,
    others: &str,
    overrides: &str,
) -> (std::path::PathBuf, String, std::path::PathBuf) {
    let root = scenario::project_root();
    let original = std::fs::read_to_string(root.join("scenarios/press_5N_0deg.toml")).unwrap();
    let scenario = write(dir, "mine.toml", &original);
    let spec = write(
        dir,
        "spec.toml",
        &format!(
            "description = \"a copied scenario\"\nscenarios = [\"{}\"{others}]\n[overrides]\nduration_s = 3.0\n{overrides}[grid]\n\"press.ki\" = [5.0e-3, 1.0e-2]\n",
            scenario.display()
        ),
    );
    (scenario, original, spec)
}

/// A finished cell whose scenario file changed since is not taken as finished.
#[test]
fn a_cell_whose_scenario_changed_is_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, original, spec) = copied_press_sweep(dir.path(), ", \"press_5N_30deg\"", "");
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

/// A finished cell is not taken as finished once a file its run reads changed: a file the
/// scene file includes, two levels down (the results came from the old model). A cell
/// asked for its full records runs again where it kept only its summary.
#[test]
fn a_cell_whose_model_changed_or_whose_records_are_asked_for_is_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let root = scenario::project_root();
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    for e in std::fs::read_dir(root.join("models")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), models.join(e.file_name())).unwrap();
    }
    let model = "\"scene.model\" = \"models/wiping_scene.xml\"\n";
    let (_, _, spec) = copied_press_sweep(dir.path(), "", model);
    let out = dir.path().join("out");
    let mut opts = sweep::Options::new(&out);
    opts.timeseries = false;
    let plan = sweep::spec::load(&spec).unwrap();
    assert_eq!(sweep::run(&plan, &opts).unwrap().ran, 2);
    assert_eq!(
        sweep::run(&plan, &opts).unwrap().skipped,
        2,
        "nothing changed"
    );
    // wiping_scene.xml includes scene_base.xml, which includes panda_arm.xml.
    let arm = models.join("panda_arm.xml");
    let text = std::fs::read_to_string(&arm).unwrap();
    std::fs::write(&arm, format!("{text}\n<!-- edited -->\n")).unwrap();
    let again = sweep::run(&plan, &opts).unwrap();
    assert_eq!(
        (again.ran, again.skipped),
        (2, 0),
        "the included file changed"
    );
    let first = plan.cells.first().unwrap().id.clone();
    let records = out.join("cells").join(&first).join("timeseries.csv");
    assert!(!records.exists(), "a sweep's cell keeps its summary only");
    opts.keep_records = vec![first];
    let kept = sweep::run(&plan, &opts).unwrap();
    assert_eq!(
        (kept.ran, kept.skipped),
        (1, 1),
        "the cell asked for its records"
    );
    assert!(records.is_file());
    assert_eq!(
        sweep::run(&plan, &opts).unwrap().skipped,
        2,
        "and kept them"
    );
}
