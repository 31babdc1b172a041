//! The regression gate: it fails a worse gain, and the shipped gate fails the weakest
//! cells' gain cuts. That it passes on main is the test command's own last stage
//! (`cargo xtask test` runs `cargo xtask regress` after the tests), not run twice here.

use crate::{bench, text, write};
const SUITE_GOOD: &str = r#"
scenarios = ["press_5N_0deg", "press_10N_30deg"]
[overrides]
duration_s = 4.0
settle_time_s = 1.0
"#;

#[test]
fn the_regression_gate_fails_on_a_worse_gain() {
    // A baseline made with the good gains, then a worse integral gain.
    let dir = tempfile::tempdir().unwrap();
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
    // The gate's cells keep only what it reads; the failing ones are run again with their
    // full records, the same run (the same force error to the bit).
    let judged = cells.join("seed-1/cells/press_5N_0deg");
    assert!(judged.join("summary.csv").is_file(), "{t}");
    assert!(!judged.join("timeseries.csv").exists(), "{t}");
    let again = cells.join("records/seed-1/cells/press_5N_0deg");
    assert!(again.join("timeseries.csv").is_file(), "{t}");
    assert!(t.contains("run again with their full records"), "{t}");
    let rmse = |dir: &std::path::Path| {
        let mut r = csv::Reader::from_path(dir.join("summary.csv")).unwrap();
        let col = r
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == "force_rmse")
            .unwrap();
        r.records().next().unwrap().unwrap()[col].to_string()
    };
    assert_eq!(rmse(&judged), rmse(&again));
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
