//! `compare-gains`: its table, CSV and plot.

use crate::write;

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
