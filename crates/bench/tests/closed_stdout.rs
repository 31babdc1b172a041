//! A closed stdout ends the program quietly with status 0, as ripgrep does: `bench run |
//! head -1` neither panics nor fails, and the results folder is written whole.

use std::process::{Command, Stdio};

#[test]
fn a_closed_stdout_ends_the_run_quietly_with_status_0() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_bench"))
        .current_dir(dir.path())
        .args(["run", "press_5N_0deg", "--out", "press"])
        .args(["--set", "duration_s=3.0", "--set", "settle_time_s=0.5"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("bench runs");
    // The reader goes away before the run prints anything.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("Broken pipe"), "{stderr}");
    // The run itself was written before its account was printed.
    let summary = std::fs::read_to_string(dir.path().join("press/summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 2, "{summary}");
}
