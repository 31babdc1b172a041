//! Issue 23: a run on its own records what it ran (`config.toml`, `run.json`, the
//! `scenario` column) and keeps the folder it replaces as `NAME.prev`.

use std::path::Path;
use std::process::{Command, Output};

fn run_press(cwd: &Path, out: &str, tilt: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench"))
        .current_dir(cwd)
        .args(["run", "press_5N_0deg", "--out", out])
        .args(["--set", "duration_s=3.0", "--set", "settle_time_s=0.5"])
        .args(["--set", &format!("surface.tilt_deg={tilt}")])
        .output()
        .expect("bench runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
}

/// `config.toml` is a scenario that parses to what ran, its overrides listed; `run.json`
/// names the command, the build, MuJoCo's version and the seed; the `scenario` column
/// names the overrides; a second run keeps the first as `NAME.prev`, a third replaces it.
#[test]
fn a_run_records_what_it_ran_and_keeps_the_one_it_replaces() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("press");
    let o = run_press(dir.path(), "press", "25.0");
    assert!(o.status.success(), "{}", text(&o));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        config.contains("# override: --set surface.tilt_deg=25.0"),
        "{config}"
    );
    let body: String = config
        .lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n");
    let ran = scenario::parse(&body).unwrap();
    assert_eq!(ran.surface.tilt_deg, 25.0);
    assert_eq!(ran.press_duration_s(), 3.0);
    let record = json(&out);
    assert_eq!(record["mujoco_version"], "3.17.0");
    assert_eq!(record["sensor_seed"], ran.sensing.seed);
    assert!(
        record["build"].as_str().is_some_and(|b| !b.is_empty()),
        "{record}"
    );
    assert!(record.get("git_commit").is_some() && record.get("git_dirty").is_some());
    let command: Vec<String> = serde_json::from_value(record["command"].clone()).unwrap();
    assert!(
        command.contains(&"surface.tilt_deg=25.0".to_string()),
        "{command:?}"
    );
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(
        summary.contains("press_5N_0deg [duration_s=3.0 settle_time_s=0.5 surface.tilt_deg=25.0]"),
        "{summary}"
    );

    let o = run_press(dir.path(), "press", "30.0");
    assert!(o.status.success(), "{}", text(&o));
    let prev = dir.path().join("press.prev");
    assert!(
        text(&o).contains("kept as") && text(&o).contains("press.prev"),
        "{}",
        text(&o)
    );
    assert!(std::fs::read_to_string(prev.join("config.toml"))
        .unwrap()
        .contains("tilt_deg=25.0"));
    assert!(std::fs::read_to_string(out.join("config.toml"))
        .unwrap()
        .contains("tilt_deg=30.0"));

    let o = run_press(dir.path(), "press", "35.0");
    assert!(o.status.success(), "{}", text(&o));
    assert!(std::fs::read_to_string(prev.join("config.toml"))
        .unwrap()
        .contains("tilt_deg=30.0"));
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 2, "one generation kept: {left:?}");
}
