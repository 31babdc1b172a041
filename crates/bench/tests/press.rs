//! The foundation's figures: pressing at 5/10/20 N on 0/30/60/90 degree planes, judged by
//! MuJoCo's own contact force, and the wrist sensor's agreement with it.

use std::path::PathBuf;
use std::process::Command;

fn scenario_file(name: &str) -> PathBuf {
    scenario::project_root()
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// Under the realistic sensing the scenarios ship with: steady state within 0.1 N of the
/// target (the figure) by MuJoCo's contact force, no contact lost, and the wrist
/// reading within 0.15 N RMS of the contact force: the sensor's noise is 1/16 N, its
/// quantisation adds 0.018 N, the tare leaves about 0.006 N and the drift since the tare
/// (0.01 N per root second over the 3-4 s after it) up to 0.06 N at three standard
/// deviations; and at least 0.04 N, so the sensor model is in the loop (its noise alone is
/// 0.0625 N). Under ideal sensing, the reference column: the target within 0.05 N and the
/// wrist reading within 0.05 N of physics (what remains is the tool's inertia and the
/// pad's friction moment).
#[test]
fn press_scenarios_hold_the_target_and_the_wrist_agrees_with_physics() {
    let mut failures = Vec::new();
    for force in [5, 10, 20] {
        for tilt in [0, 30, 60, 90] {
            let name = format!("press_{force}N_{tilt}deg");
            let realistic = scenario::load(&scenario_file(&name)).unwrap();
            let mut ideal = realistic.clone();
            ideal.scenario.sensing = scenario::SensingConfig::ideal();
            for (ls, sensing, steady_bound, (sensor_min, sensor_max)) in [
                (realistic, "realistic", 0.1, (0.04, 0.15)),
                (ideal, "ideal", 0.05, (0.0, 0.05)),
            ] {
                let out = harness::runner::run(&ls, None).unwrap();
                let s = &out.summary;
                println!(
                    "{name} ({sensing}): steady error {:+.4} N, sensor-vs-contact RMS {:.4} N, contact loss {:.3}",
                    s.steady_state_error, s.sensor_vs_contact_rmse, s.contact_loss_fraction
                );
                if s.stopped.is_some()
                    || s.steady_state_error.abs() > steady_bound
                    || s.sensor_vs_contact_rmse.is_nan()
                    || s.sensor_vs_contact_rmse >= sensor_max
                    || s.sensor_vs_contact_rmse < sensor_min
                    || s.contact_loss_fraction > 0.0
                {
                    failures.push(format!("{name} ({sensing}): {s:?}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A scenario with a misspelt field exits non-zero naming the file and the field, and
/// writes nothing.
#[test]
fn a_typo_in_a_scenario_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("typo.toml");
    std::fs::write(
        &file,
        "duration_s = 2.0\n[surface]\ntilt_degree = 30.0\n[press]\nforce_target_n = 5.0\n",
    )
    .unwrap();
    let out = dir.path().join("results");
    let run = Command::new(env!("CARGO_BIN_EXE_bench"))
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "a typo must fail the run");
    assert!(stderr.contains("typo.toml"), "the file is named: {stderr}");
    assert!(
        stderr.contains("tilt_degree"),
        "the field is named: {stderr}"
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn an_existing_results_folder_survives_a_failed_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.csv"), "earlier results\n").unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "duration_s = -1.0\n[press]\nforce_target_n = 5.0\n").unwrap();
    let err = harness::run_and_write(&file, Some(&out), None).unwrap_err();
    assert!(
        matches!(
            err,
            harness::Error::Scenario(scenario::Error::Invalid { .. })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("duration_s"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("summary.csv")).unwrap(),
        "earlier results\n"
    );
}
